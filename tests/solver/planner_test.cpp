// Outcomes other than success, determinism, the time limit, and the starting strategy.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <random>
#include <vector>

#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"

namespace armplan {
namespace {

// Under the sanitizers the solver runs ~30x slower; bounds on elapsed time scale with it.
double slowdown() { return std::getenv("ARMPLAN_TEST_SANITIZED") ? 30.0 : 1.0; }

// A direct request for `arm` from `start` to `target` (the problems found by an independent sweep).
PlanRequest direct_request(const Arm& arm, std::vector<double> start, const Eigen::Vector3d& target) {
  PlanRequest r;
  r.method = Method::direct;
  r.problem.arm = arm;
  r.problem.start_rad = std::move(start);
  r.problem.target_m = target;
  return r;
}

Obstacle box_obstacle(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                      const Eigen::Quaterniond& orientation = Eigen::Quaterniond::Identity()) {
  Obstacle box;
  box.kind = Obstacle::Kind::box;
  box.center_m = center;
  box.size_m = size;
  box.orientation = orientation;
  return box;
}

TEST(Planner, SameRequestSamePlanBitForBit) {
  for (Method m : {Method::direct, Method::mpc}) {
    const PlanRequest request = testing::seed_request(m);
    Planner reused;
    const PlanResult first = reused.plan(request);
    // Another problem in between must leave nothing behind in the reused planner.
    reused.plan(testing::problem_catalogue()[2].request);
    const PlanResult second = reused.plan(request);
    Planner fresh;
    const PlanResult third = fresh.plan(request);
    ASSERT_TRUE(is_plan(first.status));
    EXPECT_TRUE(testing::bitwise_equal(first.controls_rad_s, second.controls_rad_s)) << to_string(m);
    EXPECT_TRUE(testing::bitwise_equal(first.controls_rad_s, third.controls_rad_s)) << to_string(m);
    EXPECT_EQ(std::memcmp(&first.cost, &second.cost, sizeof(double)), 0);
    EXPECT_EQ(first.iterations, third.iterations);
  }
}

TEST(Planner, RefusesStartOutsideLimits) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.problem.start_rad[1] = 2.5;
  const PlanResult result = Planner().plan(r);
  EXPECT_EQ(result.status, PlanStatus::start_out_of_limits);
  ASSERT_TRUE(result.violation);
  EXPECT_EQ(result.violation->index, 1);
  EXPECT_TRUE(result.controls_rad_s.empty());
}

TEST(Planner, RefusesStartAndTargetInCollision) {
  PlanRequest r = testing::seed_request(Method::mpc);
  r.problem.obstacles.push_back({r.problem.target_m + Eigen::Vector3d(0.01, 0, 0), 0.05});
  PlanResult result = Planner().plan(r);
  EXPECT_EQ(result.status, PlanStatus::target_in_collision);
  EXPECT_EQ(result.violation->index, 2);

  r = testing::seed_request(Method::direct);
  r.problem.obstacles.insert(r.problem.obstacles.begin(), Obstacle{{0.42, -0.62, 0.85}, 0.05});
  result = Planner().plan(r);
  EXPECT_EQ(result.status, PlanStatus::start_in_collision);
  EXPECT_EQ(result.violation->index, 0);
}

// The api reports a refusal as the parser would (no method, no planner outcome): is_refusal() must
// name every status check_request() refuses with, and none a solve ends with.
TEST(Planner, IsRefusalNamesExactlyTheStatusesOfCheckRequest) {
  std::vector<PlanRequest> refused(4, testing::seed_request(Method::direct));
  refused[0].problem.dt_s = 0.0;
  refused[1].problem.start_rad[1] = 2.5;
  refused[2].problem.obstacles.insert(refused[2].problem.obstacles.begin(), Obstacle{{0.42, -0.62, 0.85}, 0.05});
  refused[3].problem.obstacles.push_back({refused[3].problem.target_m, 0.05});
  std::vector<PlanStatus> seen;
  for (const PlanRequest& r : refused) {
    const std::optional<PlanResult> result = check_request(r);
    ASSERT_TRUE(result);
    EXPECT_TRUE(is_refusal(result->status)) << to_string(result->status);
    seen.push_back(result->status);
  }
  EXPECT_EQ(seen, (std::vector<PlanStatus>{PlanStatus::invalid_problem, PlanStatus::start_out_of_limits,
                                           PlanStatus::start_in_collision, PlanStatus::target_in_collision}));
  for (PlanStatus s : {PlanStatus::optimal, PlanStatus::acceptable, PlanStatus::reached, PlanStatus::step_limit,
                       PlanStatus::infeasible, PlanStatus::iteration_limit, PlanStatus::time_limit,
                       PlanStatus::numerical_failure})
    EXPECT_FALSE(is_refusal(s)) << to_string(s);
}

// A ur5e problem with 64 samples a step whose KKT fronts grow to thousands (found by an
// independent sweep): single factorisations took seconds, and the plan 33 s against a 2 s limit,
// for Ipopt's callbacks only run between them. armplan_ldl's factorisations now stop at the
// deadline too (libhsl.so's armplan_kkt_set_deadline).
TEST(Planner, TheTimeLimitHoldsInsideALongFactorisation) {
  PlanRequest r = direct_request(ur5e_arm(), {-0.273198, -1.834236, 1.528862, -1.835393, -1.441927, -0.264817},
                                 {-0.751646, -0.179375, 0.453639});
  r.problem.obstacles.push_back(Obstacle{{-0.559529, -0.194918, 0.448821}, 0.1488});
  r.problem.obstacles.push_back(box_obstacle({-0.688197, -0.14636, 0.601714}, {0.170741, 0.205389, 0.248204},
                                             Eigen::Quaterniond(-0.24456347990347863, 0.29511605644504374,
                                                                0.044186560780181634, 0.9225739891045303)
                                                 .normalized()));
  r.problem.dt_s = 0.261;
  r.direct.terminal_time_s = 4.08;
  r.problem.collision.substeps = 64;
  r.problem.collision.self_collision = false;
  // Every sample its own row, as when this was found: screened, a step's samples of a pair are one
  // row, and the fronts stay small.
  r.solver.screen_clearance_rows = false;
  r.solver.time_limit_ms = 1000;
  const auto t0 = std::chrono::steady_clock::now();
  const PlanResult result = Planner().plan(r);
  const double elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(result.status, PlanStatus::time_limit) << result.message;
  // 1.006 s measured alone; the bound leaves room for a loaded CI machine and still fails the 33 s.
  EXPECT_LT(elapsed_ms, r.solver.time_limit_ms + 250.0 * slowdown());
}

// Found by an independent sweep: an MPC step of 200 x 64 samples x 30 obstacles (384 k rows) took
// 430 ms for a 200 ms limit, in work no callback could stop (the KKT analysis, Ipopt's first
// evaluations, the last iterate's check). The analysis now reads the clock, evaluations past the
// deadline fail, and nothing is begun past it. Under the sanitizers only the outcome is checked
// (the setup before the solve, ~100 ms here, is not interrupted and runs 30x slower).
TEST(Planner, TheTimeLimitHoldsOnAProblemOfHundredsOfThousandsOfRows) {
  const auto sphere = [](Eigen::Vector3d c, double r) { return Obstacle{c, r}; };
  const auto box = [](Eigen::Vector3d c, Eigen::Vector3d size, Eigen::Vector4d wxyz) {
    return box_obstacle(c, size, Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]).normalized());
  };
  const auto plane = [](Eigen::Vector3d point, Eigen::Vector3d normal) {
    Obstacle o;
    o.kind = Obstacle::Kind::plane;
    o.center_m = point;
    o.normal = normal.normalized();
    return o;
  };
  PlanRequest r;
  r.method = Method::mpc;
  r.problem.arm = puma560_arm();
  r.problem.start_rad = {-0.946683, -0.603515, -1.201636};
  r.problem.target_m = {-0.268, -0.5971, 1.2039};
  r.problem.obstacles = {
      sphere({0.0738, -0.1538, 0.6225}, 0.0363),
      box({-0.0990, -0.2031, 0.7061}, {0.1111, 0.1209, 0.0328}, {-0.5365, 0.1183, -0.1806, -0.8158}),
      plane({-0.0704, 0.1098, 0.2237}, {-0.2720, 0.4240, 0.8638}),
      sphere({-0.1559, -0.6221, 1.1920}, 0.0665),
      box({-0.0334, -0.1385, 0.5380}, {0.1072, 0.1194, 0.1865}, {0.4166, 0.1289, -0.8986, 0.0479}),
      sphere({-0.0418, -0.0646, 1.1746}, 0.0772),
      box({0.2005, -0.6106, 1.1220}, {0.0713, 0.1825, 0.0424}, {0.5280, -0.7013, -0.4581, -0.1402}),
      plane({-0.0133, 0.0854, 0.0989}, {-0.1016, 0.6503, 0.7528}),
      sphere({-0.0374, -0.6297, 1.0115}, 0.0977),
      box({-0.0441, -0.1643, 0.6938}, {0.1382, 0.1992, 0.0498}, {-0.4432, 0.8569, 0.1695, -0.2014}),
      sphere({0.1775, -0.6409, 1.0359}, 0.0710),
      box({-0.0728, -0.5612, 1.1131}, {0.0635, 0.1589, 0.0882}, {0.1337, -0.5408, 0.2414, -0.7946}),
      plane({0.0408, -0.0798, -0.0673}, {-0.3638, 0.7121, 0.6004}),
      sphere({0.1453, -0.6128, 1.0587}, 0.0228),
      box({-0.0779, -0.6357, 0.9581}, {0.1117, 0.0253, 0.0838}, {0.2484, 0.6249, -0.7323, -0.1076}),
      sphere({-0.2322, -0.4113, 1.1791}, 0.0664),
      box({-0.0283, -0.6248, 1.1561}, {0.1125, 0.0471, 0.1710}, {0.0676, -0.0147, 0.3619, 0.9296}),
      plane({-0.0493, 0.1080, 0.1567}, {-0.2507, 0.5496, 0.7969}),
      sphere({0.0308, -0.6304, 1.0527}, 0.0314),
      box({-0.1473, -0.6576, 1.1670}, {0.0847, 0.1509, 0.0560}, {-0.3719, -0.5679, 0.3150, -0.6633}),
      sphere({-0.0876, -0.6674, 1.0650}, 0.0586),
      box({0.2168, -0.1114, 1.4982}, {0.1652, 0.1600, 0.1542}, {0.3537, 0.6972, -0.3052, -0.5437}),
      plane({-0.0481, -0.2021, 0.3631}, {-0.1151, -0.4831, 0.8680}),
      sphere({0.1478, -0.7608, 0.9357}, 0.0444),
      box({-0.0365, -0.6048, 1.0956}, {0.1141, 0.0836, 0.0464}, {-0.4300, -0.6900, 0.4879, 0.3179}),
      sphere({-0.1253, -0.5206, 1.1151}, 0.0286),
      box({0.0042, -0.6339, 0.9874}, {0.1636, 0.1059, 0.0723}, {-0.0291, 0.2236, 0.8794, -0.4194}),
      plane({0.0322, -0.1939, 0.1586}, {0.1275, -0.7677, 0.6280}),
      sphere({0.0807, -0.6424, 1.0480}, 0.0738),
      box({0.0595, -0.2283, 0.8777}, {0.0667, 0.0946, 0.0990}, {-0.1342, 0.8257, -0.3953, -0.3794}),
  };
  r.problem.collision.model = CollisionModel::end_effector;
  r.problem.collision.substeps = 64;
  r.problem.dt_s = 0.05;
  r.mpc.horizon = 200;
  r.solver.time_limit_ms = 200;
  ASSERT_GT(clearance_row_bound(r), 300000.0);
  const auto t0 = std::chrono::steady_clock::now();
  const PlanResult result = Planner().plan(r);
  const double elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(result.status, PlanStatus::time_limit) << result.message;
  if (slowdown() == 1.0) {
    EXPECT_LT(elapsed_ms, r.solver.time_limit_ms + 50.0);
  }
}

// Found by an independent sweep (10 of 200 random PUMA problems): screening posed only the rows
// the guess came near, the first solve cut through a box it never saw, and the solve resumed with
// its rows, started inside it, ended "locally infeasible", although the arm could have stayed
// where it was. Where standing still breaks no row, a failed set of starts gets one more, from
// rest with every row posed. (The problem is another from a sweep of the same kind, 4 of 72, since
// screened solves pose soft-minimum rows: the sweep's no longer fails its first start.)
TEST(Planner, WhereTheArmMayStayAtRestFailedStartsAreFollowedByOneFromRestWithEveryRow) {
  PlanRequest r = direct_request(puma560_arm(), {0.843887, 1.749861, -1.950736}, {0.181317, 0.617308, 0.765875});
  r.problem.obstacles.push_back(Obstacle{{0.240388, 0.159521, 1.200632}, 0.0553});
  r.problem.obstacles.push_back(box_obstacle({0.212988, 0.043628, 1.174777}, {0.175652, 0.082917, 0.190684}));
  r.problem.obstacles.push_back(Obstacle{{0.064382, -0.116908, 1.159453}, 0.0966});
  r.problem.collision.self_collision = false;
  r.problem.dt_s = 0.14;
  r.direct.terminal_time_s = 7.45;
  r.solver.max_starts = 1;
  r = testing::with_test_time_limit(r);
  const PlanResult result = Planner().plan(r);
  ASSERT_EQ(result.status, PlanStatus::optimal) << result.message;
  ASSERT_EQ(result.starts.size(), 2u);
  EXPECT_EQ(result.starts[0].name, "ik_path_0");
  EXPECT_EQ(result.starts[0].status, PlanStatus::infeasible);
  EXPECT_EQ(result.starts[1].name, "zero_controls_every_row");
  EXPECT_EQ(result.chosen_start, 1);
  for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << why;
}

// A floor a millimetre (and half a millimetre) below the arm's lowest sphere at the seed's start.
// A row needs margin + padding at every sample, so with the padding of one sample per step (2.3 mm
// for that sphere) the arm could not stay where it was, and both methods were refused "infeasible":
// that pair's samples are now as close as the problem's spacing allows, its padding below the gap.
TEST(Planner, AStartAMillimetreAboveAFloorMayStayThere) {
  const PlanRequest seed = testing::seed_request(Method::direct);
  double lowest = INFINITY;
  for (const CollisionSphere& s : seed.problem.arm.collision_spheres)
    lowest = std::min(lowest, testing::reference_point(seed.problem.arm.chain, s.frame, s.center_m, seed.problem.start_rad).z() - s.radius_m);
  for (const double gap_m : {0.001, 0.0005}) {
    for (const Method method : {Method::direct, Method::mpc}) {
      PlanRequest r = testing::seed_request(method);
      Obstacle floor;
      floor.kind = Obstacle::Kind::plane;
      floor.center_m = Eigen::Vector3d(0.0, 0.0, lowest - gap_m);
      floor.normal = Eigen::Vector3d::UnitZ();
      r.problem.obstacles = {floor};
      r.solver.max_starts = 1;
      r = testing::with_test_time_limit(r);
      const PlanResult result = Planner().plan(r);
      ASSERT_TRUE(is_plan(result.status)) << "gap " << gap_m << ": " << result.message;
      for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << "gap " << gap_m << ": " << why;
      ASSERT_TRUE(result.min_clearance_m);
      EXPECT_NEAR(*result.min_clearance_m, gap_m, 1e-4);  // at the start, whence the arm rises
    }
  }
  // 0.1 mm would need more samples than the problem's: refused, and the refusal says why.
  for (const Method method : {Method::direct, Method::mpc}) {
    PlanRequest r = testing::seed_request(method);
    Obstacle floor;
    floor.kind = Obstacle::Kind::plane;
    floor.center_m = Eigen::Vector3d(0.0, 0.0, lowest - 0.0001);
    r.problem.obstacles = {floor};
    r.solver.max_starts = 1;
    const PlanResult result = Planner().plan(testing::with_test_time_limit(r));
    ASSERT_EQ(result.status, PlanStatus::infeasible) << result.message;
    EXPECT_NE(result.message.find("staying at the start breaks a clearance row too (sphere 3 must keep"), std::string::npos)
        << result.message;
  }
}

TEST(Planner, InfeasibleSaysWhichConstraintAndWhere) {
  // The arm cannot move, and the start sits inside the safety margin of a sphere: X_1 = X_0 cannot
  // satisfy the obstacle constraint (the seed's formulation: the whole arm's start would be refused).
  PlanRequest r = testing::with_seed_formulation(testing::seed_request(Method::direct));
  r.problem.arm.velocity_min_rad_s = {0, 0, 0};
  r.problem.arm.velocity_max_rad_s = {0, 0, 0};
  const Eigen::Vector3d start = testing::reference_position(r.problem.arm.chain, r.problem.start_rad);
  r.problem.obstacles = {{start + Eigen::Vector3d(0.0, 0.0, 0.105), 0.1}};
  r.solver.obstacle_margin_m = 0.01;
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  const PlanResult result = Planner().plan(r);
  EXPECT_FALSE(is_plan(result.status));
  EXPECT_TRUE(result.status == PlanStatus::infeasible || result.status == PlanStatus::numerical_failure)
      << to_string(result.status);
  // Ipopt's last iterate trades the obstacle against the dynamics (the controls are fixed at 0):
  // whichever it breaks, the result names it, with the step and the amount.
  ASSERT_TRUE(result.violation);
  EXPECT_TRUE(result.violation->kind == "obstacle" || result.violation->kind == "dynamics") << result.violation->kind;
  EXPECT_GE(result.violation->step, 1);
  EXPECT_GT(result.violation->amount, 1e-4);
  EXPECT_NE(result.message.find("most violated constraint: " + result.violation->kind), std::string::npos)
      << result.message;
}

TEST(Planner, IterationLimitIsNotAPlan) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.max_iterations = 2;
  const PlanResult result = Planner().plan(r);
  EXPECT_EQ(result.status, PlanStatus::iteration_limit);
  EXPECT_EQ(result.ipopt_status, "Maximum_Iterations_Exceeded");
  EXPECT_TRUE(result.controls_rad_s.empty());
}

TEST(Planner, DirectTimeLimitStopsTheSolve) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.direct.terminal_time_s = 150.0;  // K = 751: far longer than 5 ms
  r.solver.time_limit_ms = 5;
  const PlanResult result = Planner().plan(r);
  EXPECT_EQ(result.status, PlanStatus::time_limit);
  EXPECT_TRUE(result.controls_rad_s.empty());
  // One Ipopt iteration of this size is a few ms; the stop comes at the next iteration boundary.
  EXPECT_LT(result.total_ms, 1000.0 * slowdown());
}

TEST(Planner, MpcTimeLimitCarriesTheExecutedTrajectory) {
  // A stop distance no rollout reaches and many steps: only the time limit can end this one. (The
  // seed's formulation: the whole arm's 60 x 60 x 14 x 26 clearance rows would be refused.)
  PlanRequest r = testing::with_seed_formulation(testing::seed_request(Method::mpc));
  r.mpc.stop_distance_m = 1e-12;
  r.mpc.max_steps = 10000;
  // Every step must stay expensive once the arm is at rest (a warm step there is one Ipopt
  // iteration): 60 stages and 60 more spheres, so 10000 steps take far longer than the 2 s limit
  // (without the spheres ~4-6 s, at the seed's horizon 10 ~3 s: too close). The spheres lie behind
  // the arm, out of its way but within its reach: the planner drops the rows of obstacles no
  // motion can come near.
  r.mpc.horizon = 60;
  for (int i = 0; i < 60; ++i)
    r.problem.obstacles.push_back({Eigen::Vector3d(-0.6 - 0.03 * (i % 10), -0.15 + 0.06 * (i / 10), 0.2), 0.01});
  // The cold first step (60 stages, 60 spheres) takes ~0.3 s in a release build: the limit scales
  // with the sanitizers' slowdown so that it still ends the rollout after some executed steps.
  r.solver.time_limit_ms = 2000 * slowdown();
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  const PlanResult result = Planner().plan(r);
  EXPECT_EQ(result.status, PlanStatus::time_limit);
  EXPECT_GT(result.failed_step, 0);
  EXPECT_EQ(result.steps, static_cast<int>(result.controls_rad_s.size()));
  EXPECT_EQ(result.joints_rad.size(), result.controls_rad_s.size() + 1);
  EXPECT_NE(result.message.find("mpc step"), std::string::npos);
  // The limit ended it, within one step of it (the unlimited rollout takes 2-3 times the limit):
  // a bound relative to the limit, so that a machine's speed drifting does not fail it.
  EXPECT_LT(result.total_ms, 1.5 * r.solver.time_limit_ms);
}

TEST(Planner, MpcFirstStepFailureNamesTheStep) {
  PlanRequest r = testing::seed_request(Method::mpc);
  r.solver.max_iterations = 1;
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  const PlanResult result = Planner().plan(r);
  EXPECT_EQ(result.status, PlanStatus::iteration_limit);
  EXPECT_EQ(result.failed_step, 0);
  EXPECT_EQ(result.steps, 0);
  EXPECT_NE(result.message.find("mpc step 0"), std::string::npos);
}

TEST(Planner, MpcAlreadyThereAppliesNoControl) {
  PlanRequest r = testing::seed_request(Method::mpc);
  r.problem.target_m = testing::reference_position(r.problem.arm.chain, r.problem.start_rad);
  const PlanResult result = Planner().plan(r);
  EXPECT_EQ(result.status, PlanStatus::reached);
  EXPECT_EQ(result.steps, 0);
  for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << why;
}

// A warm MPC step starts from the last step's shifted optimum, primal and dual: at the default
// tolerance and a looser one it should cost about one Newton step, not a barrier schedule
// (Ipopt's monotone update needs two or more iterations to bring mu down to tol / 11 when a step
// starts above it). In the seed's formulation; the whole arm's rollout below.
TEST(Planner, WarmMpcStepsTakeAboutOneIteration) {
  for (const double tolerance : {1e-6, 1e-8}) {
    PlanRequest r = testing::with_test_time_limit(testing::with_seed_formulation(testing::seed_request(Method::mpc)));
    r.solver.tolerance = tolerance;
    const PlanResult result = Planner().plan(r);
    ASSERT_EQ(result.status, PlanStatus::reached) << tolerance;
    ASSERT_GT(result.step_iterations.size(), 100u);
    double warm_iterations = 0.0;
    for (size_t k = 1; k < result.step_iterations.size(); ++k) warm_iterations += result.step_iterations[k];
    const double per_step = warm_iterations / static_cast<double>(result.step_iterations.size() - 1);
    EXPECT_LE(per_step, 1.5) << "tolerance " << tolerance;
    for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << why;
  }
}

// A loose tolerance is a request for a quick plan, not a failure of the linear solver: Ipopt must
// not stop on a point the planner's own feasibility check rejects (each such step was counted as a
// linear-solver fallback and solved three times).
// With the whole arm kept clear along the motion a warm step still starts at the last optimum: a
// few iterations, not a cold solve (the seed's cold first step takes ~80).
TEST(Planner, WarmMpcStepsStayCheapForTheWholeArm) {
  PlanRequest r = testing::with_test_time_limit(testing::seed_request(Method::mpc));
  const PlanResult result = Planner().plan(r);
  ASSERT_EQ(result.status, PlanStatus::reached);
  double warm_iterations = 0.0;
  for (size_t k = 1; k < result.step_iterations.size(); ++k) warm_iterations += result.step_iterations[k];
  EXPECT_LE(warm_iterations / static_cast<double>(result.step_iterations.size() - 1), 4.0);
  for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << why;
}

TEST(Planner, LooseToleranceNeverCountsAFallback) {
  for (const double tolerance : {1e-3, 0.1}) {
    for (Method m : {Method::direct, Method::mpc}) {
      PlanRequest r = testing::with_test_time_limit(testing::seed_request(m));
      r.solver.tolerance = tolerance;
      const PlanResult result = Planner().plan(r);
      ASSERT_TRUE(is_plan(result.status)) << to_string(m) << " " << tolerance << ": " << result.message;
      EXPECT_EQ(result.linear_solver_fallbacks, 0) << to_string(m) << " " << tolerance;
      for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << why;
    }
  }
}

TEST(Planner, MultiStartNeverWorseThanZeroControls) {
  for (const auto& entry : testing::problem_catalogue()) {
    PlanRequest r = testing::with_test_time_limit(entry.request);
    r.method = Method::direct;
    Planner planner;
    const PlanResult best = planner.plan(r);
    r.solver.starting_strategy = StartingStrategy::zero_controls;
    const PlanResult zero = planner.plan(r);
    ASSERT_TRUE(is_plan(best.status) && is_plan(zero.status)) << entry.name;
    EXPECT_LE(best.cost, zero.cost + 1e-12) << entry.name;
    EXPECT_EQ(zero.starts.size(), 1u);
  }
}

// Scenario 10 of `armplan_starts_study 24 2026`: from zero controls Ipopt settles in a local
// optimum four times the cost of the one a straight path to an IK solution leads to.
TEST(Planner, MultiStartFindsTheBetterOptimumWhereZeroControlsDoNot) {
  PlanRequest r;
  r.method = Method::direct;
  r.problem.arm = puma560_arm();
  r.problem.collision = {CollisionModel::end_effector, false, 0};  // the study's formulation
  r.problem.start_rad = {0.070259501528442403, 0.94238590496307983, -0.98301569059984195};
  r.problem.target_m = {-0.40743465030260595, 0.28443571038656656, 1.0833400702590787};
  r.solver.time_limit_ms = 600000;  // not a speed test; the sanitizers are slow
  r.problem.obstacles = {{{-0.31899751789278907, -0.048959616058827662, 1.2543666743636348}, 0.093774441875768777},
                         {{-0.38997877187624541, 0.0021906962597769697, 1.2093092543135913}, 0.13515160340551102}};
  Planner planner;
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  const PlanResult zero = planner.plan(r);
  r.solver.starting_strategy = StartingStrategy::multi_start;
  const PlanResult multi = planner.plan(r);
  ASSERT_EQ(zero.status, PlanStatus::optimal);
  ASSERT_EQ(multi.status, PlanStatus::optimal);
  for (const std::string& why : testing::plan_violations(r, multi)) ADD_FAILURE() << why;
  EXPECT_LT(multi.cost, 0.5 * zero.cost) << "zero " << zero.cost << " multi " << multi.cost;
  ASSERT_GE(multi.chosen_start, 0);
  EXPECT_NE(multi.starts[static_cast<size_t>(multi.chosen_start)].name, "zero_controls");
}

// MUMPS's PORD ordering ends the process (exit, "no valid number of stages in multisector") on the
// KKT systems of the shortest problems: one joint and one step, fixed velocities (which Ipopt
// removes) and one step (planner.cpp, kMinStepsForPord). They run here, in this test's process:
// had PORD been called on them, the test binary would have died. Each gets with MUMPS the answer
// it gets with armplan_ldl, a plan that holds; and from 5 steps on (PORD's side) too.
TEST(Planner, ShortestProblemsPlanWithMumpsAsWithArmplanLdl) {
  struct ArmCase {
    const char* name;
    Arm arm;
    std::vector<double> start;
    Eigen::Vector3d target;
  };
  const PlanRequest seed = testing::seed_request(Method::direct);
  const std::vector<ArmCase> arms = {{"puma560", seed.problem.arm, seed.problem.start_rad, {1.0, 1.0, 0.2}},
                                     {"one_joint", testing::one_joint_arm(), {0.0}, {0.3, 0.3, 0.5}}};
  for (const ArmCase& a : arms)
    for (bool fixed_velocities : {false, true})
      for (Method method : {Method::direct, Method::mpc})
        for (int steps = 1; steps <= 6; ++steps) {
          PlanRequest request = testing::with_test_time_limit(seed);
          request.method = method;
          request.problem.arm = a.arm;
          request.problem.start_rad = a.start;
          request.problem.target_m = a.target;
          if (fixed_velocities) {
            request.problem.arm.velocity_min_rad_s.assign(a.start.size(), 0.0);
            request.problem.arm.velocity_max_rad_s.assign(a.start.size(), 0.0);
          }
          request.direct.terminal_time_s = request.problem.dt_s * (steps - 0.5);  // K = steps
          request.mpc.horizon = steps;
          request.mpc.max_steps = 3;
          SCOPED_TRACE(std::string(a.name) + (fixed_velocities ? " fixed velocities " : " ") +
                       to_string(method) + " steps " + std::to_string(steps));
          const PlanResult mumps = Planner().plan(testing::with_solver(request, LinearSolver::mumps));
          const PlanResult ldl = Planner().plan(testing::with_solver(request, LinearSolver::armplan_ldl));
          EXPECT_EQ(mumps.linear_solver, LinearSolver::mumps);
          EXPECT_EQ(to_string(mumps.status), std::string(to_string(ldl.status))) << mumps.message;
          ASSERT_TRUE(is_plan(mumps.status)) << mumps.message;
          for (const std::string& why : testing::plan_violations(request, mumps)) ADD_FAILURE() << why;
          EXPECT_LE(std::fabs(mumps.cost - ldl.cost), 1e-6 * std::max(1.0, std::fabs(ldl.cost)));
        }
}

// The size the server's fair queue schedules by: variables plus clearance rows over every NLP a plan
// may solve. What a user would check: it counts starts and MPC steps, grows with obstacles and the
// horizon, and puts the seed's plans far below a K = 1000 plan among many obstacles.
// Pose targets on the 6- and 7-joint arms: the target is the pose of a configuration within the
// limits, so it is reachable; MPC stops only within both tolerances, direct ends close to both.
TEST(Planner, PoseTargetsAreReachedInPositionAndOrientation) {
  struct Case {
    Arm arm;
    std::vector<double> start, goal;
  };
  const std::vector<Case> cases = {
      {panda_arm(), {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785}, {0.6, -0.3, -0.4, -2.0, 0.3, 1.9, 0.2}},
      {ur5e_arm(), {0.0, -1.571, 1.571, -1.571, -1.571, 0.0}, {0.5, -1.2, 1.2, -1.8, -1.3, 0.6}},
      {puma560_6_arm(), {-0.785, -0.785, -1.047, 0.0, 0.5, 0.0}, {-0.4, -0.6, -1.2, 0.4, 0.9, 0.3}}};
  for (const Case& c : cases) {
    for (const Method method : {Method::direct, Method::mpc}) {
      SCOPED_TRACE(c.arm.name + (method == Method::direct ? " direct" : " mpc"));
      PlanRequest r = testing::reach_request(method, c.arm, c.start, c.goal, true);
      r.problem.weights.orientation = 1.0;
      r.problem.weights.orientation_terminal = 100.0;
      r.direct.terminal_time_s = 4.0;
      r.mpc.max_steps = 300;
      r = testing::with_test_time_limit(r);
      const PlanResult result = Planner().plan(r);
      ASSERT_TRUE(is_plan(result.status)) << result.message;
      for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << why;
      ASSERT_TRUE(result.final_orientation_error_rad);
      if (method == Method::mpc) {
        EXPECT_EQ(result.status, PlanStatus::reached);
        EXPECT_LT(*result.final_orientation_error_rad, r.mpc.stop_angle_rad);
        EXPECT_LT(result.final_distance_m, r.mpc.stop_distance_m);
      } else {
        EXPECT_LT(*result.final_orientation_error_rad, 0.02);
        EXPECT_LT(result.final_distance_m, 0.005);
      }
      // The start was far from the target orientation: the plan turned the tool.
      EXPECT_GT(result.orientation_error_rad.front(), 0.3);
    }
  }
}

// Acceleration limits bind: the Panda's plan without them changes its joint velocities faster than
// the published limits allow (from rest); with them, both methods keep every change within A dt.
TEST(Planner, AccelerationLimitsHoldInBothMethods) {
  for (const Method method : {Method::direct, Method::mpc}) {
    SCOPED_TRACE(method == Method::direct ? "direct" : "mpc");
    PlanRequest r;
    r.method = method;
    r.problem.arm = panda_arm();
    r.problem.start_rad = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
    r.problem.target_m = {0.45, 0.35, 0.35};
    r.problem.obstacles = {Obstacle{{0.45, 0.05, 0.45}, 0.08}};
    r.problem.dt_s = 0.1;
    r.problem.weights.Q = {10, 10, 10};
    r.problem.weights.R.assign(7, 0.1);
    r.problem.weights.Q_terminal = {100, 100, 100};
    r.direct.terminal_time_s = 3.0;
    r.mpc.max_steps = 200;
    r = testing::with_test_time_limit(r);
    const std::vector<double> limits = {15, 7.5, 10, 12.5, 15, 20, 20};
    auto fastest_change = [&](const PlanResult& p) {  // largest |a_k - a_{k-1}| / (A dt), from rest
      double worst = 0.0;
      for (size_t k = 0; k < p.controls_rad_s.size(); ++k)
        for (size_t j = 0; j < 7; ++j) {
          const double before = k > 0 ? p.controls_rad_s[k - 1][j] : 0.0;
          worst = std::max(worst, std::abs(p.controls_rad_s[k][j] - before) / (limits[j] * r.problem.dt_s));
        }
      return worst;
    };
    const PlanResult free = Planner().plan(r);
    ASSERT_TRUE(is_plan(free.status)) << free.message;
    EXPECT_GT(fastest_change(free), 1.2) << "the limits should bind on this problem";
    r.problem.arm.acceleration_max_rad_s2 = limits;
    const PlanResult limited = Planner().plan(r);
    ASSERT_TRUE(is_plan(limited.status)) << limited.message;
    for (const std::string& why : testing::plan_violations(r, limited)) ADD_FAILURE() << why;
    EXPECT_LE(fastest_change(limited), 1.0 + 1e-6);
    if (method == Method::mpc) {
      EXPECT_TRUE(limited.reached);
    }
  }
}

TEST(PlanWork, CountsStartsStepsAndRows) {
  const PlanRequest direct = testing::seed_request(Method::direct);
  PlanRequest one_start = direct;
  one_start.solver.max_starts = 1;
  EXPECT_DOUBLE_EQ(plan_work(direct), direct.solver.max_starts * plan_work(one_start));
  PlanRequest zero = direct;
  zero.solver.starting_strategy = StartingStrategy::zero_controls;
  EXPECT_DOUBLE_EQ(plan_work(zero), plan_work(one_start));
  PlanRequest more_obstacles = one_start;
  more_obstacles.problem.obstacles.push_back(more_obstacles.problem.obstacles.front());
  EXPECT_GT(plan_work(more_obstacles), plan_work(one_start));
  PlanRequest seed_formulation = testing::with_seed_formulation(one_start);
  EXPECT_LT(plan_work(seed_formulation), plan_work(one_start));

  const PlanRequest mpc = testing::seed_request(Method::mpc);
  PlanRequest longer = mpc;
  longer.mpc.max_steps *= 2;
  EXPECT_GT(plan_work(longer), 1.9 * plan_work(mpc));

  PlanRequest big = direct;
  big.problem.dt_s = 0.01;
  big.direct.terminal_time_s = 9.99;  // K = 1000
  big.solver.max_starts = 8;
  for (int i = 0; i < 25; ++i) big.problem.obstacles.push_back(direct.problem.obstacles.front());
  ASSERT_FALSE(check_request(big) && check_request(big)->status == PlanStatus::invalid_problem);
  EXPECT_GT(plan_work(big), 50.0 * plan_work(direct));
  EXPECT_GT(plan_work(big), 2e6);  // heavy for the server's default
  EXPECT_LT(plan_work(direct), 2e6);
  EXPECT_LT(plan_work(mpc), 2e6);
  // Self-collision rows count: the seed's arm has sphere pairs the reach bound cannot rule out.
  PlanRequest no_self = mpc;
  no_self.problem.collision.self_collision = false;
  EXPECT_LT(plan_work(no_self), plan_work(mpc));
}

}  // namespace
}  // namespace armplan
