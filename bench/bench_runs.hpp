#pragma once
// The loops the solver benchmarks share: one Planner reused across iterations (as a server worker
// reuses its own), and the counters every table in the README reads.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <numeric>
#include <vector>

#include "armplan/solver/planner.hpp"

namespace armplan::bench {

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

inline void run_direct(benchmark::State& state, const PlanRequest& request) {
  const PlanResult r = run_plans(state, request);
  state.counters["starts"] = static_cast<double>(r.starts.size());
  state.counters["ms_per_iteration"] = r.iterations > 0 ? r.solve_ms / r.iterations : 0.0;
}

inline void run_mpc(benchmark::State& state, const PlanRequest& request) {
  const PlanResult r = run_plans(state, request);
  state.counters["steps"] = r.steps;
  const std::vector<double>& ms = r.step_solve_ms;
  state.counters["step_ms"] = ms.empty() ? 0.0 : std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size());
  // The first step carries the starting strategy; the rest are the warm-started steps.
  if (ms.size() > 1) {
    std::vector<double> warm(ms.begin() + 1, ms.end());
    std::nth_element(warm.begin(), warm.begin() + static_cast<std::ptrdiff_t>(warm.size() / 2), warm.end());
    state.counters["warm_step_median_ms"] = warm[warm.size() / 2];
  }
  state.counters["step_iterations"] = r.steps > 0 ? static_cast<double>(r.iterations) / r.steps : 0.0;
  state.counters["reached"] = r.reached ? 1 : 0;
}

}  // namespace armplan::bench
