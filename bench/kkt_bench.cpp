// Ipopt with armplan's LDL' (LinearSolver::armplan_ldl, libhsl.so from solver/kkt) on the same
// problems as planner_bench.cpp's MUMPS benchmarks, so that one armplan_bench run shows both:
// direct/seed vs direct/seed_ldl, direct/seed_zero_controls vs ..._ldl, mpc/seed vs mpc/seed_ldl,
// direct/horizon_T vs direct/horizon_T_ldl. Same counters as planner_bench.cpp.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <numeric>

#include "common/catalogue.hpp"

namespace armplan {
namespace {

PlanRequest ldl(PlanRequest r) {
  r.solver.linear_solver = LinearSolver::armplan_ldl;
  return r;
}

void report(benchmark::State& state, const PlanResult& r) {
  state.counters["iterations"] = r.iterations;
  state.counters["cost"] = r.cost;
  state.counters["ok"] = is_plan(r.status) ? 1 : 0;
}

void run_direct_ldl(benchmark::State& state, const PlanRequest& request) {
  Planner planner;
  PlanResult r;
  for (auto _ : state) {
    r = planner.plan(request);
    benchmark::DoNotOptimize(r.steps);
  }
  report(state, r);
  state.counters["starts"] = static_cast<double>(r.starts.size());
  state.counters["ms_per_iteration"] = r.iterations > 0 ? r.solve_ms / r.iterations : 0.0;
}

void BM_DirectSeedLdl(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.max_starts = 1;
  run_direct_ldl(state, ldl(r));
}
BENCHMARK(BM_DirectSeedLdl)->Name("direct/seed_ldl")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DirectSeedZeroLdl(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  run_direct_ldl(state, ldl(r));
}
BENCHMARK(BM_DirectSeedZeroLdl)->Name("direct/seed_zero_controls_ldl")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DirectHorizonLdl(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  r.direct.terminal_time_s = static_cast<double>(state.range(0));
  run_direct_ldl(state, ldl(r));
  state.counters["K"] = direct_horizon_steps(r.direct.terminal_time_s, r.problem.dt_s);
}
BENCHMARK(BM_DirectHorizonLdl)->Name("direct/horizon_T_ldl")->Arg(5)->Arg(10)->Arg(20)->Arg(40)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MpcSeedLdl(benchmark::State& state) {
  const PlanRequest request = ldl(testing::seed_request(Method::mpc));
  Planner planner;
  PlanResult r;
  for (auto _ : state) {
    r = planner.plan(request);
    benchmark::DoNotOptimize(r.steps);
  }
  report(state, r);
  state.counters["steps"] = r.steps;
  std::vector<double> ms = r.step_solve_ms;
  state.counters["step_ms"] = ms.empty() ? 0.0 : std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size());
  if (ms.size() > 1) {
    std::vector<double> warm(ms.begin() + 1, ms.end());
    std::nth_element(warm.begin(), warm.begin() + static_cast<std::ptrdiff_t>(warm.size() / 2), warm.end());
    state.counters["warm_step_median_ms"] = warm[warm.size() / 2];
  }
  state.counters["step_iterations"] = r.steps > 0 ? static_cast<double>(r.iterations) / r.steps : 0.0;
  state.counters["reached"] = r.reached ? 1 : 0;
}
BENCHMARK(BM_MpcSeedLdl)->Name("mpc/seed_ldl")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace armplan
