// Ipopt with armplan's LDL' (LinearSolver::armplan_ldl, libhsl.so from solver/kkt) on the same
// problems as planner_bench.cpp's MUMPS benchmarks, so that one armplan_bench run shows both:
// direct/seed vs direct/seed_ldl, direct/seed_zero_controls vs ..._ldl, mpc/seed vs mpc/seed_ldl,
// direct/horizon_T vs direct/horizon_T_ldl. Same counters as planner_bench.cpp.
#include <benchmark/benchmark.h>

#include "bench_runs.hpp"
#include "common/catalogue.hpp"

namespace armplan {
namespace {

PlanRequest ldl(PlanRequest r) {
  r.solver.linear_solver = LinearSolver::armplan_ldl;
  return r;
}

void BM_DirectSeedLdl(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.max_starts = 1;
  bench::run_direct(state, ldl(r));
}
BENCHMARK(BM_DirectSeedLdl)->Name("direct/seed_ldl")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DirectSeedZeroLdl(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  bench::run_direct(state, ldl(r));
}
BENCHMARK(BM_DirectSeedZeroLdl)->Name("direct/seed_zero_controls_ldl")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DirectHorizonLdl(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  r.direct.terminal_time_s = static_cast<double>(state.range(0));
  bench::run_direct(state, ldl(r));
  state.counters["K"] = direct_horizon_steps(r.direct.terminal_time_s, r.problem.dt_s);
}
BENCHMARK(BM_DirectHorizonLdl)->Name("direct/horizon_T_ldl")->Arg(5)->Arg(10)->Arg(20)->Arg(40)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MpcSeedLdl(benchmark::State& state) { bench::run_mpc(state, ldl(testing::seed_request(Method::mpc))); }
BENCHMARK(BM_MpcSeedLdl)->Name("mpc/seed_ldl")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace armplan
