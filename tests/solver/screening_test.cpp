// Clearance-row screening (solver/src/clearance_rows.hpp, "Screening"): which rows are posed, that
// a screened plan holds every row (posed or not) under the independent dense check, and that its
// soft-minimum rows cost it little against the plan of posing every row.
#include <IpIpoptApplication.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <limits>
#include <optional>
#include <random>

#include "armplan/solver/planner.hpp"
#include "clearance_rows.hpp"
#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"
#include "initial_guess.hpp"
#include "shooting_nlp.hpp"

namespace armplan {
namespace {

constexpr double kFar = std::numeric_limits<double>::infinity();

detail::ClearanceRows rows_with_pairs(int pairs) {
  detail::ClearanceRows rows;
  rows.pairs.assign(static_cast<size_t>(pairs), detail::ClearancePair{});
  return rows;
}

TEST(Screening, PosesTheRowsTheGuessBringsNear) {
  const detail::ClearanceRows rows = rows_with_pairs(2);
  // Three steps x two pairs: pair 0 near in step 1 only, pair 1 never.
  const std::vector<double> slack = {0.5, kFar, detail::kScreenSlackM / 2, 0.3, 0.4, 0.2};
  EXPECT_EQ(detail::screened_rows(rows, slack, false), (std::vector<char>{0, 0, 1, 0, 0, 0}));
  // Uniform in time: pair 0 in every step.
  EXPECT_EQ(detail::screened_rows(rows, slack, true), (std::vector<char>{1, 0, 1, 0, 1, 0}));
}

TEST(Screening, PosesRowsNearBreakingOnlyWhenARowLeftOutIsBroken) {
  const detail::ClearanceRows rows = rows_with_pairs(2);
  std::vector<char> posed = {1, 0, 0, 0};
  // Row (0, 0) is posed and broken (that is Ipopt's to answer for), the others hold with room.
  EXPECT_FALSE(detail::pose_broken(rows, {-1.0, 0.5, 0.5, 0.5}, false, posed));
  EXPECT_EQ(posed, (std::vector<char>{1, 0, 0, 0}));
  // (1, 1) broken, (1, 0) within kKeepSlackM, (0, 1) clear of it.
  EXPECT_TRUE(detail::pose_broken(rows, {0.0, 0.5, detail::kKeepSlackM / 2, -1e-3}, false, posed));
  EXPECT_EQ(posed, (std::vector<char>{1, 0, 1, 1}));
  std::vector<char> uniform = {1, 0, 1, 0};
  EXPECT_TRUE(detail::pose_broken(rows, {0.0, 0.5, 0.0, -1e-3}, true, uniform));
  EXPECT_EQ(uniform, (std::vector<char>{1, 1, 1, 1}));
}

// The seed: the guess's near rows miss some that the solution breaks, so the planner solves again;
// the plan holds every row, with far fewer rows. A screened solve poses a pair's samples in a step
// as one soft-minimum row, which is at most their least slack (shooting_nlp.hpp): its plan keeps
// at least the clearance every row asks, a little more where samples tie, so it costs no less than
// the plan of posing every sample as its own row, and (here) less than 0.5% more.
TEST(Screening, TheSeedPlanHoldsEveryRowWithFewerRows) {
  for (const Method method : {Method::direct, Method::mpc}) {
    PlanRequest r = testing::with_test_time_limit(testing::seed_request(method));
    r.solver.max_starts = 1;
    // The seed's arm cannot reach itself within its joint limits, but the reach bound keeps 18 of its
    // sphere pairs: posed everywhere, their idle rows lead Ipopt's path to another optimum, and the
    // two plans would not be comparable. Obstacle rows are what this compares.
    r.problem.collision.self_collision = false;
    PlanRequest every = r;
    every.solver.screen_clearance_rows = false;
    Planner planner;
    const PlanResult screened = planner.plan(r);
    const PlanResult all = planner.plan(every);
    ASSERT_TRUE(is_plan(screened.status)) << screened.message;
    ASSERT_TRUE(is_plan(all.status)) << all.message;
    for (const std::string& why : testing::plan_violations(r, screened)) ADD_FAILURE() << why;
    EXPECT_GE(screened.cost, all.cost - 1e-9) << to_string(method);
    EXPECT_LT(screened.cost, all.cost * 1.005) << to_string(method);
    // Direct poses a pair's rows where it is near; mpc in the whole horizon or not at all.
    EXPECT_LT(screened.clearance_rows, method == Method::direct ? all.clearance_rows / 2 : all.clearance_rows)
        << to_string(method);
    if (method == Method::direct) {
      EXPECT_GT(screened.solves, 1) << "the seed's first solve breaks a row left out";
      // ... and is stopped as soon as its iterate does, once the barrier is low.
      EXPECT_GE(screened.interrupted_solves, 1);
      EXPECT_LT(screened.interrupted_solves, screened.solves);
      EXPECT_EQ(all.solves, 1);
      EXPECT_EQ(all.interrupted_solves, 0);
    }
  }
}

// The hook that stops a screened solve early (planner.cpp, solve_screened): it sees each barrier
// update once, with a lower mu each time and the iterate Ipopt holds, and a true answer ends the
// solve at that iterate, which the NLP then hands back as its solution.
TEST(Screening, TheBarrierWatchSeesEachUpdateAndStopsAtTheIterateItSaw) {
  const PlanRequest r = testing::seed_request(Method::direct);
  const int steps = direct_horizon_steps(r.direct.terminal_time_s, r.problem.dt_s);
  Ipopt::SmartPtr<detail::ShootingNlp> nlp = new detail::ShootingNlp();
  nlp->configure(r.problem, steps, detail::direct_terminal_weights(r.problem), r.solver.obstacle_margin_m);
  nlp->set_start(r.problem.start_rad);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication(false);
  ASSERT_EQ(app->Initialize(""), Ipopt::Solve_Succeeded);
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("linear_solver", "mumps");
  app->Options()->SetStringValue("mu_strategy", "monotone");
  for (const bool stop : {false, true}) {
    std::vector<double> mus, seen;
    nlp->set_initial_guess(detail::zero_controls_guess(r.problem.start_rad, steps).z);
    nlp->set_barrier_watch([&](const double* z, double mu) {
      mus.push_back(mu);
      seen.assign(z, z + nlp->variable_count());
      return stop && mu <= 1e-3;
    });
    const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
    ASSERT_GE(mus.size(), 3u) << "stop " << stop;
    for (size_t i = 1; i < mus.size(); ++i) EXPECT_LT(mus[i], mus[i - 1]) << "update " << i;
    if (!stop) {
      EXPECT_EQ(status, Ipopt::Solve_Succeeded);
      EXPECT_FALSE(nlp->interrupted());
      EXPECT_LE(mus.back(), 1e-8) << "the watch missed the last updates";
      continue;
    }
    EXPECT_EQ(status, Ipopt::User_Requested_Stop);
    EXPECT_TRUE(nlp->interrupted());
    EXPECT_LE(mus.back(), 1e-3);
    EXPECT_GT(mus.back(), 1e-8);
    EXPECT_EQ(nlp->solution(), seen) << "the solution handed back is not the iterate the watch saw";
  }
  nlp->set_barrier_watch({});
  EXPECT_FALSE(nlp->interrupted());
}

// A guess far from every obstacle poses no row at all: the first solve is unconstrained, cuts
// through the obstacles, and the rows it breaks are posed after it. The plan still holds.
TEST(Screening, AFreeGuessThatLeadsIntoObstaclesEndsClear) {
  PlanRequest r = testing::with_test_time_limit(testing::seed_request(Method::direct));
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  // A wall of spheres across the straight way from start to target, far from the start.
  r.problem.obstacles.clear();
  for (int i = 0; i < 3; ++i) r.problem.obstacles.push_back({{0.6, 0.1 + 0.08 * i, 0.75}, 0.05});
  const PlanResult result = Planner().plan(r);
  ASSERT_TRUE(is_plan(result.status)) << result.message;
  for (const std::string& why : testing::plan_violations(r, result)) ADD_FAILURE() << why;
  ASSERT_TRUE(result.min_clearance_m);
  EXPECT_GE(*result.min_clearance_m, 0.0);
  EXPECT_GT(result.solves, 1) << "the first solve should have been free of rows and gone through the wall";
}


// Obstacles of every kind 0.3 to 10 mm from a sphere of the arm at random starts: each pair's
// padding is within automatic_padding_limit of its clearance at the start, unless it already has
// the problem's samples per step (substeps_for), and where no pair is held back so, staying at rest (zero
// controls) breaks no row. With the padding of kAutoSubstepPaddingM alone a start that close could
// not stay where it was.
TEST(ClearanceRows, AnArmAtRestNearAnObstacleBreaksNoRowOfItsStart) {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  constexpr double kMargin = 1e-6;
  int near = 0, at_rest = 0;
  for (const Arm& arm : {puma560_arm(), ur5e_arm()}) {
    const std::vector<CollisionBody> bodies = collision_bodies(arm, CollisionModel::arm);
    for (int trial = 0; trial < 400; ++trial) {
      Problem p;
      p.arm = arm;
      p.collision.self_collision = trial % 5 == 0;  // random configurations of the ur5e often touch themselves
      p.dt_s = trial % 2 ? 0.2 : 0.1;
      const JointVector q = testing::random_configuration(arm, rng);
      p.start_rad.assign(q.data(), q.data() + q.size());
      const CollisionBody& body = bodies[static_cast<size_t>(rng() % bodies.size())];
      const Eigen::Vector3d centre = testing::reference_point(arm.chain, body.frame, body.center_m, p.start_rad);
      const double gap = std::array<double, 4>{0.0003, 0.001, 0.003, 0.01}[static_cast<size_t>(trial % 4)];
      Obstacle o;
      if (trial % 3 == 0) {
        const Eigen::Vector3d dir = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
        o.kind = Obstacle::Kind::plane;
        o.center_m = centre + dir * (body.radius_m + gap);
        o.normal = -dir;
      } else if (trial % 3 == 1) {
        const Eigen::Vector3d dir = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
        o.center_m = centre + dir * (body.radius_m + gap + 0.05);
        o.radius_m = 0.05;
      } else {
        const Eigen::Vector3d dir = Eigen::Vector3d::Unit(static_cast<int>(rng() % 3)) * (rng() % 2 ? 1.0 : -1.0);
        o.kind = Obstacle::Kind::box;
        o.center_m = centre + dir * (body.radius_m + gap + 0.05);
        o.size_m = Eigen::Vector3d::Constant(0.1);
      }
      p.obstacles = {o};
      const detail::ClearanceRows rows = detail::make_clearance_rows(p, kMargin);
      const std::vector<double> d0 = detail::pair_clearances(p, rows, p.start_rad);
      if (*std::min_element(d0.begin(), d0.end()) <= kMargin) continue;  // another sphere is closer still
      bool held_back = false;
      for (size_t i = 0; i < rows.pairs.size(); ++i) {
        const double limit = automatic_padding_limit(d0[i], kMargin);
        if (rows.padding_m[i] <= limit) continue;
        ASSERT_GE(rows.pair_samples[i], substeps_for(p)) << "pair " << i << " could have had more samples";
        held_back = true;
      }
      ++near;
      if (held_back) continue;
      ++at_rest;
      const int steps = 5;
      const std::vector<double> rest = detail::zero_controls_guess(p.start_rad, steps).z;
      const std::optional<ConstraintViolation> broken = detail::worst_violation(
          p, rows, d0, p.start_rad, std::vector<double>(p.start_rad.size(), 0.0), rest.data(), steps, 1e-12);
      EXPECT_FALSE(broken) << "trial " << trial << ": " << broken->kind << " by " << broken->amount;
    }
  }
  EXPECT_GT(near, 120);  // 151 and 61 of them with this seed
  EXPECT_GT(at_rest, 40);
}

}  // namespace
}  // namespace armplan
