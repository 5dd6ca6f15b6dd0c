#pragma once
// The server's metrics in Prometheus's text exposition format (version 0.0.4). Thread-safe.

#include <array>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace armplan::server {

class Histogram {
 public:
  explicit Histogram(std::vector<double> upper_bounds);
  void observe(double value);
  // Lines "<name>_bucket{<labels>,le=...} n", _sum and _count.
  void render(std::string& out, const std::string& name, const std::string& labels) const;

 private:
  std::vector<double> bounds_;
  std::vector<unsigned long long> counts_;  // per bucket, not cumulative
  double sum_ = 0.0;
  unsigned long long count_ = 0;
};

struct Gauges {
  int queue_depth = 0;
  int workers_busy = 0;
  int workers_alive = 0;
  int workers_configured = 0;
  bool draining = false;
};

class Metrics {
 public:
  void count_request(const std::string& route, int http_status);
  // One plan that reached a worker: its wait in the queue and its solve, by method.
  void observe_plan(const std::string& method, double queue_s, double solve_s, int iterations, const std::string& outcome);
  // The linear solver a plan factorised with ("armplan_ldl" | "mumps"; empty: the planner did not
  // run) and how many of its solves fell back to MUMPS.
  void observe_linear_solver(const std::string& linear_solver, int fallbacks);
  void observe_queue_timeout();
  void count_abandoned();  // a queued plan dropped because its client had gone
  void count_overdue();    // a plan on a light-only worker ran past --spare-after-ms
  void count_worker_restart(const std::string& reason);
  void count_overload();
  std::string render(const Gauges& gauges) const;

 private:
  mutable std::mutex mutex_;
  std::map<std::pair<std::string, int>, unsigned long long> requests_;
  std::map<std::string, Histogram> queue_seconds_, solve_seconds_, iterations_;
  std::map<std::pair<std::string, std::string>, unsigned long long> plans_;
  std::map<std::string, unsigned long long> restarts_;
  std::map<std::string, unsigned long long> linear_solver_plans_;
  unsigned long long overloads_ = 0, queue_timeouts_ = 0, linear_solver_fallbacks_ = 0, abandoned_ = 0,
                     overdue_ = 0;
};

}  // namespace armplan::server
