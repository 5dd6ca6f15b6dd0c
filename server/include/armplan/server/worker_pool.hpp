#pragma once
// A pool of planning worker processes behind a bounded, fair queue.
//
// Fairness: a plan is light or heavy by its size (armplan::plan_work against --heavy-work, decided
// by the HTTP layer). Light plans go first, and `reserved_workers` of the workers plan only light
// ones, so a light plan behind any number of heavy ones finds a worker within the time a light plan
// takes; at most `heavy_queue_capacity` heavy plans wait, the rest are refused at once (429) rather
// than left to time out. Under a sustained stream of light plans heavy ones wait (and are answered
// 504 at their deadline): the service sheds the expensive work first.
// Light means small, not quick: a small plan can run its whole time limit (obstacles caging the
// target). So a plan on a light-only worker that has not answered within `spare_after` is overdue:
// it goes on, but a spare worker process (one per reserved worker, started with the pool, planning
// nothing until then) takes the light queue in its place while it runs. The reservation then holds
// whatever the light plans do, at the price of one more planning process than cores while a plan
// is overdue; a spare's own overdue plan lets the next spare plan, up to `spare_workers`.
//
// Between clients (PlanJob::client), a lane is fair in two ways: a full lane makes room for a client
// with fewer plans in the service (take_unfair_share), and a worker that comes free takes the
// oldest waiting plan of the client with the fewest plans in the service, not the oldest plan: a
// client with one plan waits for the next free worker, not behind the queue another client keeps
// full (first come, first served among clients with as many).
//
// Each worker slot has a dispatcher thread that takes jobs from the queue, hands them to its
// process over a socket and waits for the answer until the job's deadline plus a grace period.
// A job that arrives while nothing waits and a worker that may take it is idle skips the queue and
// the dispatcher: the thread that submitted it hands it to that worker itself (in wait()), which
// saves waking a dispatcher and the handoff back (~0.07 ms of a plan's round trip at concurrency 1
// on a 2-core machine); it jumps no one, since it is only done when no job waits.
// A worker that crashes, exits, hangs or answers garbage costs at most the job it holds: that job
// gets a JSON error, the process is replaced, and the restart is counted. One that dies idle costs
// no job: an idle dispatcher notices and replaces it, and a job that finds it dead before the
// worker took it (no receipt, frame.hpp) goes to the replacement.

#include <sys/types.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>
#include <thread>
#include <vector>

#include "armplan/server/metrics.hpp"

namespace armplan::server {

using Clock = std::chrono::steady_clock;

struct PoolConfig {
  std::string worker_executable;  // path of armplan-worker
  int workers = 1;
  int queue_capacity = 64;  // jobs waiting beyond the ones being planned
  int reserved_workers = 0;      // the last slots plan light jobs only; < workers
  int heavy_queue_capacity = 1;  // heavy jobs that may wait beyond the ones being planned
  // Spare light-only worker processes (not counted in `workers`), and how long a job on a
  // light-only worker may run before it is overdue and a spare takes the light queue.
  int spare_workers = 0;
  std::chrono::milliseconds spare_after{250};
  // How long past a job's deadline a worker may take before it is killed and the job answered 504:
  // the planner stops itself at the deadline (Ipopt's callback, every evaluation); this bounds how
  // late an answer can be whatever the planner does (the contract: time limits hold within 50 ms).
  std::chrono::milliseconds kill_grace{50};
  // How often an idle dispatcher looks at its worker: a worker that died idle is replaced (and
  // /readyz stops counting it) within this.
  std::chrono::milliseconds idle_check_interval{100};
  // After a plan, a worker whose resident memory exceeds this frees its planner and returns free
  // memory to the system; one still above it ends and is replaced (restart reason "recycled").
  // 0: never.
  long worker_memory_limit_bytes = 32L << 20;
  // Added to each worker's niceness when it starts (0-19; 0: the server's own). See ServerConfig.
  int worker_nice = 0;
  // A started worker that has not said it is ready (frame.hpp, kWorkerHello) within this is
  // killed, and the start counted as failed.
  std::chrono::milliseconds start_timeout{10000};
};

// What the HTTP layer sends back for one job.
struct JobAnswer {
  int http_status = 500;
  std::string body;         // JSON, request_id included
  std::string code;         // error code, empty for a plan
  std::string method;       // "direct" | "mpc", empty if unknown
  std::string plan_status;  // PlanStatus name when the planner ran
  int iterations = 0;
  std::string linear_solver;        // what Ipopt factorised with, when the planner ran
  int linear_solver_fallbacks = 0;  // solves repeated with MUMPS
  double queue_ms = 0.0;
  double solve_ms = 0.0;
  bool reached_worker = false;
  // Where the time went (the Server-Timing header): the worker's own time (parse, plan, serialise),
  // the exchange with it (that plus the frames both ways), and when the answer was ready.
  double worker_ms = 0.0, total_ms = 0.0, exchange_ms = 0.0;
  Clock::time_point ready_at{};
  bool recycle_worker = false;  // the worker ends after this answer (its memory stayed above its limit)
  // Never reached a worker: its place in a full lane went to another client's plan (PlanJob::client).
  // The caller answers it as that lane's 429, with details.reason "client_share".
  bool displaced = false;
};

// The status of a queued plan dropped because its client had gone (PlanJob::client_fd): logged
// and counted, never sent.
inline constexpr int kClientClosedStatus = 499;

struct PlanJob {
  std::string body;
  std::string request_id;
  std::string method;  // known from validation, for metrics
  bool heavy = false;  // its lane in the fair queue
  Clock::time_point admitted_at;  // after validation: queue_ms runs from here
  Clock::time_point deadline;     // the end of its time budget (from the request's arrival)
  // The requesting client's socket (-1: none). A queued job whose client has closed its
  // connection, or shut down its sending side, is dropped before a worker takes it (nginx counts
  // the same as a client's abort): a client that sends plans and leaves at once must not hold
  // the workers for them. The socket stays open while the job lives (its thread waits in wait()).
  int client_fd = -1;
  // The client (the peer's address, http_server.cpp's client_key; behind a proxy, the proxy's).
  // A plan that finds its lane full takes the place of the newest waiting plan of the client with
  // the most plans in the pool (waiting or running), when it has at least two more than the new
  // plan's client: one client cannot keep the others out. "" (unknown) is never counted.
  std::string client;

  // Guarded by mutex.
  enum class State { queued, running, done, cancelled };
  std::mutex mutex;
  std::condition_variable changed;
  State state = State::queued;
  JobAnswer answer;

 private:
  friend class WorkerPool;
  // Set by submit() (under the pool's mutex) when the job skipped the queue: the idle worker slot
  // it holds (an index), which wait() then runs it on; -1 otherwise. Only the submitting thread
  // reads it.
  int claimed_slot = -1;
};

class WorkerPool {
 public:
  WorkerPool(PoolConfig config, Metrics& metrics);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Spawns every worker and starts the dispatchers. False (with a reason) if no worker could start;
  // a slot whose worker could not start is left to its dispatcher, which retries once a second.
  bool start(std::string& error);

  enum class Admission { accepted, queue_full, heavy_queue_full, stopped };
  // Call wait() from the same thread after an accepted submit (it may run the job there).
  Admission submit(const std::shared_ptr<PlanJob>& job);

  // Blocks until the job is answered. A job still queued at its deadline is taken out of the
  // queue and answered 504 without being solved. A job that skipped the queue is planned here,
  // on the calling thread.
  JobAnswer wait(const std::shared_ptr<PlanJob>& job);

  // True once every queued and running job is answered, or false at `deadline`.
  bool wait_idle(Clock::time_point deadline);
  // Stops the dispatchers and the worker processes (jobs still queued are answered 503).
  void stop();
  // At a drain's deadline: kills every worker still planning, whose jobs are then answered 503
  // (shutting_down) and whose slots stay empty; jobs submitted after are refused (stopped). The
  // number of plans stopped.
  int abort_running();

  int queue_depth() const;        // both lanes
  int heavy_queue_depth() const;
  int busy() const { return busy_.load(); }
  int alive() const { return alive_.load(); }
  int configured() const { return config_.workers; }
  // Jobs on light-only workers running past spare_after now (each lets one spare plan).
  int overdue() const;

  // For tests: jobs that skipped the queue (planned on their submitters' threads) since start().
  long jobs_skipped_queue() const { return skipped_queue_.load(); }

  // For tests: the process id of each worker slot (-1 while it has none); spares apart.
  std::vector<pid_t> worker_pids() const;
  std::vector<pid_t> spare_pids() const;

 private:
  struct Slot {
    pid_t pid = -1;
    int fd = -1;
    std::thread dispatcher;
    Clock::time_point next_spawn_attempt;  // while pid < 0: when an idle check may spawn again
    bool reserved = false;                 // plans light jobs only
    bool spare = false;                    // reserved, and plans only while a job is overdue
    // Guarded by mutex_. planning: holds a job (its dispatcher's, or a submitter's that skipped the
    // queue); checking: its dispatcher is looking at the idle worker. Whoever sets either owns the
    // slot's process and channel until it clears it.
    bool planning = false;
    bool checking = false;
    bool overdue = false;  // its job has run past spare_after (light-only slots; counted in overdue_)
    bool recycled = false;  // reaped after a recycle and still counted alive until its next start
  };
  // The queue this slot takes its next job from, or null; under mutex_.
  std::deque<std::shared_ptr<PlanJob>>* next_queue_for(const Slot& slot);
  // Slots (light-only or not) holding no job that may take one now (a spare only while another
  // job is overdue); under mutex_.
  int idle_slots(bool reserved) const;
  // Light jobs that may wait (under mutex_): the queue's capacity plus the workers not planning. A
  // spare planning (a plan overdue) is one more process, not one less place in the queue.
  int light_room() const { return config_.queue_capacity + std::max(0, config_.workers - running_); }
  bool may_plan(const Slot& slot) const;  // a spare: while overdue jobs outnumber the spares planning
  // Marks the slot's job overdue (its light-only worker has not answered within spare_after).
  void mark_overdue(Slot& slot);
  // The index of an idle slot that may take a job of this lane (reserved ones first for light
  // jobs), or -1; under mutex_.
  int claimable_slot(bool heavy) const;
  // Runs a job its caller holds `slot` for (the shutting-down answer when the server stops past
  // the job's deadline), stamped ready.
  JobAnswer execute(Slot& slot, PlanJob& job);
  // Gives the slot back after a job (its holder replaced a worker to be recycled first).
  void release(Slot& slot);
  JobAnswer queue_timeout_answer(const PlanJob& job) const;
  // Empties both queues (under mutex_); answers jobs still queued 503 (not under mutex_).
  std::deque<std::shared_ptr<PlanJob>> take_queued();
  static void refuse(const std::deque<std::shared_ptr<PlanJob>>& jobs);
  // Takes the queued jobs whose clients have gone out of a full lane's queue (under mutex_).
  std::vector<std::shared_ptr<PlanJob>> take_abandoned(std::deque<std::shared_ptr<PlanJob>>& queue);
  // From a full lane, for a job of `client`: the newest waiting job of the client with the most
  // plans in the pool (in_pool_), of those waiting in this lane, if it has at least two more than
  // `client` (taken out of the queue); else null. Under mutex_.
  std::shared_ptr<PlanJob> take_unfair_share(std::deque<std::shared_ptr<PlanJob>>& queue, const std::string& client);
  // Answers a job taken by take_unfair_share as displaced (under its own mutex, not the pool's).
  void refuse_unfair_share(PlanJob& job);
  // Takes the job a dispatcher plans next out of a lane's non-empty queue: the oldest of those
  // whose client has the fewest plans in the pool (in_pool_; unknown clients count 1). Under mutex_.
  std::shared_ptr<PlanJob> take_next(std::deque<std::shared_ptr<PlanJob>>& queue);
  int plans_in_pool(const std::string& client) const;  // under mutex_
  // Plans per client from their accepted submit() to the end of their wait(); under mutex_.
  std::unordered_map<std::string, int> in_pool_;
  void leave_pool(const std::string& client);
  // Answers jobs whose clients have gone (not under mutex_), counting them.
  void drop_abandoned(const std::vector<std::shared_ptr<PlanJob>>& jobs);
  void abandon(PlanJob& job);  // under job.mutex
  bool stopping() const;  // stop() or abort_running() was called
  bool aborting() const;
  JobAnswer drain_stopped_answer(const PlanJob& job, double queue_ms) const;
  // hello_by: the latest its hello may come (a job's backstop, when a job waits for the start).
  bool spawn(Slot& slot, std::string& error, Clock::time_point hello_by = Clock::time_point::max());
  // Starts a worker process and waits for its hello (start_timeout, at most until hello_by): its
  // pid and channel, or -1 with `error`.
  pid_t start_worker(std::string& error, int& channel, Clock::time_point hello_by);
  // recycled: the worker ended after its answer (its memory), and its replacement keeps its place
  // in alive() unless it cannot be started: the slot can take jobs all along, and /readyz must not
  // blink after every large plan.
  void reap(Slot& slot, bool kill_first, std::string* how, bool recycled = false);
  // Spawns a replacement; on failure leaves the slot empty for the next job or idle check.
  void respawn(Slot& slot);
  void dispatch_loop(size_t index);
  // Replaces the slot's worker if it has died while idle (or starts one if it has none).
  void check_idle_worker(Slot& slot);
  JobAnswer run_on_worker(Slot& slot, PlanJob& job);

  PoolConfig config_;
  Metrics& metrics_;
  std::vector<std::unique_ptr<Slot>> slots_;
  // Guards the queues, stopping_, running_, starting_, the slots' pid/fd (worker_pids), planning and
  // checking.
  mutable std::mutex mutex_;
  std::condition_variable queue_changed_;  // the dispatchers: jobs to take, or stopping
  std::condition_variable idle_changed_;   // wait_idle() and stop(): a job ended or left the queue
  std::deque<std::shared_ptr<PlanJob>> light_queue_, heavy_queue_;
  bool stopping_ = false;
  bool aborting_ = false;  // abort_running() was called: a lost worker's job is shutting_down
  // Workers started and not yet ready (start_worker, waiting up to start_timeout for their hello):
  // stop() and abort_running() kill them, so that a start that hangs cannot hold a shutdown. A pid
  // leaves before it is waited for, so it is never another process's.
  std::vector<pid_t> starting_;
  int running_ = 0;  // jobs taken from the queue and not yet answered
  int overdue_ = 0;  // slots whose overdue flag is set
  std::atomic<int> busy_{0}, alive_{0};
  std::atomic<long> skipped_queue_{0};
};

}  // namespace armplan::server
