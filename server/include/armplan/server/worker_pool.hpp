#pragma once
// A pool of planning worker processes behind a bounded queue.
//
// Each worker slot has a dispatcher thread that takes jobs from the queue, hands them to its
// process over a socket and waits for the answer until the job's deadline plus a grace period.
// A worker that crashes, exits, hangs or answers garbage costs at most the job it holds: that job
// gets a JSON error, the process is replaced, and the restart is counted. One that dies idle costs
// no job: an idle dispatcher notices and replaces it, and a job that finds it dead before the
// worker took it (no receipt, frame.hpp) goes to the replacement.

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "armplan/server/metrics.hpp"

namespace armplan::server {

using Clock = std::chrono::steady_clock;

struct PoolConfig {
  std::string worker_executable;  // path of armplan-worker
  int workers = 1;
  int queue_capacity = 64;  // jobs waiting beyond the ones being planned
  // How long past a job's deadline a worker may take before it is killed: Ipopt stops itself at
  // the deadline from its callback; this is the backstop for a worker that does not.
  std::chrono::milliseconds kill_grace{2000};
  // How often an idle dispatcher looks at its worker: a worker that died idle is replaced (and
  // /readyz stops counting it) within this.
  std::chrono::milliseconds idle_check_interval{100};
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
};

struct PlanJob {
  std::string body;
  std::string request_id;
  std::string method;  // known from validation, for metrics
  Clock::time_point arrival;
  Clock::time_point deadline;

  // Guarded by mutex.
  enum class State { queued, running, done, cancelled };
  std::mutex mutex;
  std::condition_variable changed;
  State state = State::queued;
  JobAnswer answer;
};

class WorkerPool {
 public:
  WorkerPool(PoolConfig config, Metrics& metrics);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Spawns every worker and starts the dispatchers. False (with a reason) if no worker could start.
  bool start(std::string& error);

  enum class Admission { accepted, queue_full, stopped };
  Admission submit(const std::shared_ptr<PlanJob>& job);

  // Blocks until the job is answered. A job still queued at its deadline is taken out of the
  // queue and answered 504 without being solved.
  JobAnswer wait(const std::shared_ptr<PlanJob>& job);

  // True once every queued and running job is answered, or false at `deadline`.
  bool wait_idle(Clock::time_point deadline);
  // Stops the dispatchers and the worker processes (jobs still queued are answered 503).
  void stop();

  int queue_depth() const;
  int busy() const { return busy_.load(); }
  int alive() const { return alive_.load(); }
  int configured() const { return config_.workers; }

  // For tests: the process id of each worker slot (-1 while it has none).
  std::vector<pid_t> worker_pids() const;

 private:
  struct Slot {
    pid_t pid = -1;
    int fd = -1;
    std::thread dispatcher;
    Clock::time_point next_spawn_attempt;  // while pid < 0: when an idle check may spawn again
  };
  bool spawn(Slot& slot, std::string& error);
  void reap(Slot& slot, bool kill_first, std::string* how);
  // Spawns a replacement; on failure leaves the slot empty for the next job or idle check.
  void respawn(Slot& slot);
  void dispatch_loop(size_t index);
  // Replaces the slot's worker if it has died while idle (or starts one if it has none).
  void check_idle_worker(Slot& slot);
  JobAnswer run_on_worker(Slot& slot, PlanJob& job);

  PoolConfig config_;
  Metrics& metrics_;
  std::vector<std::unique_ptr<Slot>> slots_;
  mutable std::mutex mutex_;  // guards queue_, stopping_, running_, and the slots' pid/fd for worker_pids()
  std::condition_variable queue_changed_;
  std::deque<std::shared_ptr<PlanJob>> queue_;
  bool stopping_ = false;
  int running_ = 0;  // jobs taken from the queue and not yet answered
  std::atomic<int> busy_{0}, alive_{0};
};

}  // namespace armplan::server
