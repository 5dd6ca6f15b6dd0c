// Self-collision: which sphere pairs are checked, the NLP's self rows against finite differences,
// the padding's guarantee for a pair, the reported minimum against dense sampling, the refusal of a
// start in self-collision, the presets' ignore lists, and plans that would run into themselves
// without the rows.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <string>

#include "armplan/solver/collision.hpp"
#include "armplan/solver/planner.hpp"
#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"
#include "nlp_probe.hpp"

namespace armplan {
namespace {

using testing::random_configuration;

std::vector<double> as_vector(const JointVector& q) { return {q.data(), q.data() + q.size()}; }

Problem arm_problem(const Arm& arm) {
  Problem p;
  p.arm = arm;
  p.dt_s = 0.1;
  p.start_rad.assign(static_cast<size_t>(arm.joint_count()), 0.0);
  return p;
}

// Distance between the surfaces of spheres a and b at q, by the independent forward kinematics.
double reference_pair_clearance(const Arm& arm, const SelfPair& pair, const std::vector<double>& q) {
  const CollisionSphere& a = arm.collision_spheres[static_cast<size_t>(pair.a)];
  const CollisionSphere& b = arm.collision_spheres[static_cast<size_t>(pair.b)];
  return (testing::reference_point(arm.chain, a.frame, a.center_m, q) -
          testing::reference_point(arm.chain, b.frame, b.center_m, q))
             .norm() -
         a.radius_m - b.radius_m;
}

std::set<std::pair<int, int>> link_pairs(const Problem& p) {
  std::set<std::pair<int, int>> out;
  for (const SelfPair& s : self_collision_pairs(p)) {
    out.insert({link_of_frame(p.arm.chain, p.arm.collision_spheres[static_cast<size_t>(s.a)].frame),
                link_of_frame(p.arm.chain, p.arm.collision_spheres[static_cast<size_t>(s.b)].frame)});
  }
  return out;
}

// Spheres on links 1, 2 and 5 of the 7-joint chain: 1-2 are adjacent, and so are 2-5 (links 3 and 4
// have none, so 2 and 5 meet at their joints); only 1-5 is checked. The ignore list and the
// settings turn pairs off.
TEST(SelfCollisionPairs, LinksTwoApartAmongThoseWithSpheresUnlessIgnored) {
  Arm arm = testing::seven_joint_arm();
  arm.self_collision_ignore.clear();
  arm.collision_spheres = {{2, Eigen::Vector3d::Zero(), 0.05},   // link 1
                           {4, Eigen::Vector3d::Zero(), 0.05},   // link 2
                           {4, Eigen::Vector3d(0, 0, 0.1), 0.05},  // link 2
                           {8, Eigen::Vector3d::Zero(), 0.05}};  // link 5
  ASSERT_EQ(link_of_frame(arm.chain, 2), 1);
  ASSERT_EQ(link_of_frame(arm.chain, 4), 2);
  ASSERT_EQ(link_of_frame(arm.chain, 8), 5);
  Problem p = arm_problem(arm);
  EXPECT_EQ(link_pairs(p), (std::set<std::pair<int, int>>{{1, 5}}));
  EXPECT_EQ(self_collision_pairs(p).size(), 1U);
  // A sphere on link 4 makes 2-5 two apart as well.
  p.arm.collision_spheres.push_back({7, Eigen::Vector3d::Zero(), 0.05});
  ASSERT_EQ(link_of_frame(arm.chain, 7), 4);
  EXPECT_EQ(link_pairs(p), (std::set<std::pair<int, int>>{{1, 4}, {1, 5}, {2, 5}}));
  p.arm.self_collision_ignore = {{5, 2}};  // either order
  EXPECT_EQ(link_pairs(p), (std::set<std::pair<int, int>>{{1, 4}, {1, 5}}));
  p.collision.self_collision = false;
  EXPECT_TRUE(self_collision_pairs(p).empty());
  p.collision.self_collision = true;
  p.collision.model = CollisionModel::end_effector;
  EXPECT_TRUE(self_collision_pairs(p).empty());
}

// The self rows' Jacobian and Hessian (the Panda's general chain, both spheres moving) against
// central differences, along the motion and at the steps.
TEST(ShootingNlp, SelfCollisionRowDerivativesAgreeWithFiniteDifferences) {
  for (const bool continuous : {true, false}) {
    Problem p = arm_problem(panda_arm());
    p.start_rad = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
    p.target_m = {0.45, 0.35, 0.35};
    p.target_orientation = Eigen::Quaterniond(0.2, 0.9, -0.3, 0.25).normalized();
    p.collision.continuous = continuous;
    detail::ShootingNlp nlp;
    nlp.configure(p, 3, {Eigen::Vector3d(10, 10, 10), 0.0}, 1e-6);
    const auto& pairs = nlp.clearance_rows().pairs;
    const auto self_rows = std::count_if(pairs.begin(), pairs.end(), [](const auto& c) { return c.is_self(); });
    ASSERT_GT(self_rows, 20) << "the Panda's spheres on far links should get rows";
    const testing::NlpProbe probe(nlp, 11, 0.7);
    ASSERT_TRUE(probe.lower_triangle);
    probe.expect_derivatives_match_finite_differences(continuous ? "continuous" : "at the steps");
  }
}

// The same with prismatic joints (a lift and a telescope), a pose target and an obstacle: the
// translations' columns and their mixed second derivatives with the rotations.
TEST(ShootingNlp, PrismaticJointDerivativesAgreeWithFiniteDifferences) {
  for (const bool continuous : {true, false}) {
    Problem p = arm_problem(testing::prismatic_arm());
    p.start_rad = {0.3, 0.1, 0.2, 0.05};
    p.target_m = {0.3, 0.4, 0.7};
    p.target_orientation = Eigen::Quaterniond(0.9, 0.1, -0.3, 0.2).normalized();
    p.obstacles = {{{0.45, 0.2, 0.6}, 0.1}};
    p.collision.continuous = continuous;
    detail::ShootingNlp nlp;
    nlp.configure(p, 3, {Eigen::Vector3d(10, 10, 10), 5.0}, 1e-6);
    const auto& pairs = nlp.clearance_rows().pairs;
    ASSERT_TRUE(std::any_of(pairs.begin(), pairs.end(), [](const auto& c) { return c.is_self(); }));
    ASSERT_TRUE(std::any_of(pairs.begin(), pairs.end(), [](const auto& c) { return !c.is_self(); }));
    const testing::NlpProbe probe(nlp, 13, 0.7);
    ASSERT_TRUE(probe.lower_triangle);
    probe.expect_derivatives_match_finite_differences(continuous ? "continuous" : "at the steps");
  }
}

// eval_h reads the chain poses the last new x walked (Ipopt's new_x = false: the same x) instead of
// walking them again. Its Hessian must be the one an NLP that never evaluated anything gives, to the
// bit: at that x, at the next one, after pose_rows() changes which samples there are (and so their
// order), and after set_start() moves the samples next to X_0.
TEST(ShootingNlp, HessianAtTheLastPointIsTheHessianOfAFreshWalk) {
  Problem p = arm_problem(testing::prismatic_arm());
  p.start_rad = {0.3, 0.1, 0.2, 0.05};
  p.target_m = {0.3, 0.4, 0.7};
  p.obstacles = {{{0.45, 0.2, 0.6}, 0.1}, {{0.1, 0.35, 0.5}, 0.08}};
  const int steps = 4;
  const detail::TerminalWeights terminal{Eigen::Vector3d(10, 10, 10), 0.0};
  detail::ShootingNlp nlp;
  nlp.configure(p, steps, terminal, 1e-6);
  const size_t pairs = nlp.clearance_rows().pairs.size();
  ASSERT_GT(pairs, 2u);
  auto hessian = [](detail::ShootingNlp& of, const std::vector<double>& x, bool new_x) {
    Ipopt::Index nv, m, nnz_j, nnz_h;
    Ipopt::TNLP::IndexStyleEnum style;
    of.get_nlp_info(nv, m, nnz_j, nnz_h, style);
    std::vector<double> lambda(static_cast<size_t>(m)), values(static_cast<size_t>(nnz_h));
    for (size_t i = 0; i < lambda.size(); ++i) lambda[i] = 0.1 + 0.01 * static_cast<double>(i % 17);
    of.eval_h(nv, x.data(), new_x, 0.7, m, lambda.data(), true, nnz_h, nullptr, nullptr, values.data());
    return values;
  };
  auto evaluate_g = [](detail::ShootingNlp& of, const std::vector<double>& x) {
    Ipopt::Index nv, m, nnz_j, nnz_h;
    Ipopt::TNLP::IndexStyleEnum style;
    of.get_nlp_info(nv, m, nnz_j, nnz_h, style);
    std::vector<double> g(static_cast<size_t>(m));
    of.eval_g(nv, x.data(), true, m, g.data());
  };
  // What an NLP in the same state that has evaluated nothing yet gives at x.
  auto fresh = [&](const std::vector<char>& posed, const std::vector<double>& start, const std::vector<double>& x) {
    detail::ShootingNlp other;
    other.configure(p, steps, terminal, 1e-6);
    if (!posed.empty()) other.pose_rows(posed);
    other.set_start(start);
    return hessian(other, x, true);
  };
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  std::vector<double> x1(static_cast<size_t>(nlp.variable_count())), x2 = x1;
  for (double& v : x1) v = u(rng);
  for (double& v : x2) v = u(rng);

  evaluate_g(nlp, x1);
  const std::vector<double> at_x1 = hessian(nlp, x1, false);
  EXPECT_EQ(at_x1, fresh({}, p.start_rad, x1));
  evaluate_g(nlp, x2);
  const std::vector<double> at_x2 = hessian(nlp, x2, false);
  EXPECT_EQ(at_x2, fresh({}, p.start_rad, x2));
  EXPECT_NE(at_x1, at_x2);

  // The rows of the last two steps only: fewer samples, so every sample's place changes.
  std::vector<char> posed(static_cast<size_t>(steps) * pairs, 0);
  std::fill(posed.begin() + 2 * static_cast<std::ptrdiff_t>(pairs), posed.end(), 1);
  nlp.pose_rows(posed);
  EXPECT_EQ(hessian(nlp, x2, false), fresh(posed, p.start_rad, x2));

  // Every row again, and another X_0: the first step's samples along the motion move with it.
  nlp.pose_rows({});
  evaluate_g(nlp, x2);
  const std::vector<double> other_start = {0.1, 0.3, 0.1, 0.1};
  nlp.set_start(other_start);
  EXPECT_EQ(hessian(nlp, x2, false), fresh({}, other_start, x2));
}

// The padding's promise for a pair, tried on random motions of the Panda at its velocity limits:
// when every sample of a step keeps margin + padding (the first, the first-sample bound), the dense
// motion keeps the margin between the two spheres.
// The Panda, and the ur5e, whose wrist-2 sphere does not move relative to the forearm's spheres.
TEST(Padding, SelfPairSamplesThatKeepItKeepTheMotionClear) {
  std::mt19937_64 rng(23);
  for (const Arm& arm : {panda_arm(), ur5e_arm()}) {
  const Problem p = arm_problem(arm);
  const std::vector<SelfPair> pairs = self_collision_pairs(p);
  const std::vector<CollisionBody> bodies = collision_bodies(arm, CollisionModel::arm);
  ASSERT_FALSE(pairs.empty());
  int checked = 0, close = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const JointVector q0 = random_configuration(arm, rng);
    JointVector velocity(arm.joint_count());
    for (int j = 0; j < velocity.size(); ++j)
      velocity[j] = (rng() % 2 ? arm.velocity_max_rad_s : arm.velocity_min_rad_s)[static_cast<size_t>(j)];
    // A pair near contact when there is one (most pairs are far apart most of the time).
    std::vector<SelfPair> near;
    for (const SelfPair& s : pairs) {
      const double d = reference_pair_clearance(arm, s, as_vector(q0));
      if (d >= 0.0 && d < 0.1) near.push_back(s);
    }
    const std::vector<SelfPair>& from = near.empty() ? pairs : near;
    const SelfPair pair = from[static_cast<size_t>(rng() % from.size())];
    const CollisionBody& a = bodies[static_cast<size_t>(pair.a)];
    const CollisionBody& b = bodies[static_cast<size_t>(pair.b)];
    const int substeps = 1 + static_cast<int>(rng() % 6);
    const double dt = 0.1, tau = dt / substeps, margin = 1e-6;
    const auto clearance_at = [&](double t) { return reference_pair_clearance(arm, pair, as_vector(q0 + t * velocity)); };
    const double d0 = clearance_at(0.0);
    if (d0 < 0.0) continue;
    bool samples_hold = clearance_at(tau) >= self_pair_first_sample_clearance(arm, a, b, tau, margin, d0);
    for (int j = 2; j <= substeps && samples_hold; ++j)
      samples_hold = clearance_at(j * tau) >= margin + self_pair_padding(arm, a, b, tau);
    if (!samples_hold) continue;
    ++checked;
    double lowest = INFINITY;
    for (int i = 0; i <= 1000; ++i) lowest = std::min(lowest, clearance_at(dt * i / 1000.0));
    ASSERT_GE(lowest, margin - 1e-12) << "trial " << trial;
    close += lowest < 0.05 ? 1 : 0;
  }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(close, 50) << "too few motions came near enough to test the bound";
  }
}

// A sphere whose centre lies on every joint axis between it and another sphere's frame keeps its
// distance to that sphere: for every preset's pairs that fixed_point_spread calls fixed, the
// independent kinematics at random configurations find the same clearance within 2 spreads, and
// self_pair_closest below it.
TEST(FixedPoint, ACentreOnTheAxesBetweenKeepsItsDistance) {
  std::mt19937_64 rng(31);
  int fixed = 0;
  for (const std::string& name : arm_preset_names()) {
    const Arm arm = *arm_preset(name);
    const std::vector<CollisionBody> bodies = collision_bodies(arm, CollisionModel::arm);
    for (const SelfPair& pair : self_collision_pairs(arm_problem(arm))) {
      const CollisionBody& a = bodies[static_cast<size_t>(pair.a)];
      const CollisionBody& b = bodies[static_cast<size_t>(pair.b)];
      const double spread = fixed_point_spread(arm, b, a.frame);
      if (!std::isfinite(spread)) continue;
      ++fixed;
      const double at_zero = reference_pair_clearance(arm, pair, std::vector<double>(static_cast<size_t>(arm.joint_count()), 0.0));
      for (int trial = 0; trial < 50; ++trial) {
        const double d = reference_pair_clearance(arm, pair, as_vector(random_configuration(arm, rng)));
        ASSERT_NEAR(d, at_zero, 2.0 * spread + 1e-12) << name << " spheres " << pair.a << ", " << pair.b;
        ASSERT_LE(self_pair_closest(arm, a, b), d + 1e-12);
      }
    }
  }
  EXPECT_GE(fixed, 9);  // the ur5e's wrist-2 sphere against 7 forearm and upper-arm spheres, the Panda's 2
}

// The ur5e's forearm sphere 20 and wrist-2 sphere 24 both lie on the wrist-1 axis (24 on the
// wrist-2 axis too): their distance never changes. The speed bound counts the wrist-1 rotation with
// the distance from its origin (0.42 m/s), and its padding, more than their 7.6 mm gap, once made
// every plan at dt 0.15 or 0.25 s "infeasible" with no obstacle at all. Off the axis by more than
// rounding, the centre moves.
TEST(FixedPoint, SpheresOnTheAxesBetweenThemNeedNoPaddingAndThePlansAreFeasible) {
  const Arm arm = ur5e_arm();
  const std::vector<CollisionBody> bodies = collision_bodies(arm, CollisionModel::arm);
  EXPECT_EQ(fixed_point_spread(arm, bodies[24], bodies[20].frame), 0.0);
  EXPECT_EQ(self_pair_padding(arm, bodies[20], bodies[24], 0.05), 0.0);
  EXPECT_NEAR(self_pair_closest(arm, bodies[20], bodies[24]), 0.00755, 5e-5);
  EXPECT_FALSE(std::isfinite(fixed_point_spread(arm, bodies[25], bodies[20].frame)));  // off the wrist-1 axis
  EXPECT_GT(self_pair_padding(arm, bodies[20], bodies[25], 0.05), 0.001);
  CollisionBody nudged = bodies[24];
  nudged.center_m.x() += 4e-10;  // off both axes by rounding: kept in the spread
  EXPECT_GT(fixed_point_spread(arm, nudged, bodies[20].frame), 7e-10);
  EXPECT_GT(self_pair_padding(arm, bodies[20], nudged, 0.05), 1e-9);
  nudged.center_m.x() += 1e-6;
  EXPECT_FALSE(std::isfinite(fixed_point_spread(arm, nudged, bodies[20].frame)));

  PlanRequest r;
  r.method = Method::direct;
  r.problem.arm = arm;
  r.problem.start_rad = {0.0, -1.571, 1.571, -1.571, -1.571, 0.0};
  r.problem.target_m = {0.35, 0.35, 0.3};
  for (const double dt : {0.15, 0.25}) {
    r.problem.dt_s = dt;
    const PlanResult result = Planner().plan(testing::with_test_time_limit(r));
    ASSERT_TRUE(is_plan(result.status)) << "dt " << dt << ": " << result.message;
    for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << "dt " << dt << ": " << why;
  }
}

// The reported self-clearance of a motion against an independent dense sampling, on random motions
// (large and small joint changes) of the 6- and 7-joint arms, along the motion and at the steps.
TEST(MotionSelfClearance, IsTheMinimumOfTheMotion) {
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const std::vector<Arm> arms = {panda_arm(), ur5e_arm(), puma560_6_arm(), testing::seven_joint_arm(), puma560_arm()};
  for (int trial = 0; trial < 25; ++trial) {
    Problem p = arm_problem(arms[static_cast<size_t>(trial) % arms.size()]);
    p.collision.continuous = trial % 5 != 4;
    std::vector<std::vector<double>> joints;
    JointVector q = random_configuration(p.arm, rng);
    const double jump = trial % 2 ? 1.0 : 0.05;
    for (int k = 0; k < 6; ++k) {
      joints.push_back(as_vector(q));
      for (int j = 0; j < q.size(); ++j) q[j] += jump * u(rng);
    }
    const std::optional<SelfClearance> c = motion_self_clearance(p, joints);
    const std::optional<double> reference = testing::reference_self_clearance(p, joints, 2000);
    ASSERT_EQ(c.has_value(), reference.has_value()) << p.arm.name;
    if (!c) continue;
    EXPECT_LE(c->value_m, *reference + kSelfClearanceSlackM + 1e-9) << "trial " << trial;
    EXPECT_GE(c->value_m, *reference - (p.collision.continuous ? (jump > 0.5 ? 3e-3 : 1e-4) : 1e-12)) << "trial " << trial;
    // The location recomputes to the value.
    const SelfPair at{c->at.sphere_a, c->at.sphere_b};
    std::vector<double> there(joints[0].size());
    const auto k = static_cast<size_t>(c->at.step);
    for (size_t j = 0; j < there.size(); ++j) there[j] = joints[k][j] + c->at.s * (joints[k + 1][j] - joints[k][j]);
    EXPECT_NEAR(reference_pair_clearance(p.arm, at, there), c->value_m, 1e-9) << "trial " << trial;
  }
}

// A start whose spheres overlap on links that are checked is refused, naming the spheres, their
// links and the pair to ignore; ignoring that pair lets the same start through.
TEST(SelfCollisionRefusals, StartInSelfCollisionNamesTheSpheresAndLinks) {
  PlanRequest r;
  r.method = Method::direct;
  r.problem = arm_problem(panda_arm());
  r.problem.start_rad = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
  r.problem.target_m = {0.45, 0.35, 0.35};
  ASSERT_FALSE(check_request(r).has_value());
  r.problem.arm.self_collision_ignore = {{5, 7}};  // the preset's [3, 5] left out
  const std::optional<PlanResult> refused = check_request(r);
  ASSERT_TRUE(refused.has_value());
  EXPECT_EQ(refused->status, PlanStatus::start_in_collision);
  ASSERT_TRUE(refused->violation.has_value());
  EXPECT_EQ(refused->violation->kind, "self_collision");
  EXPECT_GT(refused->violation->amount, 0.0);
  EXPECT_NE(refused->message.find("ignore the pair [3, 5]"), std::string::npos) << refused->message;
  const auto link = [&](int sphere) {
    return link_of_frame(r.problem.arm.chain, r.problem.arm.collision_spheres[static_cast<size_t>(sphere)].frame);
  };
  EXPECT_EQ(link(refused->violation->body), 3);
  EXPECT_EQ(link(refused->violation->index), 5);
  r.problem.collision.self_collision = false;
  EXPECT_FALSE(check_request(r).has_value());
}

// The presets' ignore lists are what random configurations within the limits say: every ignored pair
// of links overlaps in all of them (it could never be planned otherwise), and every checked pair of
// links is clear in some (so no pair that always overlaps was missed).
TEST(SelfCollisionPresets, IgnoreListsAreThePairsThatAlwaysOverlap) {
  std::mt19937_64 rng(41);
  for (const std::string& name : arm_preset_names()) {
    SCOPED_TRACE(name);
    const Arm preset = *arm_preset(name);
    Problem every = arm_problem(preset);
    every.arm.self_collision_ignore.clear();
    const std::vector<SelfPair> pairs = self_collision_pairs(every);
    std::map<std::pair<int, int>, int> overlapping;  // links -> configurations where a sphere pair overlaps
    const auto links_of = [&](const SelfPair& s) {
      return std::pair<int, int>{link_of_frame(preset.chain, preset.collision_spheres[static_cast<size_t>(s.a)].frame),
                                 link_of_frame(preset.chain, preset.collision_spheres[static_cast<size_t>(s.b)].frame)};
    };
    for (const SelfPair& s : pairs) overlapping[links_of(s)] = 0;
    constexpr int kConfigurations = 500;
    for (int i = 0; i < kConfigurations; ++i) {
      const std::vector<double> q = as_vector(random_configuration(preset, rng));
      std::set<std::pair<int, int>> seen;
      for (const SelfPair& s : pairs)
        if (reference_pair_clearance(preset, s, q) < 0.0) seen.insert(links_of(s));
      for (const auto& l : seen) ++overlapping[l];
    }
    std::set<std::pair<int, int>> always;
    for (const auto& [links, count] : overlapping)
      if (count == kConfigurations) always.insert(links);
    std::set<std::pair<int, int>> ignored;
    for (const std::array<int, 2>& g : preset.self_collision_ignore) ignored.insert({std::min(g[0], g[1]), std::max(g[0], g[1])});
    EXPECT_EQ(always, ignored);
  }
}

// Motions that run the arm into itself when its spheres are not kept apart (found among random
// start and goal configurations): with self-collision on, both methods keep every checked pair
// apart along the motion (plan_violations recomputes min_self_clearance densely) and still arrive.
TEST(Planner, SelfCollisionKeepsTheArmOffItselfInBothMethods) {
  for (int which = 0; which < testing::kSelfCrossingRequests; ++which) {
    for (const Method method : {Method::direct, Method::mpc}) {
      PlanRequest r = testing::self_crossing_request(method, which);
      SCOPED_TRACE(r.problem.arm.name + (method == Method::direct ? " direct" : " mpc"));
      r = testing::with_test_time_limit(r);
      PlanRequest unchecked = r;
      unchecked.problem.collision.self_collision = false;
      const PlanResult through = Planner().plan(unchecked);
      ASSERT_TRUE(is_plan(through.status)) << through.message;
      const std::optional<double> crossed = testing::reference_self_clearance(r.problem, through.joints_rad, 64);
      ASSERT_TRUE(crossed.has_value());
      EXPECT_LT(*crossed, -0.01) << "without the rows this motion should run the arm into itself";
      const PlanResult kept = Planner().plan(r);
      ASSERT_TRUE(is_plan(kept.status)) << kept.message;
      for (const std::string& why : testing::plan_violations(r, kept)) ADD_FAILURE() << why;
      ASSERT_TRUE(kept.min_self_clearance_m.has_value());
      EXPECT_GE(*kept.min_self_clearance_m, 0.0);
      EXPECT_LT(kept.final_distance_m, 0.005);
    }
  }
}

}  // namespace
}  // namespace armplan
