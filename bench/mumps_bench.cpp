// Ipopt with MUMPS on the same problems as planner_bench.cpp's benchmarks, which use the default
// linear solver (armplan's LDL', libhsl.so from solver/kkt), so that one armplan_bench run shows
// both side by side: direct/seed vs direct/seed_mumps, direct/seed_zero_controls vs ..._mumps,
// mpc/seed vs mpc/seed_mumps, direct/horizon_T vs direct/horizon_T_mumps. Same counters.
#include <benchmark/benchmark.h>

#include "bench_runs.hpp"
#include "common/catalogue.hpp"

namespace armplan {
namespace {

PlanRequest mumps(PlanRequest r) {
  r.solver.linear_solver = LinearSolver::mumps;
  return r;
}

void BM_DirectSeedMumps(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.max_starts = 1;
  bench::run_direct(state, mumps(r));
}
BENCHMARK(BM_DirectSeedMumps)->Name("direct/seed_mumps")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DirectSeedZeroMumps(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  bench::run_direct(state, mumps(r));
}
BENCHMARK(BM_DirectSeedZeroMumps)->Name("direct/seed_zero_controls_mumps")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DirectHorizonMumps(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  r.direct.terminal_time_s = static_cast<double>(state.range(0));
  bench::run_direct(state, mumps(r));
  state.counters["K"] = direct_horizon_steps(r.direct.terminal_time_s, r.problem.dt_s);
}
BENCHMARK(BM_DirectHorizonMumps)->Name("direct/horizon_T_mumps")->Arg(5)->Arg(10)->Arg(20)->Arg(40)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MpcSeedMumps(benchmark::State& state) { bench::run_mpc(state, mumps(testing::seed_request(Method::mpc))); }
BENCHMARK(BM_MpcSeedMumps)->Name("mpc/seed_mumps")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace armplan
