// Collision geometry and the safe formulation: point kinematics and constraint functions against
// finite differences, the speed bound against sampled motions, the NLP's derivatives against
// finite differences of its own values, refusals, and the seed's formulation reproducing the seed.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "armplan/solver/collision.hpp"
#include "armplan/solver/planner.hpp"
#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"
#include "nlp_probe.hpp"
#include "shooting_nlp.hpp"

namespace armplan {
namespace {

std::vector<Arm> arms_with_spheres() {
  Arm offset = puma560_arm();
  offset.collision_spheres.push_back({9, Eigen::Vector3d(0.03, -0.02, 0.05), 0.02});  // off-centre on the tool
  return {puma560_arm(), testing::planar_two_link_arm(), testing::seven_joint_arm(),
          puma560_arm({0.5, 0.1, 0.3, 0.05, 0.02, 0.25}), offset, testing::prismatic_arm()};
}

JointVector random_q(const Arm& arm, std::mt19937_64& rng) {
  JointVector q(arm.joint_count());
  for (int j = 0; j < q.size(); ++j)
    q[j] = std::uniform_real_distribution<double>(arm.joint_min_rad[static_cast<size_t>(j)],
                                                  arm.joint_max_rad[static_cast<size_t>(j)])(rng);
  return q;
}

std::vector<double> as_vector(const JointVector& q) { return {q.data(), q.data() + q.size()}; }

TEST(PointKinematics, PositionJacobianAndHessianAgreeWithReferenceAndFiniteDifferences) {
  std::mt19937_64 rng(11);
  ChainPoses poses, shifted;
  for (const Arm& arm : arms_with_spheres()) {
    const int n = arm.joint_count();
    for (int trial = 0; trial < 10; ++trial) {
      const JointVector q = random_q(arm, rng);
      walk_chain_poses(arm.chain, q, poses);
      for (const CollisionSphere& s : arm.collision_spheres) {
        const Eigen::Vector3d p = point_position(poses, s.frame, s.center_m);
        EXPECT_LT((p - testing::reference_point(arm.chain, s.frame, s.center_m, as_vector(q))).norm(), 1e-13);
        const Jacobian jac = point_jacobian(poses, s.frame, p);
        const Eigen::Vector3d w(0.3, -1.1, 0.7);
        const JointMatrix h = point_hessian_contracted(poses, s.frame, p, w);
        constexpr double kStep = 1e-6;
        for (int j = 0; j < n; ++j) {
          JointVector up = q, down = q;
          up[j] += kStep;
          down[j] -= kStep;
          walk_chain_poses(arm.chain, up, shifted);
          const Eigen::Vector3d p_up = point_position(shifted, s.frame, s.center_m);
          const Jacobian jac_up = point_jacobian(shifted, s.frame, p_up);
          walk_chain_poses(arm.chain, down, shifted);
          const Eigen::Vector3d p_down = point_position(shifted, s.frame, s.center_m);
          const Jacobian jac_down = point_jacobian(shifted, s.frame, p_down);
          EXPECT_LT((jac.col(j) - (p_up - p_down) / (2 * kStep)).norm(), 1e-8);
          const JointVector dh = ((w.transpose() * jac_up) - (w.transpose() * jac_down)).transpose() / (2 * kStep);
          EXPECT_LT((h.col(j) - dh).norm(), 1e-7);
        }
        EXPECT_LT((h - h.transpose()).norm(), 1e-14);
      }
    }
  }
}

std::vector<Obstacle> obstacle_kinds() {
  Obstacle sphere{{0.2, -0.1, 0.5}, 0.1};
  Obstacle box;
  box.kind = Obstacle::Kind::box;
  box.center_m = {0.3, 0.2, 0.4};
  box.size_m = {0.2, 0.1, 0.3};
  box.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  Obstacle plane;
  plane.kind = Obstacle::Kind::plane;
  plane.center_m = {0.0, 0.0, 0.1};
  plane.normal = Eigen::Vector3d(0.1, 0.2, 1.0).normalized();
  return {sphere, box, plane};
}

TEST(ConstraintFunctions, DerivativesAgreeWithFiniteDifferences) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.6, 0.9);
  for (const Obstacle& o : obstacle_kinds()) {
    for (int trial = 0; trial < 200; ++trial) {
      const Eigen::Vector3d p(u(rng), u(rng), u(rng));
      const ConstraintFunction f = constraint_function(o, p);
      constexpr double kStep = 1e-6;
      for (int m = 0; m < 3; ++m) {
        Eigen::Vector3d up = p, down = p;
        up[m] += kStep;
        down[m] -= kStep;
        const ConstraintFunction fu = constraint_function(o, up), fd = constraint_function(o, down);
        EXPECT_NEAR(f.gradient[m], (fu.value - fd.value) / (2 * kStep), 1e-6);
        // The box's log-sum-exp is sharp (beta ~ 900 / m): compare relative to its curvature.
        EXPECT_LT((f.hessian.col(m) - (fu.gradient - fd.gradient) / (2 * kStep)).norm(),
                  1e-5 * std::max(1.0, f.hessian.norm()));
      }
    }
  }
}

TEST(ConstraintFunctions, NeverExceedTheExactDistanceAndBoxesAreTightOnTheirFaces) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (const Obstacle& o : obstacle_kinds()) {
    for (int trial = 0; trial < 2000; ++trial) {
      const Eigen::Vector3d p = o.center_m + Eigen::Vector3d(u(rng), u(rng), u(rng));
      const double exact = signed_distance(o, p);
      const double certified = certified_distance(o, constraint_function(o, p).value);
      if (o.kind == Obstacle::Kind::sphere && exact < 0) continue;  // the squared form says nothing inside
      EXPECT_LE(certified, exact + 1e-12);
    }
  }
  // In front of a face the box function is the distance, less the smoothing at most.
  const Obstacle box = obstacle_kinds()[1];
  for (double d : {0.01, 0.05, 0.3}) {
    const Eigen::Vector3d p = box.center_m + box.orientation * Eigen::Vector3d(0.0, 0.0, 0.15 + d);
    EXPECT_NEAR(signed_distance(box, p), d, 1e-12);
    EXPECT_GE(constraint_function(box, p).value, d - kBoxSmoothingM - 1e-12);
  }
}

TEST(SpeedBound, NoSampledMotionIsFaster) {
  std::mt19937_64 rng(8);
  ChainPoses a, b;
  for (const Arm& arm : arms_with_spheres()) {
    for (const CollisionBody& body : collision_bodies(arm, CollisionModel::arm)) {
      const double bound = body_speed_bound(arm, body);
      double fastest = 0.0;
      for (int trial = 0; trial < 300; ++trial) {
        const JointVector q = random_q(arm, rng);
        JointVector v(arm.joint_count());
        for (int j = 0; j < v.size(); ++j)  // the fastest motions are at the velocity limits
          v[j] = (rng() % 2 ? arm.velocity_max_rad_s : arm.velocity_min_rad_s)[static_cast<size_t>(j)];
        walk_chain_poses(arm.chain, q, a);
        const Eigen::Vector3d p = point_position(a, body.frame, body.center_m);
        fastest = std::max(fastest, (point_jacobian(a, body.frame, p) * v).norm());
      }
      EXPECT_LE(fastest, bound + 1e-12);
      // (Prismatic joints count at their farthest extension: 0.26 of the bound was seen there.)
      if (bound > 0.0) {
        EXPECT_GT(fastest, 0.2 * bound) << "the bound should not be absurdly loose";
      }
    }
  }
}

// Every Jacobian and Hessian entry of the NLP against central differences of its own values, for
// the whole arm along the motion and at the steps, with every obstacle kind.
TEST(ShootingNlp, DerivativesAgreeWithFiniteDifferences) {
  // substeps 0: the automatic choice, where pairs take different numbers of samples per step.
  // Screened: a third of the (step, pair) rows left out, so stages differ in their rows.
  for (const bool screened : {false, true}) {
  for (const int substeps : {3, 0}) {
  for (const bool continuous : {true, false}) {
    for (const CollisionModel model : {CollisionModel::arm, CollisionModel::end_effector}) {
      PlanRequest r = testing::seed_request(Method::direct);
      r.problem.obstacles = obstacle_kinds();
      r.problem.obstacles[0].center_m = {0.55, -0.29, 0.86};
      r.problem.collision = {model, continuous, substeps};
      r.problem.start_rad = {0.2, -0.3, -0.4};
      detail::ShootingNlp nlp;
      const int steps = 4;
      nlp.configure(r.problem, steps, {Eigen::Vector3d(10, 10, 10), 0.0}, 1e-6);
      const int every_row = nlp.row_count();
      if (screened) {
        const size_t pairs = nlp.clearance_rows().pairs.size();
        std::vector<char> posed(static_cast<size_t>(steps) * pairs);
        for (size_t i = 0; i < posed.size(); ++i) posed[i] = (i / pairs + i % pairs) % 3 != 0;
        nlp.configure(r.problem, steps, {Eigen::Vector3d(10, 10, 10), 0.0}, 1e-6, posed);
        ASSERT_LT(nlp.row_count(), every_row);
      }
      const testing::NlpProbe probe(nlp, 3, 0.7);
      ASSERT_GT(probe.m, steps * 3) << "clearance rows expected";
      const std::vector<int>& samples = nlp.clearance_rows().pair_samples;
      if (substeps == 0 && continuous && model == CollisionModel::arm) {
        EXPECT_NE(*std::min_element(samples.begin(), samples.end()), *std::max_element(samples.begin(), samples.end()))
            << "the automatic choice should mix sample counts here";
      }
      ASSERT_TRUE(probe.lower_triangle);
      probe.expect_derivatives_match_finite_differences(std::string("continuous ") + (continuous ? "1" : "0") +
                                                        " screened " + (screened ? "1" : "0"));
    }
  }
  }
  }
}

// A screened solve along the motion poses a pair's samples in a step as one soft-minimum row
// (shooting_nlp.hpp). Where the samples nearly tie (slow joints: the arm at rest, or sliding along
// an obstacle) their weights spread and the soft minimum's own curvature term counts; with random
// controls one sample dominates and it vanishes. Both, against central differences.
TEST(ShootingNlp, SoftMinimumRowsDerivativesAgreeWhereSamplesTie) {
  for (const double control_scale : {1e-3, 0.05, 1.0}) {
    PlanRequest r = testing::seed_request(Method::direct);
    r.problem.obstacles = obstacle_kinds();
    r.problem.obstacles[0].center_m = {0.55, -0.29, 0.86};
    r.problem.collision = {CollisionModel::arm, true, 4};
    r.problem.start_rad = {0.2, -0.3, -0.4};
    detail::ShootingNlp nlp;
    const int steps = 3;
    nlp.configure(r.problem, steps, {Eigen::Vector3d(10, 10, 10), 0.0}, 1e-6);
    const int every_row = nlp.row_count();
    const std::vector<char> posed(static_cast<size_t>(steps) * nlp.clearance_rows().pairs.size(), 1);
    nlp.configure(r.problem, steps, {Eigen::Vector3d(10, 10, 10), 0.0}, 1e-6, posed);
    // Every pair posed, one row per (step, pair) instead of one per sample.
    ASSERT_EQ(nlp.posed_clearance_rows(), steps * static_cast<int>(nlp.clearance_rows().pairs.size()));
    ASSERT_LT(nlp.row_count(), every_row);
    const testing::NlpProbe probe(nlp, 5, 0.7, control_scale);
    probe.expect_derivatives_match_finite_differences("control scale " + std::to_string(control_scale));
  }
}

// A pose target adds the orientation cost to every stage and the terminal state: the objective's
// gradient against central differences of its value, the constraints' Jacobian (with acceleration
// rows in one pass) and the Lagrangian's Hessian against those of the gradient, on the 7-joint
// Panda (direct's terminal weights and mpc's).
TEST(ShootingNlp, PoseTargetDerivativesAgreeWithFiniteDifferences) {
  for (const double terminal_orientation : {10.0, 0.0}) {
    PlanRequest r;
    r.problem.arm = panda_arm();
    // With acceleration limits in one pass: their rows are linear, with a Jacobian to check too.
    if (terminal_orientation > 0.0) r.problem.arm.acceleration_max_rad_s2 = {15, 7.5, 10, 12.5, 15, 20, 20};
    r.problem.start_rad = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
    r.problem.target_m = {0.45, 0.35, 0.35};
    r.problem.target_orientation = Eigen::Quaterniond(0.2, 0.9, -0.3, 0.25).normalized();
    r.problem.weights.orientation = 2.5;
    r.problem.obstacles = {Obstacle{{0.45, 0.05, 0.45}, 0.08}};
    r.problem.dt_s = 0.1;
    detail::ShootingNlp nlp;
    const int steps = 3;
    nlp.configure(r.problem, steps, {Eigen::Vector3d(10, 20, 30), terminal_orientation}, 1e-6);
    const testing::NlpProbe probe(nlp, 9, 0.7);
    const Ipopt::Index nv = probe.nv;
    const std::vector<double>& x = probe.x;
    auto objective = [&](const std::vector<double>& at) {
      double f = 0.0;
      nlp.eval_f(nv, at.data(), true, f);
      return f;
    };
    std::vector<double> grad(static_cast<size_t>(nv));
    nlp.eval_grad_f(nv, x.data(), true, grad.data());
    constexpr double kStep = 1e-6;
    for (int v = 0; v < nv; ++v) {
      std::vector<double> up = x, down = x;
      up[static_cast<size_t>(v)] += kStep;
      down[static_cast<size_t>(v)] -= kStep;
      const double df = (objective(up) - objective(down)) / (2 * kStep);
      EXPECT_NEAR(grad[static_cast<size_t>(v)], df, 1e-6 * std::max(1.0, std::abs(df))) << "gradient " << v;
      const Eigen::VectorXd dg = (probe.constraints(up) - probe.constraints(down)) / (2 * kStep);
      EXPECT_LT((probe.jac.col(v) - dg).lpNorm<Eigen::Infinity>(), 1e-6 * std::max(1.0, dg.lpNorm<Eigen::Infinity>()))
          << "Jacobian column " << v;
      const Eigen::VectorXd dh = (probe.lagrangian_gradient(up) - probe.lagrangian_gradient(down)) / (2 * kStep);
      EXPECT_LT((probe.hess.col(v) - dh).lpNorm<Eigen::Infinity>(), 2e-5 * std::max(1.0, dh.lpNorm<Eigen::Infinity>()))
          << "Hessian column " << v;
    }
  }
}

// The seed's formulation is the planner as it was before bodies and sub-steps: the same plan, to
// the last bit (the figures recorded from the planner before the change: one start, 13 iterations).
TEST(SeedFormulation, ReproducesTheSeedPlanExactly) {
  PlanRequest r = testing::with_seed_formulation(testing::seed_request(Method::direct));
  r.solver.max_starts = 1;
  const PlanResult result = Planner().plan(r);
  ASSERT_EQ(result.status, PlanStatus::optimal);
  EXPECT_EQ(result.cost, 1.8780917605788596);
  EXPECT_EQ(result.iterations, 13);
  EXPECT_EQ(result.substeps, 0);
  for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << why;
}

// The same for the MPC rollout with the default starts (figures recorded from the planner of
// commit e344a6a, before the inertia-correction setting that the seed's formulation does not take).
TEST(SeedFormulation, ReproducesTheSeedMpcPlanExactly) {
  const PlanRequest r = testing::with_test_time_limit(testing::with_seed_formulation(testing::seed_request(Method::mpc)));
  const PlanResult result = Planner().plan(r);
  ASSERT_EQ(result.status, PlanStatus::reached);
  EXPECT_EQ(result.cost, 1.9022653681214203);
  EXPECT_EQ(result.iterations, 237);
  EXPECT_EQ(result.steps, 143);
}

// The seed scenario in the seed's formulation cuts through obstacles with the arm's links and
// between steps; the default formulation does not (the finding, as a regression test).
TEST(SafeFormulation, TheSeedPlanIsClearAlongTheMotionAndTheSeedFormulationIsNot) {
  for (const Method method : {Method::direct, Method::mpc}) {
    PlanRequest seed = testing::with_test_time_limit(testing::with_seed_formulation(testing::seed_request(method)));
    const PlanResult old = Planner().plan(seed);
    ASSERT_TRUE(is_plan(old.status));
    PlanRequest safe = testing::with_test_time_limit(testing::seed_request(method));
    Problem judged = safe.problem;  // the old plan judged by the whole arm along the motion
    EXPECT_LT(*testing::reference_clearance(judged, old.joints_rad, 200), -0.01) << to_string(method);
    const PlanResult result = Planner().plan(safe);
    ASSERT_TRUE(is_plan(result.status)) << result.message;
    EXPECT_GT(result.substeps, 1);
    ASSERT_TRUE(result.min_clearance_m && result.min_clearance_at);
    EXPECT_GE(*result.min_clearance_m, 0.0);
    EXPECT_GE(result.min_clearance_at->body, 0);
    for (const std::string& why : testing::plan_violations(safe, result)) ADD_FAILURE() << why;
  }
}

TEST(SafeFormulation, BoxesAndPlanesAreKeptClearAlongTheMotion) {
  for (const Method method : {Method::direct, Method::mpc}) {
    PlanRequest r = testing::with_test_time_limit(testing::seed_request(method));
    Obstacle table;
    table.kind = Obstacle::Kind::plane;
    table.center_m = {0.0, 0.0, 0.25};
    table.normal = Eigen::Vector3d::UnitZ();
    Obstacle box;
    box.kind = Obstacle::Kind::box;
    box.center_m = {0.6, -0.12, 0.86};
    box.size_m = {0.1, 0.1, 0.1};
    box.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()));
    r.problem.obstacles = {table, box};
    const PlanResult result = Planner().plan(r);
    ASSERT_TRUE(is_plan(result.status)) << result.message;
    ASSERT_TRUE(result.min_clearance_m);
    EXPECT_GE(*result.min_clearance_m, 0.0);
    for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << why;
  }
}

TEST(SafeFormulation, RandomProblemsStayClearAlongTheMotion) {
  std::mt19937_64 rng(2026);
  int plans = 0;
  for (int i = 0; i < 12; ++i) {
    PlanRequest r = testing::with_test_time_limit(testing::random_puma_request(rng, i % 2 ? Method::mpc : Method::direct));
    if (check_request(r)) continue;  // the whole arm may start inside a sphere placed for the tool
    r.mpc.max_steps = 200;
    const PlanResult result = Planner().plan(r);
    if (!is_plan(result.status)) continue;  // an infeasible draw is reported as such, not planned
    ++plans;
    for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << "problem " << i << ": " << why;
  }
  EXPECT_GE(plans, 6);
}

TEST(CollisionRefusals, StartTouchingAnObstacleNamesTheSphere) {
  PlanRequest r = testing::seed_request(Method::direct);
  ChainPoses poses;
  walk_chain_poses(r.problem.arm.chain, Eigen::Map<const Eigen::VectorXd>(r.problem.start_rad.data(), 3), poses);
  const CollisionSphere& elbow = r.problem.arm.collision_spheres[5];
  r.problem.obstacles.push_back({point_position(poses, elbow.frame, elbow.center_m), 0.05});
  const std::optional<PlanResult> refused = check_request(r);
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, PlanStatus::start_in_collision);
  ASSERT_TRUE(refused->violation);
  EXPECT_EQ(refused->violation->index, 2);
  EXPECT_GE(refused->violation->body, 0);
  // At the end effector alone the same start is fine.
  EXPECT_FALSE(check_request(testing::with_seed_formulation(r)));
}

TEST(CollisionRefusals, BadShapesAndMissingSpheresAreInvalid) {
  auto status_of = [](PlanRequest r) {
    const std::optional<PlanResult> refused = check_request(r);
    return refused ? refused->status : PlanStatus::optimal;
  };
  PlanRequest base = testing::seed_request(Method::direct);
  {
    PlanRequest r = base;
    Obstacle box;
    box.kind = Obstacle::Kind::box;
    box.center_m = {2, 2, 2};
    box.size_m = {0.1, 0.0, 0.1};
    r.problem.obstacles.push_back(box);
    EXPECT_EQ(status_of(r), PlanStatus::invalid_problem);
    r.problem.obstacles.back().size_m = {0.1, 0.1, 0.1};
    r.problem.obstacles.back().orientation = Eigen::Quaterniond(1.0, 0.1, 0.0, 0.0);
    EXPECT_EQ(status_of(r), PlanStatus::invalid_problem);
    r.problem.obstacles.back().orientation = Eigen::Quaterniond::Identity();
    EXPECT_EQ(status_of(r), PlanStatus::optimal);
  }
  {
    PlanRequest r = base;
    Obstacle plane;
    plane.kind = Obstacle::Kind::plane;
    plane.normal = Eigen::Vector3d::Zero();
    r.problem.obstacles.push_back(plane);
    EXPECT_EQ(status_of(r), PlanStatus::invalid_problem);
  }
  {
    PlanRequest r = base;
    r.problem.arm.collision_spheres.push_back({10, Eigen::Vector3d::Zero(), 0.1});
    EXPECT_EQ(status_of(r), PlanStatus::invalid_problem);
    r.problem.arm.collision_spheres.clear();
    EXPECT_EQ(status_of(r), PlanStatus::invalid_problem);
    r.problem.collision.model = CollisionModel::end_effector;
    EXPECT_EQ(status_of(r), PlanStatus::optimal);
  }
}

TEST(Substeps, AutomaticChoiceBoundsThePadding) {
  const Problem p = testing::seed_request(Method::direct).problem;
  const int m = substeps_for(p);
  double largest = 0.0, with_one_less = 0.0;
  for (const CollisionBody& b : collision_bodies(p.arm, CollisionModel::arm)) {
    for (const Obstacle& o : p.obstacles) {
      largest = std::max(largest, sample_padding(p.arm, b, o, p.dt_s / m));
      with_one_less = std::max(with_one_less, sample_padding(p.arm, b, o, p.dt_s / (m - 1)));
    }
  }
  EXPECT_LE(largest, kAutoSubstepPaddingM);
  EXPECT_GT(with_one_less, kAutoSubstepPaddingM);
}

// The padding's promise, tried on random motions at the velocity limits: when every sample of a
// step keeps margin + padding (and the first, first_sample_clearance), the dense motion keeps the
// margin. Both bounds get tried: planes and far spheres take the second-order one.
TEST(Padding, SamplesThatKeepItKeepTheMotionClear) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Arm arm = puma560_arm();
  ChainPoses poses;
  int checked = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    JointVector q0 = random_q(arm, rng), velocity(3);
    for (int j = 0; j < 3; ++j) velocity[j] = u(rng) > 0 ? 1.0 : -1.0;
    const CollisionBody body = collision_bodies(arm, CollisionModel::arm)[static_cast<size_t>(rng() % 14)];
    Obstacle o = obstacle_kinds()[static_cast<size_t>(rng() % 3)];
    walk_chain_poses(arm.chain, q0, poses);
    const Eigen::Vector3d start = point_position(poses, body.frame, body.center_m);
    // Put the obstacle near the body's path so that the constraint can matter.
    o.center_m = start + 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const int substeps = 1 + static_cast<int>(rng() % 6);
    const double dt = 0.2, tau = dt / substeps, margin = 1e-6;
    auto clearance_at = [&](double t) {
      walk_chain_poses(arm.chain, q0 + t * velocity, poses);
      return signed_distance(o, point_position(poses, body.frame, body.center_m)) - body.radius_m;
    };
    const double d0 = clearance_at(0.0);
    if (d0 < 0.0) continue;
    bool samples_hold = clearance_at(tau) >= first_sample_clearance(arm, body, o, tau, margin, d0);
    for (int j = 2; j <= substeps && samples_hold; ++j)
      samples_hold = clearance_at(j * tau) >= margin + sample_padding(arm, body, o, tau);
    if (!samples_hold) continue;
    ++checked;
    for (int i = 0; i <= 2000; ++i) ASSERT_GE(clearance_at(dt * i / 2000.0), margin - 1e-12) << "trial " << trial;
  }
  EXPECT_GT(checked, 1000);
}

// A telescope on a turntable: the prismatic joint's axis turns while it slides, and the Coriolis
// term (2 w u) is part of the end effector's acceleration. The motion q = (0.2 t, 0.25 - 0.5 t)
// over dt = 0.5 s lifts the tip off the x axis by 6.25 mm mid-step and back; a plane that both
// samples keep at their padding must still hold there, so the padding must cover that dip.
TEST(Padding, CoversTheCoriolisTermOfPrismaticJoints) {
  Arm arm;
  arm.name = "custom";
  ElementaryTransform turn, slide;
  turn.kind = ElementaryTransform::Kind::rotation, turn.axis = Axis::z, turn.joint = 0;
  slide.kind = ElementaryTransform::Kind::translation, slide.axis = Axis::x, slide.joint = 1;
  arm.chain.transforms = {turn, slide};
  arm.chain.joint_count = 2;
  arm.joint_min_rad = {-3.0, 0.0}, arm.joint_max_rad = {3.0, 0.5};
  arm.velocity_min_rad_s = {-0.2, -0.5}, arm.velocity_max_rad_s = {0.2, 0.5};
  ASSERT_EQ(validate_arm(arm), "");
  Obstacle plane;
  plane.kind = Obstacle::Kind::plane;
  plane.normal = -Eigen::Vector3d::UnitY();
  const CollisionBody tip = collision_bodies(arm, CollisionModel::end_effector).front();
  double dip = 0.0;
  for (int i = 0; i <= 1000; ++i) {
    const double t = 0.5 * i / 1000.0;
    dip = std::max(dip, (0.25 - 0.5 * t) * std::sin(0.2 * t));
  }
  EXPECT_GT(dip, 6e-3);
  EXPECT_GE(sample_padding(arm, tip, plane, 0.5), dip);
}

// The padding's promise on random motions of the catalogue's prismatic arm (a lift and a telescope
// between revolute joints) at its velocity limits, as for the PUMA above.
TEST(Padding, SamplesThatKeepItKeepPrismaticMotionsClear) {
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const Arm arm = testing::prismatic_arm();
  const std::vector<CollisionBody> bodies = collision_bodies(arm, CollisionModel::arm);
  ChainPoses poses;
  int checked = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const JointVector q0 = random_q(arm, rng);
    JointVector velocity(arm.joint_count());
    for (int j = 0; j < velocity.size(); ++j)
      velocity[j] = (rng() % 2 ? arm.velocity_max_rad_s : arm.velocity_min_rad_s)[static_cast<size_t>(j)];
    const CollisionBody& body = bodies[static_cast<size_t>(rng() % bodies.size())];
    Obstacle o = obstacle_kinds()[static_cast<size_t>(rng() % 3)];
    walk_chain_poses(arm.chain, q0, poses);
    o.center_m = point_position(poses, body.frame, body.center_m) + 0.3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const int substeps = 1 + static_cast<int>(rng() % 6);
    const double dt = 0.5, tau = dt / substeps, margin = 1e-6;
    const auto clearance_at = [&](double t) {
      const JointVector q = q0 + t * velocity;
      // Within the limits only (the prismatic levers count their farthest extension there).
      for (int j = 0; j < q.size(); ++j)
        if (q[j] < arm.joint_min_rad[static_cast<size_t>(j)] || q[j] > arm.joint_max_rad[static_cast<size_t>(j)]) return double{NAN};
      walk_chain_poses(arm.chain, q, poses);
      return signed_distance(o, point_position(poses, body.frame, body.center_m)) - body.radius_m;
    };
    if (std::isnan(clearance_at(dt))) continue;
    const double d0 = clearance_at(0.0);
    if (d0 < 0.0) continue;
    bool samples_hold = clearance_at(tau) >= first_sample_clearance(arm, body, o, tau, margin, d0);
    for (int j = 2; j <= substeps && samples_hold; ++j)
      samples_hold = clearance_at(j * tau) >= margin + sample_padding(arm, body, o, tau);
    if (!samples_hold) continue;
    ++checked;
    for (int i = 0; i <= 2000; ++i) ASSERT_GE(clearance_at(dt * i / 2000.0), margin - 1e-12) << "trial " << trial;
  }
  EXPECT_GT(checked, 150);
}

// The reported clearance of a motion skips pairs and steps that cannot hold its minimum: tried on
// random motions (large joint changes, beyond any velocity limit, and small ones) among many
// obstacles of every kind, against an independent dense sampling.
TEST(MotionClearance, SkippingFarPairsNeverMissesTheMinimum) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Arm arm = arms_with_spheres()[static_cast<size_t>(trial) % arms_with_spheres().size()];
    Problem p;
    p.arm = arm;
    p.dt_s = 0.1;
    p.collision = {trial % 4 == 0 ? CollisionModel::end_effector : CollisionModel::arm, true, 0};
    for (int i = 0; i < 12; ++i) {
      Obstacle o = obstacle_kinds()[static_cast<size_t>(i) % 3];
      o.center_m = Eigen::Vector3d(u(rng), u(rng), 0.5 + u(rng));
      if (o.kind == Obstacle::Kind::plane) o.center_m.z() = -1.5;  // a floor the arm stays above
      p.obstacles.push_back(o);
    }
    std::vector<std::vector<double>> joints;
    JointVector q = random_q(arm, rng);
    const double jump = trial % 2 ? 1.5 : 0.05;
    for (int k = 0; k < 6; ++k) {
      joints.push_back(as_vector(q));
      for (int j = 0; j < q.size(); ++j) q[j] += jump * u(rng);
    }
    const std::optional<Clearance> c = motion_clearance(p, joints);
    const std::optional<double> reference = testing::reference_clearance(p, joints, 2000);
    ASSERT_TRUE(c && reference);
    EXPECT_LE(c->value_m, *reference + 1e-9) << "trial " << trial;
    // Dense samples of a 1.5 rad jump lie ~1 mm apart: the reference itself is that coarse.
    EXPECT_GE(c->value_m, *reference - (jump > 1.0 ? 6e-3 : 1e-4)) << "trial " << trial;
  }
}

// The reported clearance skips intervals by a second-order bound where it holds (collision.cpp,
// ObstaclePairs::lower_bound). Obstacles of every kind are put where they nearly touch a sphere
// in the middle of a step, where no grid point lies and the minimum must be found between them;
// the minimum must never lie above a reference sampled 20000 times a step. (Below it only by what
// the reference misses between its samples: where another sphere is inside a box, the minimum is
// at a kink of the box's distance, and ~1e-5 m of joint motion lies between samples.)
TEST(MotionClearance, TheSecondOrderBoundNeverSkipsAMinimumBetweenTheSamples) {
  std::mt19937_64 rng(47);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int trials = 0;
  // Every test arm with every obstacle kind, with the tool point alone (nothing else can be
  // inside an obstacle) and with every sphere.
  const int arms = static_cast<int>(arms_with_spheres().size());
  for (int trial = 0; trial < arms * 6; ++trial) {
    const Arm arm = arms_with_spheres()[static_cast<size_t>(trial % arms)];
    const int kind = (trial / arms) % 3;
    Problem p;
    p.arm = arm;
    p.dt_s = 0.1;
    p.collision = {(trial / (3 * arms)) % 2 == 0 ? CollisionModel::end_effector : CollisionModel::arm, true, 0};
    std::vector<std::vector<double>> joints;
    JointVector q = random_q(arm, rng);
    for (int k = 0; k < 4; ++k) {
      joints.push_back(as_vector(q));
      // Within the joint limits (the travel bounds' precondition, with prismatic joints).
      for (int j = 0; j < q.size(); ++j)
        q[j] = std::clamp(q[j] + 0.25 * u(rng), arm.joint_min_rad[static_cast<size_t>(j)], arm.joint_max_rad[static_cast<size_t>(j)]);
    }
    // A configuration 0.37 of the way through step 1, and a sphere of the arm there.
    const std::vector<CollisionBody> bodies = collision_bodies(arm, p.collision.model);
    const CollisionBody& body = bodies[static_cast<size_t>(trial) % bodies.size()];
    const JointVector a = Eigen::Map<const Eigen::VectorXd>(joints[1].data(), q.size());
    const JointVector b = Eigen::Map<const Eigen::VectorXd>(joints[2].data(), q.size());
    const Eigen::Vector3d centre =
        testing::reference_point(arm.chain, body.frame, body.center_m, as_vector(a + 0.37 * (b - a)));
    const Eigen::Vector3d away = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const double gap = 1e-4 + body.radius_m;  // the obstacle's surface this far from the centre
    Obstacle o = obstacle_kinds()[static_cast<size_t>(kind)];
    if (o.kind == Obstacle::Kind::sphere) {
      o.center_m = centre + (gap + o.radius_m) * away;
    } else if (o.kind == Obstacle::Kind::plane) {
      o.normal = -away;
      o.center_m = centre + gap * away;
    } else {
      // A face of the box, square to `away`, at the gap.
      o.orientation = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), away);
      o.center_m = centre + (gap + 0.5 * o.size_m.x()) * away;
    }
    // And a sphere 1 mm from the same body at the end of step 2: the smallest clearance at a
    // grid point, which a bound that is too optimistic would take for the minimum.
    const Eigen::Vector3d at_end = testing::reference_point(arm.chain, body.frame, body.center_m, joints[3]);
    const Obstacle near_end{at_end + (1e-3 + body.radius_m + 0.05) * Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized(), 0.05};
    p.obstacles = {o, near_end};
    const std::optional<Clearance> c = motion_clearance(p, joints);
    const std::optional<double> reference = testing::reference_clearance(p, joints, 20000);
    ASSERT_TRUE(c && reference);
    ++trials;
    EXPECT_LE(c->value_m, *reference + 1e-9) << "trial " << trial << ": a minimum was skipped";
    EXPECT_GE(c->value_m, *reference - 2e-5) << "trial " << trial;
    EXPECT_LE(*reference, 1e-4 + 1e-9) << "trial " << trial << ": the obstacle is not where the sphere passes";
  }
  EXPECT_EQ(trials, arms * 6);
}

// The bound motion_clearance skips intervals by. Sound: on random steps of every test arm (joint
// changes up to 1.5 rad, within the limits) and obstacles of every kind near the path, over
// intervals from a whole step to a grid cell, it never exceeds the clearance sampled densely
// inside the interval. Every (arm, obstacle kind, joint change) combination is tried.
TEST(StepClearanceBound, NeverExceedsTheClearanceInsideTheInterval) {
  std::mt19937_64 rng(53);
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  int second_order = 0;
  const int arms = static_cast<int>(arms_with_spheres().size());
  for (int trial = 0; trial < 9 * arms * 12; ++trial) {
    const Arm arm = arms_with_spheres()[static_cast<size_t>(trial % arms)];
    const int kind = (trial / arms) % 3;
    const int size = (trial / (3 * arms)) % 3;
    const std::vector<CollisionBody> bodies = collision_bodies(arm, CollisionModel::arm);
    const CollisionBody& body = bodies[static_cast<size_t>(trial / (9 * arms)) % bodies.size()];
    const JointVector q0 = random_q(arm, rng);
    JointVector dq(q0.size());
    const double jump = size == 0 ? 1.5 : size == 1 ? 0.3 : 0.05;
    for (int j = 0; j < dq.size(); ++j) {
      const double lo = arm.joint_min_rad[static_cast<size_t>(j)], hi = arm.joint_max_rad[static_cast<size_t>(j)];
      dq[j] = std::clamp(q0[j] + jump * u(rng), lo, hi) - q0[j];
    }
    const double length = std::pow(0.5, static_cast<int>(trial % 7));  // 1 .. 1/64
    const double s0 = (1.0 - length) * unit(rng);
    auto centre = [&](double s) {
      return testing::reference_point(arm.chain, body.frame, body.center_m, as_vector(q0 + s * dq));
    };
    // An obstacle near where the centre passes inside the interval.
    Obstacle o = obstacle_kinds()[static_cast<size_t>(kind)];
    const Eigen::Vector3d near = centre(s0 + length * unit(rng));
    const Eigen::Vector3d away = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    const double gap = body.radius_m + 0.02 * unit(rng);
    if (o.kind == Obstacle::Kind::sphere) {
      o.center_m = near + (gap + o.radius_m) * away;
    } else if (o.kind == Obstacle::Kind::plane) {
      o.normal = -away;
      o.center_m = near + gap * away;
    } else {
      o.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(3.0 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized()));
      o.center_m = near + (gap + 0.1) * away;
    }
    auto clearance = [&](double s) { return signed_distance(o, centre(s)) - body.radius_m; };
    const double d_lo = clearance(s0), d_hi = clearance(s0 + length);
    const double bound = step_clearance_lower_bound(o, body.radius_m, step_motion_bounds(arm, body, dq), d_lo, d_hi, length);
    if (bound > 0.5 * (d_lo + d_hi - step_motion_bounds(arm, body, dq).travel_m * length) + 1e-15) ++second_order;
    double inside = std::min(d_lo, d_hi);
    for (int i = 1; i < 2000; ++i) inside = std::min(inside, clearance(s0 + length * i / 2000.0));
    ASSERT_LE(bound, inside + 1e-12) << "trial " << trial << ", obstacle kind " << static_cast<int>(o.kind);
  }
  EXPECT_GT(second_order, 9 * arms * 12 / 3) << "the second-order bound should have been the tighter one often";
}

// And tight where nothing is lost: one joint turning a sphere on a circle past a sphere obstacle
// straight out from the axis, the closest approach in the middle of a short interval. There the
// centre's acceleration (toward the axis, away from the obstacle) and speed are exactly the bounds
// used, so the clearance dips below the interval's ends by nearly K length^2 / 8, and a bound even
// 2% more optimistic would be unsound.
TEST(StepClearanceBound, IsTightForACircleArcPastASphere) {
  const Arm arm = testing::one_joint_arm();
  const std::vector<CollisionBody> bodies = collision_bodies(arm, CollisionModel::arm);
  const CollisionBody& body = bodies.back();  // the farthest from the axis
  const double delta = 0.4;                   // radians per step
  const JointVector q0 = JointVector::Constant(1, -delta / 2), dq = JointVector::Constant(1, delta);
  auto centre = [&](double s) { return testing::reference_point(arm.chain, body.frame, body.center_m, as_vector(q0 + s * dq)); };
  const Eigen::Vector3d closest = centre(0.5);
  const Eigen::Vector3d out = Eigen::Vector3d(closest.x(), closest.y(), 0.0).normalized();
  const Obstacle o{closest + (body.radius_m + 0.01 + 0.3) * out, 0.3};
  auto clearance = [&](double s) { return signed_distance(o, centre(s)) - body.radius_m; };
  for (const double length : {1.0 / 16, 1.0 / 64}) {
    const double lo = 0.5 - length / 2, hi = 0.5 + length / 2;
    const double d_lo = clearance(lo), d_hi = clearance(hi), dip = std::min(d_lo, d_hi) - clearance(0.5);
    const double bound = step_clearance_lower_bound(o, body.radius_m, step_motion_bounds(arm, body, dq), d_lo, d_hi, length);
    ASSERT_LE(bound, clearance(0.5) + 1e-15) << "length " << length;
    EXPECT_GT(dip, 0.98 * (std::min(d_lo, d_hi) - bound)) << "length " << length;
  }
}

}  // namespace
}  // namespace armplan
