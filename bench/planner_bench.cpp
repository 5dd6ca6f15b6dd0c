// armplan_bench: solve times of the seed scenario and how they grow with the horizon.
// Each benchmark reuses one Planner (its Ipopt application), as a server worker does.
#include <benchmark/benchmark.h>

#include <numeric>

#include "armplan/solver/heap.hpp"
#include "common/catalogue.hpp"

namespace armplan {
namespace {

void report_iterations(benchmark::State& state, const PlanResult& r) {
  state.counters["iterations"] = r.iterations;
  state.counters["cost"] = r.cost;
  state.counters["ok"] = is_plan(r.status) ? 1 : 0;
}

void run_direct(benchmark::State& state, PlanRequest request) {
  Planner planner;
  PlanResult r;
  for (auto _ : state) {
    r = planner.plan(request);
    // Not DoNotOptimize(r.cost): benchmark 1.7's "+r,m" constraint lets GCC clobber a double.
    benchmark::DoNotOptimize(r.steps);
  }
  report_iterations(state, r);
  state.counters["starts"] = static_cast<double>(r.starts.size());
  state.counters["ms_per_iteration"] = r.iterations > 0 ? r.solve_ms / r.iterations : 0.0;
}

// One start: the strategy's first guess (a straight joint path to the nearest IK solution).
void BM_DirectSeed(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.max_starts = 1;
  run_direct(state, r);
}
BENCHMARK(BM_DirectSeed)->Name("direct/seed")->Unit(benchmark::kMillisecond)->UseRealTime();

// One start from zero controls, as CasADi users write it: the figure to set beside CasADi's.
void BM_DirectSeedZero(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  run_direct(state, r);
}
BENCHMARK(BM_DirectSeedZero)->Name("direct/seed_zero_controls")->Unit(benchmark::kMillisecond)->UseRealTime();

// The default starting strategy (multi-start): what a request that says nothing costs.
void BM_DirectSeedDefault(benchmark::State& state) { run_direct(state, testing::seed_request(Method::direct)); }
BENCHMARK(BM_DirectSeedDefault)->Name("direct/seed_default")->Unit(benchmark::kMillisecond)->UseRealTime();

// Time per Ipopt iteration as K grows (dt = 0.2, T = 5, 10, 20, 40 s): linear in K is the target.
void BM_DirectHorizon(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  r.direct.terminal_time_s = static_cast<double>(state.range(0));
  run_direct(state, r);
  state.counters["K"] = direct_horizon_steps(r.direct.terminal_time_s, r.problem.dt_s);
}
BENCHMARK(BM_DirectHorizon)->Name("direct/horizon_T")->Arg(5)->Arg(10)->Arg(20)->Arg(40)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

void run_mpc(benchmark::State& state, PlanRequest request) {
  Planner planner;
  PlanResult r;
  for (auto _ : state) {
    r = planner.plan(request);
    // Not DoNotOptimize(r.cost): benchmark 1.7's "+r,m" constraint lets GCC clobber a double.
    benchmark::DoNotOptimize(r.steps);
  }
  report_iterations(state, r);
  state.counters["steps"] = r.steps;
  std::vector<double> ms = r.step_solve_ms;
  // The first step carries the starting strategy; the rest are the warm-started steps.
  state.counters["step_ms"] = ms.empty() ? 0.0 : std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size());
  if (ms.size() > 1) {
    std::vector<double> warm(ms.begin() + 1, ms.end());
    std::nth_element(warm.begin(), warm.begin() + static_cast<std::ptrdiff_t>(warm.size() / 2), warm.end());
    state.counters["warm_step_median_ms"] = warm[warm.size() / 2];
  }
  state.counters["step_iterations"] = r.steps > 0 ? static_cast<double>(r.iterations) / r.steps : 0.0;
  state.counters["reached"] = r.reached ? 1 : 0;
}

void BM_MpcSeed(benchmark::State& state) { run_mpc(state, testing::seed_request(Method::mpc)); }
BENCHMARK(BM_MpcSeed)->Name("mpc/seed")->Unit(benchmark::kMillisecond)->UseRealTime();

// The same rollout with primal-only warm starts, to show what shifting the duals buys.
void BM_MpcSeedPrimalWarmStart(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::mpc);
  r.mpc.warm_start_duals = false;
  run_mpc(state, r);
}
BENCHMARK(BM_MpcSeedPrimalWarmStart)->Name("mpc/seed_primal_warm_start")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MpcSeedTerminalWeight(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::mpc);
  r.mpc.terminal_weight = 1.0;
  run_mpc(state, r);
}
BENCHMARK(BM_MpcSeedTerminalWeight)->Name("mpc/seed_terminal_weight_1")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Kinematics(benchmark::State& state) {
  const Arm arm = puma560_arm();
  JointVector q(3);
  q << -0.785398, -0.785398, -1.047198;
  const Eigen::Vector3d w(0.1, 0.2, 0.3);
  for (auto _ : state) {
    KinematicsWithDerivatives k = end_effector_derivatives(arm.chain, q);
    JointMatrix h = end_effector_hessian_contracted(arm.chain, q, w);
    benchmark::DoNotOptimize(k);
    benchmark::DoNotOptimize(h);
    q[0] += 1e-12;
  }
}
BENCHMARK(BM_Kinematics)->Name("fk/position_jacobian_hessian");

}  // namespace
}  // namespace armplan

int main(int argc, char** argv) {
  armplan::configure_process_heap();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
