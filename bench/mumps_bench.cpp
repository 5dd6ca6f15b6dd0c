// Ipopt with MUMPS on the same problems as planner_bench.cpp's benchmarks, which use the default
// linear solver (armplan's LDL', libhsl.so from solver/kkt), so that one armplan_bench run shows
// both side by side: direct/seed vs direct/seed_mumps, direct/seed_zero_controls vs ..._mumps,
// mpc/seed vs mpc/seed_mumps, direct/horizon_T vs direct/horizon_T_mumps. Same counters.
#include <benchmark/benchmark.h>

#include <chrono>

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

// Both solvers in one loop: every iteration plans once with each (alternating which goes first),
// so both see the same machine state. This machine's speed drifts by up to ~40% within seconds,
// which separate benchmarks run seconds apart do not cancel; the median of per-iteration ratios
// does. Counters: per-solver medians (ms) and the median ratio MUMPS / armplan_ldl; for MPC the
// same of each rollout's median warm-step time.
void run_paired(benchmark::State& state, const PlanRequest& request) {
  const PlanRequest with_mumps = mumps(request);
  Planner ldl_planner, mumps_planner;
  std::vector<double> ldl_ms, mumps_ms, ratio, ldl_step, mumps_step, step_ratio;
  bool ok = true;
  auto timed = [](Planner& planner, const PlanRequest& r, double& ms) {
    const auto t0 = std::chrono::steady_clock::now();
    PlanResult result = planner.plan(r);
    ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return result;
  };
  size_t round = 0;
  for (auto _ : state) {
    double a = 0.0, b = 0.0;
    PlanResult ra, rb;
    if (round++ % 2 == 0) {
      ra = timed(ldl_planner, request, a);
      rb = timed(mumps_planner, with_mumps, b);
    } else {
      rb = timed(mumps_planner, with_mumps, b);
      ra = timed(ldl_planner, request, a);
    }
    ok = ok && is_plan(ra.status) && is_plan(rb.status) && ra.linear_solver == LinearSolver::armplan_ldl &&
         rb.linear_solver == LinearSolver::mumps && ra.iterations == rb.iterations;
    ldl_ms.push_back(a), mumps_ms.push_back(b), ratio.push_back(b / a);
    if (request.method == Method::mpc) {
      const double sa = bench::warm_step_median_ms(ra), sb = bench::warm_step_median_ms(rb);
      ldl_step.push_back(sa), mumps_step.push_back(sb), step_ratio.push_back(sb / sa);
    }
    benchmark::DoNotOptimize(ra.steps);
    benchmark::DoNotOptimize(rb.steps);
  }
  // ok: both planned, each with its solver, in the same number of Ipopt iterations.
  state.counters["ok"] = ok ? 1 : 0;
  state.counters["ldl_ms"] = bench::median_of(ldl_ms);
  state.counters["mumps_ms"] = bench::median_of(mumps_ms);
  state.counters["ratio"] = bench::median_of(ratio);
  if (request.method == Method::mpc) {
    state.counters["ldl_warm_step_ms"] = bench::median_of(ldl_step);
    state.counters["mumps_warm_step_ms"] = bench::median_of(mumps_step);
    state.counters["warm_step_ratio"] = bench::median_of(step_ratio);
  }
}

void BM_PairedDirectSeed(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.max_starts = 1;
  run_paired(state, r);
}
BENCHMARK(BM_PairedDirectSeed)->Name("paired/direct_seed")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PairedDirectSeedZero(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  run_paired(state, r);
}
BENCHMARK(BM_PairedDirectSeedZero)->Name("paired/direct_seed_zero_controls")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PairedMpcSeed(benchmark::State& state) { run_paired(state, testing::seed_request(Method::mpc)); }
BENCHMARK(BM_PairedMpcSeed)->Name("paired/mpc_seed")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace armplan
