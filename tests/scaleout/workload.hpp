#pragma once
// The scale-out test's load: a pool of cheap, varied plan requests with the plan each must get
// (computed in this process, once), and a closed-loop driver that sends them through armplan::Client
// from many threads and checks every answer as it comes.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "armplan/client/client.hpp"
#include "armplan/solver/planner.hpp"

namespace armplan::scaleout {

using Clock = std::chrono::steady_clock;

struct PoolEntry {
  std::string name;      // "seed_direct", "seed_variant_7_mpc", "holdout_12_direct", ...
  PlanRequest request;
  PlanResult expected;   // planned in this process
};

// `count` requests from a fixed seed: the seed scenario with both methods, seed variants (start,
// target and obstacles moved) and holdout-like random PUMA 560 problems (tests/common's
// random_puma_request), about a third of them MPC. Each is made cheap (direct: the nearest IK path
// as the only start, T of 3-5 s; MPC: horizon 6, terminal weight 1, stop at 5 mm, at most 80 steps)
// and given the contract's largest time limit, so that waiting in a queue never changes a plan.
// Planned here with one Planner; only requests that get a plan (and a plan that passes
// plan_violations) are kept, so every entry must come back as exactly that plan.
std::vector<PoolEntry> make_pool(std::uint64_t seed, int count);

// How `got` differs from `expected` (empty when equal): status, method, steps, every trajectory
// value and figure within `tolerance` (absolute, scaled by max(1, |value|)), iterations exactly.
// `bitwise` is set to whether every double is bit for bit the same; when it is not but the plans are
// equal within `tolerance`, `inexact` (if given) names the first value that differs.
std::vector<std::string> plan_differences(const PlanResult& expected, const PlanResult& got, double tolerance, bool& bitwise,
                                          std::string* inexact = nullptr);

struct Outcome {
  int pool_index = -1;
  std::string request_id;
  double start_s = 0, end_s = 0;  // since the run's start
  bool done = false;   // the call returned
  bool plan = false;   // a 200 with a plan
  bool correct = false;  // ... that passes plan_violations and equals the expected plan
  bool bitwise = false;
  int attempts = 0;
  int http_status = 0;
  std::string error;   // the client's error body, or what is wrong with the plan
  std::string inexact;  // a correct plan that is not bit for bit the expected one: the first difference
};

struct LoadOptions {
  int concurrency = 16;
  int max_requests = 2000;  // never more
  std::uint64_t seed = 1;   // which pool entry each request sends
  std::string id_prefix = "scaleout-";
  double tolerance = 1e-9;
};

class LoadRun {
 public:
  LoadRun(Client& client, const std::vector<PoolEntry>& pool, LoadOptions options);
  ~LoadRun();
  LoadRun(const LoadRun&) = delete;
  LoadRun& operator=(const LoadRun&) = delete;

  void start();
  // Sends no new request after this (requests in flight finish).
  void stop() { stop_ = true; }
  int completed() const { return completed_.load(); }
  // Until `n` requests completed (or every thread ended); false on timeout.
  bool wait_completed(int n, std::chrono::milliseconds timeout);
  // Until every thread ended; false when some still run at the deadline (a hang).
  bool wait_done(Clock::time_point deadline);
  // Joins the threads (after wait_done succeeded, or after the calls were unblocked).
  void join();

  Clock::time_point start_time() const { return start_; }
  double since_start(Clock::time_point t) const { return std::chrono::duration<double>(t - start_).count(); }
  // Only after join(): one per request sent, in the order they were issued.
  const std::vector<Outcome>& outcomes() const { return outcomes_; }

 private:
  void loop();

  Client& client_;
  const std::vector<PoolEntry>& pool_;
  LoadOptions options_;
  std::vector<int> picks_;
  std::vector<Outcome> outcomes_;
  std::vector<std::thread> threads_;
  std::atomic<int> next_{0};
  std::atomic<int> completed_{0};
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::condition_variable changed_;
  int running_ = 0;
  Clock::time_point start_;
};

struct LoadSummary {
  int sent = 0, plans = 0, correct = 0, bitwise = 0, wrong = 0, failed = 0, unfinished = 0;
  int client_retried = 0;  // plans that took the client more than one attempt
  double wall_s = 0, max_latency_s = 0;
  std::vector<std::string> first_problems;  // up to 10 descriptions
  std::string first_inexact;  // the first correct plan that is not bit for bit the expected one
};
LoadSummary summarize(const std::vector<Outcome>& outcomes);

// Completed requests per second whose end lies in [from_s, to_s).
double rate_between(const std::vector<Outcome>& outcomes, double from_s, double to_s);
// The time (s since the run's start) at which the n-th request (1-based, by end time) completed.
double nth_completion_s(const std::vector<Outcome>& outcomes, int n);
// Percentile (0..100) of the successful requests' latencies (end - start), in ms.
double latency_percentile_ms(const std::vector<Outcome>& outcomes, double p);

}  // namespace armplan::scaleout
