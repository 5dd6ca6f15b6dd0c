#pragma once
// The loops the solver benchmarks share: one Planner reused across iterations (as a server worker
// reuses its own), and the counters every table in docs/performance.md reads.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "armplan/solver/planner.hpp"

namespace armplan::bench {

// The upper median (of an even count, the larger middle value), as every table in docs/performance.md reads.
inline double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// The median solve time of a rollout's warm-started steps (the first carries the starting strategy).
inline double warm_step_median_ms(const PlanResult& r) {
  if (r.step_solve_ms.size() < 2) return 0.0;
  return median_of(std::vector<double>(r.step_solve_ms.begin() + 1, r.step_solve_ms.end()));
}

inline void report_iterations(benchmark::State& state, const PlanResult& r) {
  state.counters["iterations"] = r.iterations;
  state.counters["cost"] = r.cost;
  state.counters["ok"] = is_plan(r.status) ? 1 : 0;
}

inline PlanResult run_plans(benchmark::State& state, const PlanRequest& request) {
  Planner planner;
  PlanResult r;
  for (auto _ : state) {
    r = planner.plan(request);
    // Not DoNotOptimize(r.cost): benchmark 1.7's "+r,m" constraint lets GCC clobber a double.
    benchmark::DoNotOptimize(r.steps);
  }
  report_iterations(state, r);
  return r;
}

inline PlanResult run_direct(benchmark::State& state, const PlanRequest& request) {
  PlanResult r = run_plans(state, request);
  state.counters["starts"] = static_cast<double>(r.starts.size());
  state.counters["ms_per_iteration"] = r.iterations > 0 ? r.solve_ms / r.iterations : 0.0;
  state.counters["clearance_rows"] = r.clearance_rows;
  state.counters["variables"] = r.nlp_variables;
  state.counters["rows"] = r.nlp_rows;
  state.counters["kkt_nonzeros"] = r.kkt_nonzeros;
  state.counters["solve_ms"] = r.solve_ms;  // inside Ipopt; the rest of total_ms is guesses, screening, checks
  state.counters["total_ms"] = r.total_ms;
  return r;
}

inline void run_mpc(benchmark::State& state, const PlanRequest& request) {
  const PlanResult r = run_plans(state, request);
  state.counters["steps"] = r.steps;
  const std::vector<double>& ms = r.step_solve_ms;
  state.counters["step_ms"] = ms.empty() ? 0.0 : std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size());
  if (ms.size() > 1) state.counters["warm_step_median_ms"] = warm_step_median_ms(r);
  state.counters["step_iterations"] = r.steps > 0 ? static_cast<double>(r.iterations) / r.steps : 0.0;
  state.counters["reached"] = r.reached ? 1 : 0;
}

}  // namespace armplan::bench
