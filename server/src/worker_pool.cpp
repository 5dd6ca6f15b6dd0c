#include "armplan/server/worker_pool.hpp"

#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>

#include "armplan/api/error.hpp"
#include "armplan/api/worker_meta.hpp"
#include "armplan/server/frame.hpp"
#include "armplan/server/log.hpp"

extern char** environ;

namespace armplan::server {
namespace {

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// An answer the server itself decides (the job never reached a worker, or its worker failed).
JobAnswer server_answer(api::ErrorCode code, const std::string& message, const std::string& request_id,
                        nlohmann::json details = nlohmann::json::object()) {
  JobAnswer a;
  a.http_status = api::http_status(code);
  a.code = std::string(api::to_string(code));
  a.body = api::service_error_text(api::make_error(code, message, {}, std::move(details)), request_id);
  return a;
}

// A job the server stops because it is going (stop(), or a drain that ended).
JobAnswer shutting_down_answer(const std::string& request_id) {
  return server_answer(api::ErrorCode::shutting_down, "the server is shutting down", request_id);
}

// How a child ended, from its waitpid status.
std::string exit_text(int status) {
  if (WIFSIGNALED(status))
    return std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" + ::strsignal(WTERMSIG(status)) + ")";
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  return "ended";
}

}  // namespace

WorkerPool::WorkerPool(PoolConfig config, Metrics& metrics) : config_(std::move(config)), metrics_(metrics) {}

WorkerPool::~WorkerPool() { stop(); }

bool WorkerPool::spawn(Slot& slot, std::string& error, Clock::time_point hello_by) {
  int fd = -1;
  const pid_t pid = start_worker(error, fd, hello_by);
  bool stopped;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopped = stopping_;
    // What /readyz and the metrics count: the configured workers that said they are ready, and the
    // place of one recycled, kept for its replacement unless that cannot start.
    if (pid > 0) {
      slot.pid = pid;
      slot.fd = fd;
      if (!slot.spare && !slot.recycled) ++alive_;
    } else if (slot.recycled) {
      --alive_;
    }
    slot.recycled = false;
  }
  // Every start that fails counts, here where it fails (counted by some callers only, the first
  // failed replacement of a worker that died idle or was recycled went unseen in /metrics); not
  // one that stop() or abort_running() ended.
  if (pid <= 0 && !stopped) metrics_.count_worker_restart("spawn_failed");
  return pid > 0;
}

pid_t WorkerPool::start_worker(std::string& error, int& channel, Clock::time_point hello_by) {
  if (stopping()) {
    error = "the server is stopping";
    return -1;
  }
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) {
    error = std::string("socketpair: ") + std::strerror(errno);
    return -1;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  // The worker's channel is fd 3; nothing else of ours (listening sockets, other workers'
  // channels) may leak into it.
  posix_spawn_file_actions_adddup2(&actions, fds[1], 3);
  posix_spawn_file_actions_addclosefrom_np(&actions, 4);
  const std::string parent = std::to_string(::getpid());
  const std::string memory_limit = std::to_string(config_.worker_memory_limit_bytes);
  const std::string nice_increment = std::to_string(config_.worker_nice);
  char* argv[] = {const_cast<char*>(config_.worker_executable.c_str()), const_cast<char*>(parent.c_str()),
                  const_cast<char*>(memory_limit.c_str()), const_cast<char*>(nice_increment.c_str()), nullptr};
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, config_.worker_executable.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    error = "cannot start worker " + config_.worker_executable + ": " + std::strerror(rc);
    return -1;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) ::kill(pid, SIGKILL);  // begun after stop() killed the others: it ends as well
    starting_.push_back(pid);
  }
  // Alive once it says so: a process that exits as it starts (a wrong --worker-executable, a
  // missing library) would otherwise be counted by /readyz until the next idle check reaped it,
  // and started again, so that a service that can plan nothing looked ready.
  const Clock::time_point started = Clock::now();
  const Clock::time_point hello_deadline = std::min(started + config_.start_timeout, hello_by);
  const FrameStatus hello = read_hello(fds[0], hello_deadline);
  {
    std::lock_guard<std::mutex> lock(mutex_);  // before any waitpid: the pid is still this child's
    starting_.erase(std::find(starting_.begin(), starting_.end(), pid));
  }
  if (hello != FrameStatus::ok) {
    ::kill(pid, SIGKILL);
    ::close(fds[0]);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    error = "worker " + config_.worker_executable + " did not start: " +
            (hello == FrameStatus::timed_out
                 ? "it did not say it was ready within " +
                       std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(hello_deadline - started).count()) +
                       " ms"
             : hello == FrameStatus::error   ? std::string("it sent something other than its hello")
                                             : "it ended (" + exit_text(status) + ")");
    return -1;
  }
  channel = fds[0];
  return pid;
}

void WorkerPool::reap(Slot& slot, bool kill_first, std::string* how, bool recycled) {
  pid_t pid;
  int fd;
  bool drop_kept_place;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pid = slot.pid;
    fd = slot.fd;
    slot.pid = -1;
    slot.fd = -1;
    // A place kept for a replacement that will now not come (stop(), a drain's abort).
    drop_kept_place = !recycled && slot.recycled;
    slot.recycled = pid >= 0 ? recycled && !slot.spare : slot.recycled && recycled;
  }
  if (drop_kept_place) --alive_;
  if (pid < 0) return;
  if (kill_first) ::kill(pid, SIGKILL);
  ::close(fd);  // a healthy worker reads EOF and exits
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!slot.spare && !recycled) --alive_;
  if (how) *how = exit_text(status);
}

bool WorkerPool::start(std::string& error) {
  for (int i = 0; i < config_.workers + config_.spare_workers; ++i) {
    auto slot = std::make_unique<Slot>();
    slot->spare = i >= config_.workers;
    slot->reserved = slot->spare || i >= config_.workers - config_.reserved_workers;
    std::string why;
    if (!spawn(*slot, why)) {
      // Left to its dispatcher (which retries once a second): one worker that fails to start
      // (killed as it built its planner, say) must not keep the others from serving.
      if (error.empty()) error = why;
      slot->next_spawn_attempt = Clock::now() + std::chrono::seconds(1);
    }
    slots_.push_back(std::move(slot));
  }
  if (alive_.load() == 0) {
    for (auto& started : slots_) reap(*started, true, nullptr);
    slots_.clear();
    return false;
  }
  if (!error.empty()) log_worker_fault("a worker could not be started (" + error + "); its slot retries every second", "");
  error.clear();
  for (size_t i = 0; i < slots_.size(); ++i) slots_[i]->dispatcher = std::thread([this, i] { dispatch_loop(i); });
  return true;
}

namespace {

// The peer closed its connection or its sending side (no answer to this request can reach a
// client that reads it: nginx's client abort). Not a pipelined next request: that is POLLIN only.
bool client_gone(const PlanJob& job) {
  if (job.client_fd < 0) return false;
  pollfd p{job.client_fd, POLLRDHUP, 0};
  return ::poll(&p, 1, 0) > 0 && (p.revents & (POLLRDHUP | POLLHUP | POLLERR)) != 0;
}

}  // namespace

std::vector<std::shared_ptr<PlanJob>> WorkerPool::take_abandoned(std::deque<std::shared_ptr<PlanJob>>& queue) {
  std::vector<std::shared_ptr<PlanJob>> gone;
  for (auto it = queue.begin(); it != queue.end();) {
    if (client_gone(**it)) {
      gone.push_back(*it);
      it = queue.erase(it);
    } else {
      ++it;
    }
  }
  return gone;
}

void WorkerPool::drop_abandoned(const std::vector<std::shared_ptr<PlanJob>>& jobs) {
  for (const auto& job : jobs) {
    std::lock_guard<std::mutex> lock(job->mutex);
    if (job->state == PlanJob::State::queued) abandon(*job);
  }
}

void WorkerPool::abandon(PlanJob& job) {
  {
    // Never sent (the connection's thread closes instead): what the log and the request counter
    // see, 499 as nginx logs a client's abort. Not a contract code, since no client receives it.
    job.answer = JobAnswer{};
    job.answer.http_status = kClientClosedStatus;
    job.answer.code = "client_closed";
    job.answer.method = job.method;
    job.answer.queue_ms = ms_between(job.admitted_at, Clock::now());
    job.answer.body = nlohmann::json{{"error", {{"code", "client_closed"},
                                                {"message", "the client closed its connection before a worker took the plan"}}},
                                     {"request_id", job.request_id}}
                          .dump();
    job.state = PlanJob::State::done;
    job.changed.notify_all();
    metrics_.count_abandoned();
  }
}

std::shared_ptr<PlanJob> WorkerPool::take_unfair_share(std::deque<std::shared_ptr<PlanJob>>& queue,
                                                       const std::string& client) {
  if (client.empty()) return nullptr;
  // The first client in the queue's order with the most plans in the pool: the choice does not
  // depend on the map's order.
  const std::string* top = nullptr;
  int most = 0;
  for (const auto& j : queue) {
    if (j->client.empty()) continue;
    const int n = plans_in_pool(j->client);
    if (n > most) most = n, top = &j->client;
  }
  if (top == nullptr || *top == client || most < plans_in_pool(client) + 2) return nullptr;
  const std::string holder = *top;
  for (auto it = queue.rbegin(); it != queue.rend(); ++it) {
    if ((*it)->client != holder) continue;
    std::shared_ptr<PlanJob> taken = *it;
    queue.erase(std::next(it).base());
    return taken;
  }
  return nullptr;
}

int WorkerPool::plans_in_pool(const std::string& client) const {
  const auto it = in_pool_.find(client);
  return it == in_pool_.end() ? 0 : it->second;
}

std::shared_ptr<PlanJob> WorkerPool::take_next(std::deque<std::shared_ptr<PlanJob>>& queue) {
  // A client with a plan waiting has at least that one in the pool: 1 is the fewest there is, and
  // the first such job is taken at once (the common case: every client one plan at a time).
  size_t next = 0;
  int fewest = std::numeric_limits<int>::max();
  for (size_t i = 0; i < queue.size() && fewest > 1; ++i) {
    const int n = queue[i]->client.empty() ? 1 : plans_in_pool(queue[i]->client);
    if (n < fewest) fewest = n, next = i;
  }
  std::shared_ptr<PlanJob> job = queue[next];
  queue.erase(queue.begin() + static_cast<std::ptrdiff_t>(next));
  return job;
}

void WorkerPool::refuse_unfair_share(PlanJob& job) {
  std::lock_guard<std::mutex> lock(job.mutex);
  if (job.state != PlanJob::State::queued) return;  // its own deadline came first: a 504 already
  job.answer = JobAnswer{};
  job.answer.http_status = 429;
  job.answer.code = std::string(api::to_string(api::ErrorCode::overloaded));
  job.answer.displaced = true;
  job.answer.method = job.method;
  job.answer.queue_ms = ms_between(job.admitted_at, Clock::now());
  job.state = PlanJob::State::done;
  job.changed.notify_all();
}

void WorkerPool::leave_pool(const std::string& client) {
  if (client.empty()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = in_pool_.find(client);
  if (it != in_pool_.end() && --it->second <= 0) in_pool_.erase(it);
}

WorkerPool::Admission WorkerPool::submit(const std::shared_ptr<PlanJob>& job) {
  std::vector<std::shared_ptr<PlanJob>> gone;
  std::shared_ptr<PlanJob> displaced;
  struct Drop {
    WorkerPool& pool;
    std::vector<std::shared_ptr<PlanJob>>& gone;
    std::shared_ptr<PlanJob>& displaced;
    ~Drop() {  // after the pool's mutex is released
      pool.drop_abandoned(gone);
      if (displaced) pool.refuse_unfair_share(*displaced);
    }
  } drop{*this, gone, displaced};
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_) return Admission::stopped;
  // A full lane first loses the jobs whose clients have gone.
  if (job->heavy ? static_cast<int>(heavy_queue_.size()) >= config_.heavy_queue_capacity
                 : static_cast<int>(light_queue_.size()) >= light_room()) {
    gone = take_abandoned(job->heavy ? heavy_queue_ : light_queue_);
    if (!gone.empty()) idle_changed_.notify_all();
  }
  // Waiting jobs beyond the capacity are refused at once: the queue never grows without bound.
  if (job->heavy) {
    // Idle workers that take heavy jobs and that no light job waiting will take first (the idle
    // reserved workers take light jobs before they do).
    const int light_left = std::max(0, static_cast<int>(light_queue_.size()) - idle_slots(true));
    const int idle = std::max(0, idle_slots(false) - light_left);
    if (static_cast<int>(heavy_queue_.size()) >= config_.heavy_queue_capacity + idle) {
      displaced = take_unfair_share(heavy_queue_, job->client);
      if (!displaced) return Admission::heavy_queue_full;
    }
    heavy_queue_.push_back(job);
  } else {
    if (static_cast<int>(light_queue_.size()) >= light_room()) {
      displaced = take_unfair_share(light_queue_, job->client);
      if (!displaced) return Admission::queue_full;
    }
    light_queue_.push_back(job);
  }
  if (!job->client.empty()) ++in_pool_[job->client];  // until its wait() ends
  if (light_queue_.size() + heavy_queue_.size() == 1) {
    // Nothing else waits: if a worker that may take it is idle, the submitter runs the job there.
    if (const int index = claimable_slot(job->heavy); index >= 0) {
      (job->heavy ? heavy_queue_ : light_queue_).pop_back();
      slots_[static_cast<size_t>(index)]->planning = true;
      ++running_;
      job->claimed_slot = index;
      return Admission::accepted;
    }
  }
  // Every dispatcher: a reserved one woken for a heavy job would leave it (and the wakeup) alone.
  queue_changed_.notify_all();
  return Admission::accepted;
}

int WorkerPool::claimable_slot(bool heavy) const {
  // Light jobs: a reserved slot before one that also takes heavy jobs, a spare (one more process
  // than cores) last; either way a slot with a worker before one whose replacement could not be
  // started (that one would try to spawn first).
  int best = -1, best_rank = 6;
  for (size_t i = 0; i < slots_.size(); ++i) {
    const Slot& slot = *slots_[i];
    if (slot.planning || slot.checking || (heavy && slot.reserved) || !may_plan(slot)) continue;
    const int rank = (slot.pid < 0 ? 3 : 0) + (slot.spare ? 2 : slot.reserved ? 0 : 1);
    if (rank < best_rank) {
      best = static_cast<int>(i);
      best_rank = rank;
    }
  }
  return best;
}

int WorkerPool::idle_slots(bool reserved) const {
  int idle = 0, idle_spares = 0, spares_planning = 0;
  for (const auto& slot : slots_) {
    if (slot->spare) {
      idle_spares += !slot->planning;
      spares_planning += slot->planning;
    } else {
      idle += slot->reserved == reserved && !slot->planning;
    }
  }
  return reserved ? idle + std::min(idle_spares, std::max(0, overdue_ - spares_planning)) : idle;
}

bool WorkerPool::may_plan(const Slot& slot) const {
  if (!slot.spare) return true;
  int spares_planning = 0;
  for (const auto& other : slots_) spares_planning += other->spare && other->planning;
  return spares_planning < overdue_;
}

void WorkerPool::mark_overdue(Slot& slot) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (slot.overdue || !slot.planning) return;
    slot.overdue = true;
    ++overdue_;
    if (light_queue_.empty()) return;
  }
  queue_changed_.notify_all();  // a spare may take the light jobs now
}

int WorkerPool::overdue() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return overdue_;
}

std::deque<std::shared_ptr<PlanJob>>* WorkerPool::next_queue_for(const Slot& slot) {
  if (slot.spare) return light_queue_.empty() || !may_plan(slot) ? nullptr : &light_queue_;
  if (slot.reserved) return light_queue_.empty() ? nullptr : &light_queue_;
  // A worker that takes heavy jobs leaves the light ones to idle reserved workers when they can take
  // them all: a heavy job admitted to an idle worker must not then wait behind a light one.
  if (!heavy_queue_.empty() && static_cast<int>(light_queue_.size()) <= idle_slots(true)) return &heavy_queue_;
  if (!light_queue_.empty()) return &light_queue_;
  return heavy_queue_.empty() ? nullptr : &heavy_queue_;
}

JobAnswer WorkerPool::queue_timeout_answer(const PlanJob& job) const {
  const double queue_ms = ms_between(job.admitted_at, Clock::now());
  metrics_.observe_queue_timeout();
  JobAnswer a = server_answer(api::ErrorCode::time_limit_exceeded,
                              "the time limit passed before a worker could start on the request (it was " +
                                  std::string(job.heavy ? "heavy" : "light") + " and queued for " +
                                  std::to_string(static_cast<long>(queue_ms)) + " ms)",
                              job.request_id, {{"queue_ms", queue_ms}});
  a.queue_ms = queue_ms;
  a.method = job.method;
  return a;
}

JobAnswer WorkerPool::wait(const std::shared_ptr<PlanJob>& job) {
  struct Leave {
    WorkerPool& pool;
    const std::string& client;
    ~Leave() { pool.leave_pool(client); }
  } leave{*this, job->client};
  if (job->claimed_slot >= 0) {
    Slot& slot = *slots_[static_cast<size_t>(job->claimed_slot)];
    job->claimed_slot = -1;
    ++skipped_queue_;
    // The slot goes back whatever happens here: this is a connection's thread, whose handler
    // turns an exception (out of memory) into a 500 and goes on, and a slot never given back
    // would be lost to every later job and hold drains and stop() forever.
    struct Release {
      WorkerPool& pool;
      Slot& slot;
      ~Release() { pool.release(slot); }
    } release_at_exit{*this, slot};
    JobAnswer answer = execute(slot, *job);
    if (answer.recycle_worker) {
      // Its replacement is started by the slot's dispatcher as the slot is given back (woken for
      // it): starting a worker takes ~20 ms until its hello, which the answer need not wait for.
      // A job that takes the slot first starts it itself.
      reap(slot, true, nullptr, true);
      metrics_.count_worker_restart("recycled");
      slot.next_spawn_attempt = Clock::now();
    }
    {
      std::lock_guard<std::mutex> lock(job->mutex);
      job->answer = answer;
      job->state = PlanJob::State::done;
    }
    return answer;
  }
  {
    std::unique_lock<std::mutex> lock(job->mutex);
    const bool started = job->changed.wait_until(lock, job->deadline, [&] { return job->state != PlanJob::State::queued; });
    if (!started) {
      job->state = PlanJob::State::cancelled;
    } else {
      job->changed.wait(lock, [&] { return job->state == PlanJob::State::done; });
      return job->answer;
    }
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto* queue : {&light_queue_, &heavy_queue_}) {
      const auto it = std::find(queue->begin(), queue->end(), job);
      if (it != queue->end()) queue->erase(it);
    }
  }
  idle_changed_.notify_all();  // the queue may be empty now (wait_idle)
  return queue_timeout_answer(*job);
}

void WorkerPool::dispatch_loop(size_t index) {
  Slot& slot = *slots_[index];
  Clock::time_point next_check = Clock::now() + config_.idle_check_interval;
  for (;;) {
    std::shared_ptr<PlanJob> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      // While a submitter holds the slot (a job that skipped the queue), it is not this thread's.
      while (!stopping_ && (slot.planning || !next_queue_for(slot))) {
        // Idle: every idle_check_interval (however often other jobs' notifications wake us), look at
        // the worker, so that one that died idle is reaped, no longer counted alive and replaced
        // before a job needs it. An empty slot (its worker failed or was recycled) is filled at once.
        const auto to_start = [&] { return slot.pid < 0 && !slot.planning && Clock::now() >= slot.next_spawn_attempt; };
        if (!to_start()) {
          queue_changed_.wait_until(lock, next_check);
          if (stopping_ || (!slot.planning && next_queue_for(slot))) continue;
          if (Clock::now() < next_check && !to_start()) continue;
        }
        if (slot.planning) {
          next_check = Clock::now() + config_.idle_check_interval;
          continue;
        }
        slot.checking = true;
        lock.unlock();
        check_idle_worker(slot);
        next_check = Clock::now() + config_.idle_check_interval;
        lock.lock();
        slot.checking = false;
      }
      std::deque<std::shared_ptr<PlanJob>>* queue = slot.planning ? nullptr : next_queue_for(slot);
      if (!queue) return;  // stopping, and nothing left for this slot
      job = take_next(*queue);
      ++running_;
      slot.planning = true;
    }
    bool cancelled;
    {
      // Under the job's mutex its submitter is still in wait(), so client_fd is still its socket.
      std::lock_guard<std::mutex> lock(job->mutex);
      cancelled = job->state == PlanJob::State::cancelled;
      if (!cancelled && client_gone(*job)) {
        abandon(*job);
        cancelled = true;
      } else if (!cancelled) {
        job->state = PlanJob::State::running;
        job->changed.notify_all();
      }
    }
    if (!cancelled) {
      JobAnswer answer = execute(slot, *job);
      const bool recycle = answer.recycle_worker;
      {
        std::lock_guard<std::mutex> lock(job->mutex);
        job->answer = std::move(answer);
        job->state = PlanJob::State::done;
        job->changed.notify_all();
      }
      if (recycle) {
        // The worker ends after that answer (its memory stayed above its limit): replaced now, after
        // the answer is out and before the next job could find it gone. Killed rather than awaited:
        // it has nothing left to do, and its exit must not hold this slot.
        reap(slot, true, nullptr, true);
        metrics_.count_worker_restart("recycled");
        respawn(slot);
      }
    }
    release(slot);
  }
}

JobAnswer WorkerPool::execute(Slot& slot, PlanJob& job) {
  JobAnswer answer = stopping() && Clock::now() >= job.deadline
                         ? shutting_down_answer(job.request_id)
                         : run_on_worker(slot, job);
  answer.ready_at = Clock::now();
  return answer;
}

void WorkerPool::release(Slot& slot) {
  // Under the mutex, and notified on every path: wait_idle() and stop() test running_ and the
  // slots under it, so a change made outside it could fall between a test and its sleep and
  // never wake it. The dispatchers only when jobs wait (the slot's own may be the one to take
  // them): after a job that skipped the queue there is nothing for them, and waking each idle
  // one would cost the planners' CPUs a wakeup apiece.
  bool jobs_wait;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    --running_;
    slot.planning = false;
    if (slot.overdue) {
      slot.overdue = false;
      --overdue_;
    }
    // An empty slot (its worker recycled by a job that skipped the queue): its dispatcher starts
    // the replacement.
    jobs_wait = !light_queue_.empty() || !heavy_queue_.empty() || stopping_ || slot.pid < 0;
  }
  idle_changed_.notify_all();
  if (jobs_wait) queue_changed_.notify_all();
}

void WorkerPool::check_idle_worker(Slot& slot) {
  if (slot.pid < 0) {
    // Its replacement could not be started: try again, at most once a second.
    if (Clock::now() < slot.next_spawn_attempt) return;
    std::string error;
    if (!spawn(slot, error)) {
      if (!stopping()) log_worker_fault("no worker process could be started: " + error, "");
      slot.next_spawn_attempt = Clock::now() + std::chrono::seconds(1);
    }
    return;
  }
  // An idle worker writes nothing: its end of the channel becomes readable (EOF) or hung up only
  // when the process has ended.
  pollfd p{slot.fd, POLLIN, 0};
  if (::poll(&p, 1, 0) <= 0) return;  // alive (or poll failed: the next check looks again)
  std::string how;
  reap(slot, true, &how);
  metrics_.count_worker_restart("crashed");
  log_worker_fault("idle worker died (" + how + "); replaced", "");
  respawn(slot);
}

void WorkerPool::respawn(Slot& slot) {
  std::string error;
  // If this fails, the next job or idle check retries.
  if (!spawn(slot, error)) {
    if (!stopping()) log_worker_fault("no worker process could be started to replace it: " + error, "");
    slot.next_spawn_attempt = Clock::now();
  }
}

JobAnswer WorkerPool::run_on_worker(Slot& slot, PlanJob& job) {
  // A worker that ends before its receipt (frame.hpp, send_job) never had the job: it died idle since the
  // last check. The job goes to its replacement instead of being answered 500, a few times at most, so that
  // workers that die as they start cannot hold a job until its deadline.
  constexpr int kMaxDeliveries = 3;
  for (int delivery = 1;; ++delivery) {
    const Clock::time_point now = Clock::now();
    const double queue_ms = ms_between(job.admitted_at, now);
    const double left_ms = ms_between(now, job.deadline);
    if (left_ms <= 0) return queue_timeout_answer(job);
    const Clock::time_point backstop = job.deadline + config_.kill_grace;
    std::string error;
    // A start this job waits for ends by its backstop (a worker slow to say hello must not hold
    // the answer past the time limit).
    if (slot.pid < 0 && !spawn(slot, error, backstop)) {
      if (stopping())  // its start was killed, or not made
        return aborting() ? drain_stopped_answer(job, queue_ms) : shutting_down_answer(job.request_id);
      if (Clock::now() >= job.deadline) return queue_timeout_answer(job);
      return server_answer(api::ErrorCode::internal_error, "no worker process could be started: " + error, job.request_id);
    }
    // Stopped at the drain's deadline while its worker was starting (abort_running could not see
    // a worker that had not said hello yet).
    if (aborting()) return drain_stopped_answer(job, queue_ms);
    const std::string meta = api::worker_job_meta_text({job.request_id, left_ms, queue_ms});
    const Clock::time_point sent_at = Clock::now();
    FrameStatus got = send_job(slot.fd, meta, job.body, backstop);
    if (got == FrameStatus::closed) {
      std::string how;
      reap(slot, true, &how);
      // Killed by abort_running as it took the job: not delivered again to a fresh worker.
      if (aborting()) return drain_stopped_answer(job, queue_ms);
      metrics_.count_worker_restart("crashed");
      log_worker_fault("worker had died (" + how + ") before it took the request; replaced", job.request_id);
      if (!spawn(slot, error, backstop)) slot.next_spawn_attempt = Clock::now();  // the next delivery tries again
      if (delivery < kMaxDeliveries) continue;
      JobAnswer a =
          server_answer(api::ErrorCode::internal_error,
                        "every worker process given this request had died before it took it (" + how + ")",
                        job.request_id, {{"worker_exit", how}});
      a.queue_ms = queue_ms;
      a.method = job.method;
      return a;
    }
    // Busy from the receipt on, when the worker has the job (tests wait for that before they kill one).
    const bool taken = got == FrameStatus::ok;
    if (taken) ++busy_;
    if (taken && slot.reserved && config_.spare_workers > 0) {
      // Overdue once spare_after has passed without the worker's first frame (its notice or its
      // answer), which this poll leaves unread for read_answer.
      const Clock::time_point overdue_at = std::min(sent_at + config_.spare_after, backstop);
      int ready;
      do {
        const long long wait_ms =
            std::max<long long>(0, std::chrono::ceil<std::chrono::milliseconds>(overdue_at - Clock::now()).count());
        pollfd p{slot.fd, POLLIN, 0};
        ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(wait_ms, 1 << 30)));
      } while (ready < 0 && errno == EINTR);
      if (ready == 0 && Clock::now() < backstop) {
        mark_overdue(slot);
        metrics_.count_overdue();
      }
    }
    std::string answer_meta, answer_body;
    if (got == FrameStatus::ok) got = read_answer(slot.fd, answer_meta, answer_body, backstop);
    JobAnswer a;
    std::string malformed;
    if (got == FrameStatus::ok) {
      api::Expected<api::WorkerAnswerMeta> m = api::parse_worker_answer_meta(answer_meta);
      if (m) {
        a.reached_worker = true;
        a.http_status = m->http_status;
        a.body = std::move(answer_body);
        a.code = std::move(m->code);
        a.method = m->method.empty() ? job.method : std::move(m->method);
        a.plan_status = std::move(m->status);
        a.iterations = m->iterations;
        a.linear_solver = std::move(m->linear_solver);
        a.linear_solver_fallbacks = m->linear_solver_fallbacks;
        a.solve_ms = m->solve_ms;
        a.total_ms = m->total_ms;
        a.worker_ms = m->worker_ms;
        a.exchange_ms = ms_between(sent_at, Clock::now());
        a.queue_ms = queue_ms;
        a.recycle_worker = m->recycle;
        if (taken) --busy_;
        return a;
      }
      malformed = m.error().message;
    } else if (got == FrameStatus::error) {
      malformed = "the channel to it failed, or it sent something other than frames";
    }
    // The worker is lost to this job: replace it, and answer the job alone.
    std::string how;
    reap(slot, true, &how);
    if (aborting()) {
      // Stopped at the drain's deadline (abort_running): the server is going, not the worker failing.
      if (taken) --busy_;
      return drain_stopped_answer(job, queue_ms);
    }
    if (got == FrameStatus::timed_out) {
      metrics_.count_worker_restart("hung");
      log_worker_fault("worker did not answer by the deadline; killed and replaced", job.request_id);
      a = server_answer(api::ErrorCode::time_limit_exceeded,
                        "the worker did not answer within the time limit and was stopped", job.request_id,
                        {{"queue_ms", queue_ms}});
    } else if (!malformed.empty()) {
      // A broken worker, not a broken request (and never an exception: in a dispatcher thread
      // that would end the server).
      metrics_.count_worker_restart("bad_answer");
      log_worker_fault("worker sent a malformed answer (" + malformed + "); replaced", job.request_id);
      a = server_answer(api::ErrorCode::internal_error,
                        "the worker process planning this request sent a malformed answer; it was replaced",
                        job.request_id, {{"worker_answer", malformed}});
    } else {
      metrics_.count_worker_restart("crashed");
      log_worker_fault("worker died (" + how + "); replaced", job.request_id);
      a = server_answer(api::ErrorCode::internal_error, "the worker process planning this request died (" + how + ")",
                        job.request_id, {{"worker_exit", how}});
    }
    // Replaced by the slot's dispatcher once the slot is given back (release wakes it): a start
    // waits ~20 ms for the new worker's hello, which this answer need not (a hung worker's 504
    // must come within the grace of its deadline).
    slot.next_spawn_attempt = Clock::now();
    if (taken) --busy_;
    a.queue_ms = queue_ms;
    a.method = job.method;
    return a;
  }
}

int WorkerPool::queue_depth() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(light_queue_.size() + heavy_queue_.size());
}

int WorkerPool::heavy_queue_depth() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(heavy_queue_.size());
}

bool WorkerPool::wait_idle(Clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mutex_);
  return idle_changed_.wait_until(lock, deadline,
                                   [&] { return light_queue_.empty() && heavy_queue_.empty() && running_ == 0; });
}

std::deque<std::shared_ptr<PlanJob>> WorkerPool::take_queued() {
  std::deque<std::shared_ptr<PlanJob>> left;
  left.swap(light_queue_);
  left.insert(left.end(), heavy_queue_.begin(), heavy_queue_.end());
  heavy_queue_.clear();
  return left;
}

void WorkerPool::refuse(const std::deque<std::shared_ptr<PlanJob>>& jobs) {
  for (const auto& job : jobs) {
    std::lock_guard<std::mutex> lock(job->mutex);
    if (job->state != PlanJob::State::queued) continue;
    job->answer = shutting_down_answer(job->request_id);
    job->state = PlanJob::State::done;
    job->changed.notify_all();
  }
}

bool WorkerPool::stopping() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stopping_;
}

bool WorkerPool::aborting() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return aborting_;
}

JobAnswer WorkerPool::drain_stopped_answer(const PlanJob& job, double queue_ms) const {
  JobAnswer a = server_answer(api::ErrorCode::shutting_down,
                              "the server is shutting down: the plan was stopped at the end of its drain timeout",
                              job.request_id);
  a.queue_ms = queue_ms;
  a.method = job.method;
  return a;
}

int WorkerPool::abort_running() {
  std::deque<std::shared_ptr<PlanJob>> left;
  int stopped = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    aborting_ = true;
    stopping_ = true;
    left = take_queued();
    queue_changed_.notify_all();
    for (const pid_t pid : starting_) ::kill(pid, SIGKILL);
    // Under mutex_ the pid is the holder's worker and not yet waited for: reap clears it under
    // mutex_ before its waitpid, so while it is set the process, even if it has ended, is a
    // zombie whose pid no other process can have.
    for (const auto& slot : slots_)
      if (slot->planning && slot->pid > 0 && ::kill(slot->pid, SIGKILL) == 0) ++stopped;
  }
  refuse(left);
  return stopped;
}

void WorkerPool::stop() {
  std::deque<std::shared_ptr<PlanJob>> left;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_ && slots_.empty()) return;
    stopping_ = true;
    left = take_queued();
    queue_changed_.notify_all();
    for (const pid_t pid : starting_) ::kill(pid, SIGKILL);  // a start that hangs must not hold the joins below
  }
  refuse(left);
  for (auto& slot : slots_)
    if (slot->dispatcher.joinable()) slot->dispatcher.join();
  {
    // Jobs that skipped the queue run on their submitters' threads; they end by their backstop,
    // as a dispatcher's do.
    std::unique_lock<std::mutex> lock(mutex_);
    idle_changed_.wait(lock, [&] {
      return std::none_of(slots_.begin(), slots_.end(), [](const auto& slot) { return slot->planning; });
    });
  }
  for (auto& slot : slots_) reap(*slot, false, nullptr);
  slots_.clear();
}

std::vector<pid_t> WorkerPool::worker_pids() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<pid_t> pids;
  for (const auto& slot : slots_)
    if (!slot->spare) pids.push_back(slot->pid);
  return pids;
}

std::vector<pid_t> WorkerPool::spare_pids() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<pid_t> pids;
  for (const auto& slot : slots_)
    if (slot->spare) pids.push_back(slot->pid);
  return pids;
}

}  // namespace armplan::server
