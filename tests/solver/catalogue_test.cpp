// Every catalogue problem through both methods, checked as a user would check the plan.
#include <gtest/gtest.h>

#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"

namespace armplan {
namespace {

struct Case {
  testing::CatalogueEntry entry;
  Method method;
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.entry.name << "/" << to_string(c.method); }

std::vector<Case> cases() {
  std::vector<Case> out;
  for (const auto& e : testing::problem_catalogue())
    for (Method m : {Method::direct, Method::mpc}) out.push_back({e, m});
  return out;
}

class CatalogueTest : public ::testing::TestWithParam<Case> {};

TEST_P(CatalogueTest, PlanHoldsAndGetsThere) {
  PlanRequest request = testing::with_test_time_limit(GetParam().entry.request);
  request.method = GetParam().method;
  Planner planner;
  const PlanResult result = planner.plan(request);
  ASSERT_TRUE(is_plan(result.status)) << to_string(result.status) << ": " << result.message;
  for (const std::string& why : testing::plan_violations(request, result)) ADD_FAILURE() << why;
  EXPECT_GT(result.iterations, 0);
  EXPECT_GE(result.total_ms, result.solve_ms);
  if (request.method == Method::direct) {
    EXPECT_EQ(result.status, PlanStatus::optimal);
    EXPECT_LT(result.final_distance_m, GetParam().entry.direct_final_distance_below_m);
    EXPECT_LT(result.final_distance_m, result.distance_to_target_m.front());
    ASSERT_GE(result.chosen_start, 0);
    EXPECT_TRUE(is_plan(result.starts[static_cast<size_t>(result.chosen_start)].status));
    for (const StartReport& s : result.starts)
      if (is_plan(s.status)) {
        EXPECT_GE(s.cost, result.cost) << "the best start must win";
      }
  } else {
    EXPECT_EQ(result.reached, GetParam().entry.mpc_reaches) << "final distance " << result.final_distance_m;
    EXPECT_EQ(result.steps, static_cast<int>(result.step_iterations.size()));
  }
}

INSTANTIATE_TEST_SUITE_P(BothMethods, CatalogueTest, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& param_info) {
                           return param_info.param.entry.name + "_" + to_string(param_info.param.method);
                         });

// mpc.terminal_weight pulls the horizon's last state to the target: where the seed's V = 0 stalls,
// it reaches, and where both reach it does so in fewer steps.
class TerminalWeightTest : public ::testing::TestWithParam<testing::CatalogueEntry> {};

TEST_P(TerminalWeightTest, MpcReachesWhereItCan) {
  PlanRequest request = testing::with_test_time_limit(GetParam().request);
  request.method = Method::mpc;
  Planner planner;
  const PlanResult plain = planner.plan(request);
  request.mpc.terminal_weight = 1.0;
  const PlanResult weighted = planner.plan(request);
  ASSERT_TRUE(is_plan(weighted.status)) << weighted.message;
  for (const std::string& why : testing::plan_violations(request, weighted)) ADD_FAILURE() << why;
  EXPECT_EQ(weighted.reached, GetParam().mpc_reaches_with_terminal_weight);
  if (plain.reached && weighted.reached) {
    EXPECT_LT(weighted.steps, plain.steps);
  }
}

INSTANTIATE_TEST_SUITE_P(Catalogue, TerminalWeightTest, ::testing::ValuesIn(testing::problem_catalogue()),
                         [](const ::testing::TestParamInfo<testing::CatalogueEntry>& param_info) {
                           return param_info.param.name;
                         });

}  // namespace
}  // namespace armplan
