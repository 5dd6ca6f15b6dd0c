#include "armplan/server/metrics.hpp"

#include <cmath>
#include <sstream>

namespace armplan::server {
namespace {

const std::vector<double> kLatencyBuckets = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25,
                                             0.5,   1.0,    2.5,   5.0,  10.0,  30.0, 60.0};
const std::vector<double> kIterationBuckets = {5, 10, 20, 50, 100, 200, 500, 1000, 3000, 10000};

std::string number(double v) {
  if (std::isinf(v)) return v > 0 ? "+Inf" : "-Inf";
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

Histogram& slot(std::map<std::string, Histogram>& m, const std::string& key, const std::vector<double>& buckets) {
  auto it = m.find(key);
  if (it == m.end()) it = m.emplace(key, Histogram(buckets)).first;
  return it->second;
}

}  // namespace

Histogram::Histogram(std::vector<double> upper_bounds)
    : bounds_(std::move(upper_bounds)), counts_(bounds_.size() + 1, 0) {}

void Histogram::observe(double value) {
  size_t i = 0;
  while (i < bounds_.size() && value > bounds_[i]) ++i;
  ++counts_[i];
  sum_ += value;
  ++count_;
}

void Histogram::render(std::string& out, const std::string& name, const std::string& labels) const {
  unsigned long long cumulative = 0;
  const std::string sep = labels.empty() ? "" : ",";
  for (size_t i = 0; i <= bounds_.size(); ++i) {
    cumulative += counts_[i];
    const std::string le = i < bounds_.size() ? number(bounds_[i]) : "+Inf";
    out += name + "_bucket{" + labels + sep + "le=\"" + le + "\"} " + std::to_string(cumulative) + "\n";
  }
  const std::string braces = labels.empty() ? "" : "{" + labels + "}";
  out += name + "_sum" + braces + " " + number(sum_) + "\n";
  out += name + "_count" + braces + " " + std::to_string(count_) + "\n";
}

void Metrics::count_request(const std::string& route, int http_status) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++requests_[{route, http_status}];
}

void Metrics::observe_plan(const std::string& method, double queue_s, double solve_s, int iterations,
                           const std::string& outcome) {
  std::lock_guard<std::mutex> lock(mutex_);
  slot(queue_seconds_, method, kLatencyBuckets).observe(queue_s);
  slot(solve_seconds_, method, kLatencyBuckets).observe(solve_s);
  slot(iterations_, method, kIterationBuckets).observe(iterations);
  ++plans_[{method, outcome}];
}

void Metrics::observe_linear_solver(const std::string& linear_solver, int fallbacks) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (linear_solver == "armplan_ldl" || linear_solver == "mumps") ++linear_solver_plans_[linear_solver];
  if (fallbacks > 0) linear_solver_fallbacks_ += static_cast<unsigned long long>(fallbacks);
}

void Metrics::count_abandoned() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++abandoned_;
}

void Metrics::count_overdue() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++overdue_;
}

void Metrics::observe_queue_timeout() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++queue_timeouts_;
}

void Metrics::count_worker_restart(const std::string& reason) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++restarts_[reason];
}

void Metrics::count_overload() {
  std::lock_guard<std::mutex> lock(mutex_);
  ++overloads_;
}

std::string Metrics::render(const Gauges& g) const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::string out;
  out += "# HELP armplan_http_requests_total HTTP requests answered, by route and status.\n";
  out += "# TYPE armplan_http_requests_total counter\n";
  for (const auto& [key, n] : requests_)
    out += "armplan_http_requests_total{route=\"" + key.first + "\",status=\"" + std::to_string(key.second) + "\"} " +
           std::to_string(n) + "\n";
  out += "# HELP armplan_plans_total Plans answered by a worker, by method and outcome (status or error code).\n";
  out += "# TYPE armplan_plans_total counter\n";
  for (const auto& [key, n] : plans_)
    out += "armplan_plans_total{method=\"" + key.first + "\",outcome=\"" + key.second + "\"} " + std::to_string(n) + "\n";
  out += "# HELP armplan_plan_queue_seconds Time a plan waited for a worker.\n";
  out += "# TYPE armplan_plan_queue_seconds histogram\n";
  for (const auto& [method, h] : queue_seconds_) h.render(out, "armplan_plan_queue_seconds", "method=\"" + method + "\"");
  out += "# HELP armplan_plan_solve_seconds Time inside Ipopt for one plan.\n";
  out += "# TYPE armplan_plan_solve_seconds histogram\n";
  for (const auto& [method, h] : solve_seconds_) h.render(out, "armplan_plan_solve_seconds", "method=\"" + method + "\"");
  out += "# HELP armplan_ipopt_iterations Ipopt iterations of one plan (all starts and steps).\n";
  out += "# TYPE armplan_ipopt_iterations histogram\n";
  for (const auto& [method, h] : iterations_) h.render(out, "armplan_ipopt_iterations", "method=\"" + method + "\"");
  out += "# HELP armplan_plans_by_linear_solver_total Plans by the linear solver Ipopt factorised with (mumps: "
         "armplan_ldl was unavailable or asked against).\n";
  out += "# TYPE armplan_plans_by_linear_solver_total counter\n";
  for (const char* solver : {"armplan_ldl", "mumps"}) {
    const auto it = linear_solver_plans_.find(solver);
    out += std::string("armplan_plans_by_linear_solver_total{linear_solver=\"") + solver + "\"} " +
           std::to_string(it == linear_solver_plans_.end() ? 0ULL : it->second) + "\n";
  }
  out += "# HELP armplan_linear_solver_fallbacks_total Ipopt solves repeated with MUMPS after armplan_ldl's step "
         "computation broke down.\n";
  out += "# TYPE armplan_linear_solver_fallbacks_total counter\narmplan_linear_solver_fallbacks_total " +
         std::to_string(linear_solver_fallbacks_) + "\n";
  out += "# HELP armplan_queue_timeouts_total Plans whose deadline passed while they waited in the queue.\n";
  out += "# TYPE armplan_queue_timeouts_total counter\narmplan_queue_timeouts_total " + std::to_string(queue_timeouts_) + "\n";
  out += "# HELP armplan_plans_abandoned_total Queued plans dropped unplanned because their client had closed its connection.\n";
  out += "# TYPE armplan_plans_abandoned_total counter\narmplan_plans_abandoned_total " + std::to_string(abandoned_) + "\n";
  out += "# HELP armplan_plans_overdue_total Plans on a light-only worker that ran past --spare-after-ms, so that a "
         "spare worker took the light queue while they ran.\n";
  out += "# TYPE armplan_plans_overdue_total counter\narmplan_plans_overdue_total " + std::to_string(overdue_) + "\n";
  out += "# HELP armplan_overloaded_total Plans refused with 429 because the queue was full.\n";
  out += "# TYPE armplan_overloaded_total counter\narmplan_overloaded_total " + std::to_string(overloads_) + "\n";
  out += "# HELP armplan_worker_restarts_total Worker processes replaced, by reason.\n";
  out += "# TYPE armplan_worker_restarts_total counter\n";
  for (const char* reason : {"crashed", "hung", "bad_answer", "spawn_failed", "recycled"}) {
    const auto it = restarts_.find(reason);
    out += std::string("armplan_worker_restarts_total{reason=\"") + reason + "\"} " +
           std::to_string(it == restarts_.end() ? 0ULL : it->second) + "\n";
  }
  out += "# HELP armplan_queue_depth Plans waiting for a worker.\n# TYPE armplan_queue_depth gauge\n";
  out += "armplan_queue_depth " + std::to_string(g.queue_depth) + "\n";
  out += "# HELP armplan_workers_busy Worker processes planning now, spares included (one more per reserved worker at most, while a plan is overdue).\n# TYPE armplan_workers_busy gauge\n";
  out += "armplan_workers_busy " + std::to_string(g.workers_busy) + "\n";
  out += "# HELP armplan_workers_alive Worker processes running.\n# TYPE armplan_workers_alive gauge\n";
  out += "armplan_workers_alive " + std::to_string(g.workers_alive) + "\n";
  out += "# HELP armplan_workers Worker processes configured.\n# TYPE armplan_workers gauge\n";
  out += "armplan_workers " + std::to_string(g.workers_configured) + "\n";
  out += "# HELP armplan_draining 1 while the server drains before shutting down.\n# TYPE armplan_draining gauge\n";
  out += std::string("armplan_draining ") + (g.draining ? "1" : "0") + "\n";
  return out;
}

}  // namespace armplan::server
