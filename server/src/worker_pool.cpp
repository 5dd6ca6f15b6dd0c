#include "armplan/server/worker_pool.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <nlohmann/json.hpp>

#include "armplan/api/error.hpp"
#include "armplan/server/frame.hpp"
#include "armplan/server/log.hpp"

extern char** environ;

namespace armplan::server {
namespace {

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// The error body {"error": {...}, "request_id": ...} for failures the server itself decides.
std::string server_error_body(const std::string& code, const std::string& message, const std::string& request_id,
                              const nlohmann::json& details) {
  nlohmann::json body = {{"error", {{"code", code}, {"message", message}, {"details", details}}}};
  if (!request_id.empty()) body["request_id"] = request_id;
  return api::dump_json(body);
}

JobAnswer server_answer(const std::string& code, const std::string& message, const std::string& request_id,
                        nlohmann::json details = nlohmann::json::object()) {
  JobAnswer a;
  const std::optional<api::ErrorCode> c = api::error_code_from_string(code);
  a.http_status = c ? api::http_status(*c) : 500;
  a.code = code;
  a.body = server_error_body(code, message, request_id, details);
  return a;
}

}  // namespace

WorkerPool::WorkerPool(PoolConfig config, Metrics& metrics) : config_(std::move(config)), metrics_(metrics) {}

WorkerPool::~WorkerPool() { stop(); }

bool WorkerPool::spawn(Slot& slot, std::string& error) {
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, fds) != 0) {
    error = std::string("socketpair: ") + std::strerror(errno);
    return false;
  }
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  // The worker's channel is fd 3; nothing else of ours (listening sockets, other workers'
  // channels) may leak into it.
  posix_spawn_file_actions_adddup2(&actions, fds[1], 3);
  posix_spawn_file_actions_addclosefrom_np(&actions, 4);
  const std::string parent = std::to_string(::getpid());
  char* argv[] = {const_cast<char*>(config_.worker_executable.c_str()), const_cast<char*>(parent.c_str()), nullptr};
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, config_.worker_executable.c_str(), &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  if (rc != 0) {
    ::close(fds[0]);
    error = "cannot start worker " + config_.worker_executable + ": " + std::strerror(rc);
    return false;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  slot.pid = pid;
  slot.fd = fds[0];
  ++alive_;
  return true;
}

void WorkerPool::reap(Slot& slot, bool kill_first, std::string* how) {
  pid_t pid;
  int fd;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    pid = slot.pid;
    fd = slot.fd;
    slot.pid = -1;
    slot.fd = -1;
  }
  if (pid < 0) return;
  if (kill_first) ::kill(pid, SIGKILL);
  ::close(fd);  // a healthy worker reads EOF and exits
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  --alive_;
  if (how) {
    if (WIFSIGNALED(status)) *how = std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" + ::strsignal(WTERMSIG(status)) + ")";
    else if (WIFEXITED(status)) *how = "exited with code " + std::to_string(WEXITSTATUS(status));
  }
}

bool WorkerPool::start(std::string& error) {
  for (int i = 0; i < config_.workers; ++i) {
    auto slot = std::make_unique<Slot>();
    if (!spawn(*slot, error)) {
      slots_.clear();
      return false;
    }
    slots_.push_back(std::move(slot));
  }
  for (size_t i = 0; i < slots_.size(); ++i) slots_[i]->dispatcher = std::thread([this, i] { dispatch_loop(i); });
  return true;
}

WorkerPool::Admission WorkerPool::submit(const std::shared_ptr<PlanJob>& job) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stopping_) return Admission::stopped;
  // Waiting jobs beyond the capacity are refused at once: the queue never grows without bound.
  if (static_cast<int>(queue_.size()) >= config_.queue_capacity + config_.workers - running_.load())
    return Admission::queue_full;
  queue_.push_back(job);
  queue_changed_.notify_one();
  return Admission::accepted;
}

JobAnswer WorkerPool::wait(const std::shared_ptr<PlanJob>& job) {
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
    for (auto it = queue_.begin(); it != queue_.end(); ++it)
      if (*it == job) {
        queue_.erase(it);
        break;
      }
  }
  metrics_.observe_queue_timeout();
  JobAnswer a = server_answer("time_limit_exceeded", "the time limit passed while the request waited for a worker",
                              job->request_id, {{"queue_ms", ms_between(job->arrival, Clock::now())}});
  a.queue_ms = ms_between(job->arrival, Clock::now());
  a.method = job->method;
  return a;
}

void WorkerPool::dispatch_loop(size_t index) {
  Slot& slot = *slots_[index];
  for (;;) {
    std::shared_ptr<PlanJob> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      queue_changed_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (queue_.empty()) return;  // stopping, and nothing left
      job = queue_.front();
      queue_.pop_front();
      ++running_;
    }
    {
      std::lock_guard<std::mutex> lock(job->mutex);
      if (job->state == PlanJob::State::cancelled) {
        --running_;
        continue;
      }
      job->state = PlanJob::State::running;
      job->changed.notify_all();
    }
    ++busy_;
    JobAnswer answer;
    bool stopping;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping = stopping_;
    }
    if (stopping && Clock::now() >= job->deadline) {
      answer = server_answer("shutting_down", "the server is shutting down", job->request_id);
    } else {
      answer = run_on_worker(slot, *job);
    }
    --busy_;
    {
      std::lock_guard<std::mutex> lock(job->mutex);
      job->answer = std::move(answer);
      job->state = PlanJob::State::done;
      job->changed.notify_all();
    }
    --running_;
    queue_changed_.notify_all();  // wait_idle() listens too
  }
}

JobAnswer WorkerPool::run_on_worker(Slot& slot, PlanJob& job) {
  const Clock::time_point now = Clock::now();
  const double queue_ms = ms_between(job.arrival, now);
  const double left_ms = ms_between(now, job.deadline);
  if (left_ms <= 0) {
    metrics_.observe_queue_timeout();
    JobAnswer a = server_answer("time_limit_exceeded", "the time limit passed while the request waited for a worker",
                                job.request_id, {{"queue_ms", queue_ms}});
    a.queue_ms = queue_ms;
    a.method = job.method;
    return a;
  }
  std::string error;
  if (slot.pid < 0 && !spawn(slot, error)) {
    metrics_.count_worker_restart("spawn_failed");
    return server_answer("internal_error", "no worker process could be started: " + error, job.request_id);
  }
  const nlohmann::json meta = {{"request_id", job.request_id}, {"time_limit_ms", left_ms}, {"queue_ms", queue_ms}};
  FrameStatus sent = write_frame(slot.fd, meta.dump());
  if (sent == FrameStatus::ok) sent = write_frame(slot.fd, job.body);
  std::string answer_meta, answer_body;
  FrameStatus got = FrameStatus::closed;
  if (sent == FrameStatus::ok) {
    const Clock::time_point backstop = job.deadline + config_.kill_grace;
    got = read_frame(slot.fd, answer_meta, backstop);
    if (got == FrameStatus::ok) got = read_frame(slot.fd, answer_body, backstop);
  }
  if (got == FrameStatus::ok) {
    const nlohmann::json m = nlohmann::json::parse(answer_meta, nullptr, false);
    if (m.is_object() && m.contains("http_status")) {
      JobAnswer a;
      a.reached_worker = true;
      a.http_status = m["http_status"].get<int>();
      a.body = std::move(answer_body);
      a.code = m.value("code", "");
      a.method = m.value("method", job.method);
      a.plan_status = m.value("status", "");
      a.iterations = m.value("iterations", 0);
      a.linear_solver = m.value("linear_solver", "");
      a.linear_solver_fallbacks = m.value("linear_solver_fallbacks", 0);
      a.solve_ms = m.value("solve_ms", 0.0);
      a.queue_ms = queue_ms;
      return a;
    }
    got = FrameStatus::error;
  }
  // The worker is lost to this job: replace it, and answer the job alone.
  std::string how;
  const bool hung = got == FrameStatus::timed_out;
  reap(slot, true, &how);
  metrics_.count_worker_restart(hung ? "hung" : "crashed");
  log_worker_fault(hung ? "worker did not answer by the deadline; killed and replaced" : "worker died (" + how + "); replaced",
                   job.request_id);
  std::string respawn_error;
  spawn(slot, respawn_error);  // if this fails the next job retries, and counts spawn_failed
  JobAnswer a = hung ? server_answer("time_limit_exceeded",
                                     "the worker did not answer within the time limit and was stopped", job.request_id,
                                     {{"queue_ms", queue_ms}})
                     : server_answer("internal_error", "the worker process planning this request died (" + how + ")",
                                     job.request_id, {{"worker_exit", how}});
  a.queue_ms = queue_ms;
  a.method = job.method;
  return a;
}

int WorkerPool::queue_depth() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return static_cast<int>(queue_.size());
}

bool WorkerPool::wait_idle(Clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mutex_);
  return queue_changed_.wait_until(lock, deadline, [&] { return queue_.empty() && running_.load() == 0; });
}

void WorkerPool::stop() {
  std::deque<std::shared_ptr<PlanJob>> left;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_ && slots_.empty()) return;
    stopping_ = true;
    left.swap(queue_);
    queue_changed_.notify_all();
  }
  for (const auto& job : left) {
    std::lock_guard<std::mutex> lock(job->mutex);
    if (job->state != PlanJob::State::queued) continue;
    job->answer = server_answer("shutting_down", "the server is shutting down", job->request_id);
    job->state = PlanJob::State::done;
    job->changed.notify_all();
  }
  for (auto& slot : slots_)
    if (slot->dispatcher.joinable()) slot->dispatcher.join();
  for (auto& slot : slots_) reap(*slot, false, nullptr);
  slots_.clear();
}

std::vector<pid_t> WorkerPool::worker_pids() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<pid_t> pids;
  for (const auto& slot : slots_) pids.push_back(slot->pid);
  return pids;
}

}  // namespace armplan::server
