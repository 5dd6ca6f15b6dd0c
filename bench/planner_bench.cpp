// armplan_bench: solve times of the seed scenario and how they grow with the horizon.
// Each benchmark reuses one Planner (its Ipopt application), as a server worker does.
#include <benchmark/benchmark.h>

#include <cmath>

#include "armplan/solver/heap.hpp"
#include "bench_runs.hpp"
#include "common/catalogue.hpp"

namespace armplan {
namespace {

// One start: the strategy's first guess (a straight joint path to the nearest IK solution).
void BM_DirectSeed(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.max_starts = 1;
  bench::run_direct(state, r);
}
BENCHMARK(BM_DirectSeed)->Name("direct/seed")->Unit(benchmark::kMillisecond)->UseRealTime();

// One start from zero controls, as CasADi users write it: the figure to set beside CasADi's.
void BM_DirectSeedZero(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  bench::run_direct(state, r);
}
BENCHMARK(BM_DirectSeedZero)->Name("direct/seed_zero_controls")->Unit(benchmark::kMillisecond)->UseRealTime();

// The default starting strategy (multi-start): what a request that says nothing costs.
void BM_DirectSeedDefault(benchmark::State& state) { bench::run_direct(state, testing::seed_request(Method::direct)); }
BENCHMARK(BM_DirectSeedDefault)->Name("direct/seed_default")->Unit(benchmark::kMillisecond)->UseRealTime();

// Time per Ipopt iteration as K grows (dt = 0.2, T = 5, 10, 20, 40 s): linear in K is the target.
void BM_DirectHorizon(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  r.direct.terminal_time_s = static_cast<double>(state.range(0));
  bench::run_direct(state, r);
  state.counters["K"] = direct_horizon_steps(r.direct.terminal_time_s, r.problem.dt_s);
}
BENCHMARK(BM_DirectHorizon)->Name("direct/horizon_T")->Arg(5)->Arg(10)->Arg(20)->Arg(40)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MpcSeed(benchmark::State& state) { bench::run_mpc(state, testing::seed_request(Method::mpc)); }
BENCHMARK(BM_MpcSeed)->Name("mpc/seed")->Unit(benchmark::kMillisecond)->UseRealTime();

// The same rollout with primal-only warm starts, to show what shifting the duals buys.
void BM_MpcSeedPrimalWarmStart(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::mpc);
  r.mpc.warm_start_duals = false;
  bench::run_mpc(state, r);
}
BENCHMARK(BM_MpcSeedPrimalWarmStart)->Name("mpc/seed_primal_warm_start")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MpcSeedTerminalWeight(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::mpc);
  r.mpc.terminal_weight = 1.0;
  bench::run_mpc(state, r);
}
BENCHMARK(BM_MpcSeedTerminalWeight)->Name("mpc/seed_terminal_weight_1")->Unit(benchmark::kMillisecond)->UseRealTime();

// The seed scenario in the seed's formulation (the end effector at the steps), beside the default
// above (the whole arm along the motion): one start direct, and the MPC rollout.
void BM_DirectSeedFormulation(benchmark::State& state) {
  PlanRequest r = testing::with_seed_formulation(testing::seed_request(Method::direct));
  r.solver.max_starts = 1;
  bench::run_direct(state, r);
}
BENCHMARK(BM_DirectSeedFormulation)->Name("direct/seed_formulation")->Unit(benchmark::kMillisecond)->UseRealTime();

// The default formulation with every clearance row posed (no screening): what screening buys.
void BM_DirectSeedEveryRow(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.max_starts = 1;
  r.solver.screen_clearance_rows = false;
  bench::run_direct(state, r);
}
BENCHMARK(BM_DirectSeedEveryRow)->Name("direct/seed_every_row")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MpcSeedEveryRow(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::mpc);
  r.solver.screen_clearance_rows = false;
  bench::run_mpc(state, r);
}
BENCHMARK(BM_MpcSeedEveryRow)->Name("mpc/seed_every_row")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MpcSeedFormulation(benchmark::State& state) {
  bench::run_mpc(state, testing::with_seed_formulation(testing::seed_request(Method::mpc)));
}
BENCHMARK(BM_MpcSeedFormulation)->Name("mpc/seed_formulation")->Unit(benchmark::kMillisecond)->UseRealTime();

// Time per Ipopt iteration against the number of clearance rows: 1, 5, 20 or 50 spheres of 5 cm on
// a ring around the arm, within its reach (so that their rows stay) but out of the seed's way, and
// horizons T = 5, 10, 15 s, from zero controls.
void BM_ClearanceRows(benchmark::State& state) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  r.direct.terminal_time_s = static_cast<double>(state.range(1));
  r.solver.screen_clearance_rows = false;  // every row posed: this measures the KKT's growth in rows
  r.problem.obstacles.clear();
  const int count = static_cast<int>(state.range(0));
  for (int i = 0; i < count; ++i) {
    const double a = 6.283185307179586 * i / count;
    r.problem.obstacles.push_back({Eigen::Vector3d(0.95 * std::cos(a), 0.95 * std::sin(a), 1.35 + 0.1 * (i % 3)), 0.05});
  }
  bench::run_direct(state, r);
}
BENCHMARK(BM_ClearanceRows)->Name("direct/clearance_rows")->ArgsProduct({{1, 5, 20, 50}, {5, 10, 15}})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

// Issue #14's benchmark: the 7-joint Panda from its ready pose to a pose target past a table and
// nine spheres and boxes, K = 50 (tests/common/catalogue.cpp, panda_pose_request), direct from one
// start and from the default four, and MPC (its warm steps).
void BM_DirectPanda(benchmark::State& state) {
  PlanRequest r = testing::panda_pose_request(Method::direct);
  r.solver.max_starts = static_cast<int>(state.range(0));
  bench::run_direct(state, r);
}
BENCHMARK(BM_DirectPanda)->Name("direct/panda_pose_10_obstacles")->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MpcPanda(benchmark::State& state) { bench::run_mpc(state, testing::panda_pose_request(Method::mpc)); }
BENCHMARK(BM_MpcPanda)->Name("mpc/panda_pose_10_obstacles")->Unit(benchmark::kMillisecond)->UseRealTime();

// Where self-collision binds: random motions of the Panda (0) and the UR5e (1) that cross the arm
// through itself unchecked (tests/common/catalogue.cpp, self_crossing_request), direct with the
// default four starts, self-collision on (1) and off (0, the motion through itself).
void BM_DirectSelfCrossing(benchmark::State& state) {
  PlanRequest r = testing::self_crossing_request(Method::direct, static_cast<int>(state.range(0)));
  r.problem.collision.self_collision = state.range(1) != 0;
  bench::run_direct(state, r);
}
BENCHMARK(BM_DirectSelfCrossing)->Name("direct/self_crossing")->ArgsProduct({{0, 1}, {1, 0}})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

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
