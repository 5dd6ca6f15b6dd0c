#include "scaleout/workload.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <sstream>
#include <utility>

#include "armplan/api/limits.hpp"
#include "common/catalogue.hpp"
#include "common/percentile.hpp"
#include "common/plan_checks.hpp"

namespace armplan::scaleout {
namespace {

void make_cheap(PlanRequest& r) {
  // The service is under test, not the formulation: the seed's (end effector at the steps) keeps a
  // plan at milliseconds, as a load test needs (the whole arm along the motion is ~100x dearer).
  r = armplan::testing::with_seed_formulation(r);
  // The contract's largest budget: under load a request waits in a replica's queue, and a plan must
  // not depend on how long (the budget is only ever hit by a broken run).
  r.solver.time_limit_ms = api::limits::kMaxTimeLimitMs;
  if (r.method == Method::direct) {
    r.solver.starting_strategy = StartingStrategy::multi_start;
    r.solver.max_starts = 1;  // the nearest IK path only (13 iterations on the seed instead of 77)
  } else {
    r.mpc.horizon = 6;
    r.mpc.terminal_weight = 1.0;  // reaches in far fewer steps (docs/performance.md: seed 143 -> 45 steps)
    r.mpc.stop_distance_m = 0.005;
    r.mpc.max_steps = 80;         // step_limit is a plan too
    r.solver.max_starts = 1;
  }
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

struct Differ {
  explicit Differ(double t) : tolerance(t) {}
  double tolerance;
  bool bitwise = true;
  std::vector<std::string> out;
  std::string first_inexact;
  void value(const std::string& what, double e, double g) {
    if (same_bits(e, g)) return;
    if (bitwise) {
      std::ostringstream s;
      s.precision(17);
      s << what << ": expected " << e << ", got " << g;
      first_inexact = s.str();
    }
    bitwise = false;
    if (!(std::abs(e - g) <= tolerance * std::max(1.0, std::abs(e)))) {
      std::ostringstream s;
      s.precision(17);
      s << what << ": expected " << e << ", got " << g;
      if (out.size() < 8) out.push_back(s.str());
    }
  }
  void rows(const std::string& what, const std::vector<std::vector<double>>& e, const std::vector<std::vector<double>>& g) {
    if (e.size() != g.size()) return out.push_back(what + ": " + std::to_string(g.size()) + " rows, expected " + std::to_string(e.size()));
    for (size_t k = 0; k < e.size(); ++k) {
      if (e[k].size() != g[k].size()) return out.push_back(what + "[" + std::to_string(k) + "] has the wrong size");
      for (size_t j = 0; j < e[k].size(); ++j) value(what + "[" + std::to_string(k) + "][" + std::to_string(j) + "]", e[k][j], g[k][j]);
    }
  }
};

}  // namespace

std::vector<PoolEntry> make_pool(std::uint64_t seed, int count) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<PoolEntry> pool;
  Planner planner;
  const PlanRequest seed_direct = armplan::testing::seed_request(Method::direct);
  for (int i = 0; static_cast<int>(pool.size()) < count && i < 4 * count; ++i) {
    PoolEntry e;
    const Method method = (i == 1 || i % 3 == 2) ? Method::mpc : Method::direct;
    const std::string suffix = std::string("_") + to_string(method);
    if (i < 2) {
      e.name = "seed" + suffix;
      e.request = armplan::testing::seed_request(method);
    } else if (i % 2 == 0) {
      // The seed scenario moved about: start, target and obstacles.
      e.name = "seed_variant_" + std::to_string(i) + suffix;
      PlanRequest r = seed_direct;
      r.method = method;
      for (;;) {
        r.problem.start_rad = seed_direct.problem.start_rad;
        for (double& q : r.problem.start_rad) q += 0.15 * u(rng);
        r.problem.target_m = seed_direct.problem.target_m + 0.04 * Eigen::Vector3d(u(rng), u(rng), u(rng));
        for (size_t k = 0; k < r.problem.obstacles.size(); ++k) {
          r.problem.obstacles[k].center_m = seed_direct.problem.obstacles[k].center_m + 0.03 * Eigen::Vector3d(u(rng), u(rng), u(rng));
          r.problem.obstacles[k].radius_m = 0.095 + 0.015 * u(rng);
        }
        if (!check_request(r)) break;
      }
      e.request = r;
    } else {
      // Holdout-like: problems of the same family that no test or benchmark tunes for.
      e.name = "holdout_" + std::to_string(i) + suffix;
      e.request = armplan::testing::random_puma_request(rng, method);
    }
    if (method == Method::direct) e.request.direct.terminal_time_s = 3.0 + static_cast<double>(i % 3);
    make_cheap(e.request);
    e.expected = planner.plan(e.request);
    if (!is_plan(e.expected.status) || !armplan::testing::plan_violations(e.request, e.expected).empty()) continue;
    pool.push_back(std::move(e));
  }
  return pool;
}

std::vector<std::string> plan_differences(const PlanResult& e, const PlanResult& g, double tolerance, bool& bitwise,
                                          std::string* inexact) {
  Differ d(tolerance);
  if (e.method != g.method) d.out.push_back("method differs");
  if (e.status != g.status) d.out.push_back(std::string("status ") + to_string(g.status) + ", expected " + to_string(e.status));
  if (e.steps != g.steps) d.out.push_back("steps " + std::to_string(g.steps) + ", expected " + std::to_string(e.steps));
  if (e.reached != g.reached) d.out.push_back("reached differs");
  if (e.iterations != g.iterations)
    d.out.push_back("iterations " + std::to_string(g.iterations) + ", expected " + std::to_string(e.iterations));
  if (e.step_iterations != g.step_iterations) d.out.push_back("step_iterations differ");
  if (e.chosen_start != g.chosen_start) d.out.push_back("chosen_start differs");
  if (e.ipopt_status != g.ipopt_status) d.out.push_back("ipopt_status " + g.ipopt_status + ", expected " + e.ipopt_status);
  if (!d.out.empty()) {
    bitwise = false;
    return d.out;
  }
  d.value("dt", e.dt_s, g.dt_s);
  d.rows("controls", e.controls_rad_s, g.controls_rad_s);
  d.rows("joints", e.joints_rad, g.joints_rad);
  if (e.end_effector_m.size() != g.end_effector_m.size()) {
    d.out.push_back("end_effector has the wrong length");
  } else {
    for (size_t k = 0; k < e.end_effector_m.size(); ++k)
      for (int m = 0; m < 3; ++m) d.value("end_effector[" + std::to_string(k) + "]", e.end_effector_m[k][m], g.end_effector_m[k][m]);
  }
  d.rows("distance_to_target", {e.distance_to_target_m}, {g.distance_to_target_m});
  d.value("final_distance", e.final_distance_m, g.final_distance_m);
  d.value("cost", e.cost, g.cost);
  if (e.min_clearance_m.has_value() != g.min_clearance_m.has_value()) d.out.push_back("min_clearance presence differs");
  else if (e.min_clearance_m) d.value("min_clearance", *e.min_clearance_m, *g.min_clearance_m);
  bitwise = d.bitwise && d.out.empty();
  if (!bitwise && d.out.empty() && inexact != nullptr) *inexact = d.first_inexact;
  return d.out;
}

LoadRun::LoadRun(Client& client, const std::vector<PoolEntry>& pool, LoadOptions options)
    : client_(client), pool_(pool), options_(std::move(options)) {
  std::mt19937_64 rng(options_.seed);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(pool_.size()) - 1);
  picks_.resize(static_cast<size_t>(options_.max_requests));
  for (int& p : picks_) p = pick(rng);
  outcomes_.resize(picks_.size());
}

LoadRun::~LoadRun() {
  stop();
  join();
}

void LoadRun::start() {
  start_ = Clock::now();
  running_ = options_.concurrency;
  for (int t = 0; t < options_.concurrency; ++t) threads_.emplace_back([this] { loop(); });
}

void LoadRun::loop() {
  for (;;) {
    if (stop_.load()) break;
    const int i = next_.fetch_add(1);
    if (i >= options_.max_requests) break;
    Outcome& o = outcomes_[static_cast<size_t>(i)];
    o.pool_index = picks_[static_cast<size_t>(i)];
    const PoolEntry& entry = pool_[static_cast<size_t>(o.pool_index)];
    o.request_id = options_.id_prefix + std::to_string(i);
    o.start_s = since_start(Clock::now());
    const ClientResult<PlanReply> reply = client_.plan(entry.request, o.request_id);
    o.end_s = since_start(Clock::now());
    if (reply) {
      o.plan = true;
      o.attempts = reply->attempts;
      o.http_status = reply->http_status;
      std::vector<std::string> bad = armplan::testing::plan_violations(entry.request, reply->result);
      const std::vector<std::string> differences = plan_differences(entry.expected, reply->result, options_.tolerance, o.bitwise, &o.inexact);
      bad.insert(bad.end(), differences.begin(), differences.end());
      o.correct = bad.empty();
      if (!bad.empty()) {
        o.error = entry.name + ":";
        for (size_t k = 0; k < bad.size() && k < 4; ++k) o.error += " " + bad[k] + ";";
      }
    } else {
      o.attempts = reply.error().attempts;
      o.http_status = reply.error().http_status;
      o.error = entry.name + ": " + client_error_body(reply.error()).dump();
    }
    o.done = true;
    {
      // Under the mutex, so that a waiter between its check and its wait cannot miss the change.
      std::lock_guard<std::mutex> lock(mutex_);
      completed_.fetch_add(1);
    }
    changed_.notify_all();
  }
  std::lock_guard<std::mutex> lock(mutex_);
  --running_;
  changed_.notify_all();
}

bool LoadRun::wait_completed(int n, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return completed_.load() >= n || running_ == 0; }) && completed_.load() >= n;
}

bool LoadRun::wait_done(Clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_until(lock, deadline, [&] { return running_ == 0; });
}

void LoadRun::join() {
  for (std::thread& t : threads_)
    if (t.joinable()) t.join();
  threads_.clear();
  // Requests never sent (stopped early) are dropped from the outcomes.
  const int sent = std::min(next_.load(), options_.max_requests);
  if (static_cast<int>(outcomes_.size()) > sent) outcomes_.resize(static_cast<size_t>(sent));
}

LoadSummary summarize(const std::vector<Outcome>& outcomes) {
  LoadSummary s;
  s.sent = static_cast<int>(outcomes.size());
  for (const Outcome& o : outcomes) {
    if (!o.done) {
      ++s.unfinished;
      continue;
    }
    s.wall_s = std::max(s.wall_s, o.end_s);
    s.max_latency_s = std::max(s.max_latency_s, o.end_s - o.start_s);
    if (o.plan) {
      ++s.plans;
      if (o.attempts > 1) ++s.client_retried;
      if (o.correct) {
        ++s.correct;
        if (o.bitwise) ++s.bitwise;
      } else {
        ++s.wrong;
      }
    } else {
      ++s.failed;
    }
    if (o.correct && !o.bitwise && s.first_inexact.empty()) s.first_inexact = o.request_id + " " + o.inexact;
    if (!o.correct && s.first_problems.size() < 10) s.first_problems.push_back(o.request_id + " " + o.error);
  }
  return s;
}

double rate_between(const std::vector<Outcome>& outcomes, double from_s, double to_s) {
  if (to_s <= from_s) return 0.0;
  int n = 0;
  for (const Outcome& o : outcomes)
    if (o.done && o.end_s >= from_s && o.end_s < to_s) ++n;
  return n / (to_s - from_s);
}

double nth_completion_s(const std::vector<Outcome>& outcomes, int n) {
  std::vector<double> ends;
  for (const Outcome& o : outcomes)
    if (o.done) ends.push_back(o.end_s);
  if (ends.empty() || n < 1) return 0.0;
  std::sort(ends.begin(), ends.end());
  return ends[static_cast<size_t>(std::min<int>(n, static_cast<int>(ends.size())) - 1)];
}

double latency_percentile_ms(const std::vector<Outcome>& outcomes, double p) {
  std::vector<double> v;
  for (const Outcome& o : outcomes)
    if (o.done && o.plan) v.push_back(1000.0 * (o.end_s - o.start_s));
  return testing::percentile(std::move(v), p);
}

}  // namespace armplan::scaleout
