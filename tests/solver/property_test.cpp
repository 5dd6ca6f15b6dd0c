// Seeded random problems: whatever the planner answers, a plan must hold, and a failure must say so.
#include <gtest/gtest.h>

#include <random>

#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"

namespace armplan {
namespace {

PlanRequest random_request(std::mt19937_64& rng, Method method) {
  PlanRequest r = testing::with_test_time_limit(testing::random_puma_request(rng, method));
  r.mpc.max_steps = 80;
  return r;
}

class RandomProblems : public ::testing::TestWithParam<int> {};

TEST_P(RandomProblems, PlansHoldOrFailHonestly) {
  std::mt19937_64 rng(static_cast<std::uint64_t>(GetParam()) * 7919u + 17u);
  Planner planner;
  int plans = 0;
  for (Method method : {Method::direct, Method::mpc}) {
    const PlanRequest r = random_request(rng, method);
    const PlanResult result = planner.plan(r);
    if (is_plan(result.status)) {
      ++plans;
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
  // The problems are valid (check_request) with a reachable target and at most three obstacles:
  // an honest failure of one method is allowed, a planner that fails everything is not.
  EXPECT_GE(plans, 1) << "seed " << GetParam() << ": neither method planned";
}

INSTANTIATE_TEST_SUITE_P(Seeded, RandomProblems, ::testing::Range(0, 12));

}  // namespace
}  // namespace armplan
