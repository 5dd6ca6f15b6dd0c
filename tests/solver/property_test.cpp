// Seeded random problems: whatever the planner answers, a plan must hold, and a failure must say so.
#include <gtest/gtest.h>

#include <random>

#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"

namespace armplan {
namespace {

PlanRequest random_request(std::mt19937_64& rng, Method method) {
  PlanRequest r;
  r.method = method;
  r.problem.arm = puma560_arm();
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto random_q = [&] {
    std::vector<double> q(3);
    for (size_t j = 0; j < 3; ++j) {
      const double lo = r.problem.arm.joint_min_rad[j], hi = r.problem.arm.joint_max_rad[j];
      q[j] = lo + (hi - lo) * (0.1 + 0.8 * unit(rng));
    }
    return q;
  };
  for (;;) {
    r.problem.start_rad = random_q();
    r.problem.target_m = testing::reference_position(r.problem.arm.chain, random_q());
    const Eigen::Vector3d a = testing::reference_position(r.problem.arm.chain, r.problem.start_rad);
    r.problem.obstacles.clear();
    const int count = static_cast<int>(unit(rng) * 4);
    for (int i = 0; i < count; ++i) {
      const double t = 0.2 + 0.6 * unit(rng);
      const Eigen::Vector3d jitter(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
      r.problem.obstacles.push_back({a + t * (r.problem.target_m - a) + 0.2 * jitter, 0.05 + 0.1 * unit(rng)});
    }
    r.mpc.max_steps = 80;
    r.solver.time_limit_ms = 600000;  // not a speed test; the sanitizers are slow
    if (!check_request(r)) return r;  // redraw when start or target is inside an obstacle
  }
}

class RandomProblems : public ::testing::TestWithParam<int> {};

TEST_P(RandomProblems, PlansHoldOrFailHonestly) {
  std::mt19937_64 rng(static_cast<std::uint64_t>(GetParam()) * 7919u + 17u);
  Planner planner;
  for (Method method : {Method::direct, Method::mpc}) {
    const PlanRequest r = random_request(rng, method);
    const PlanResult result = planner.plan(r);
    if (is_plan(result.status)) {
      for (const std::string& why : testing::plan_violations(r, result))
        ADD_FAILURE() << "seed " << GetParam() << " " << to_string(method) << ": " << why;
    } else {
      EXPECT_FALSE(result.message.empty());
      EXPECT_FALSE(result.ipopt_status.empty());
      if (method == Method::direct) {
        EXPECT_TRUE(result.controls_rad_s.empty());
      } else {
        EXPECT_GE(result.failed_step, 0);
      }
      RecordProperty("failure", to_string(result.status));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Seeded, RandomProblems, ::testing::Range(0, 12));

}  // namespace
}  // namespace armplan
