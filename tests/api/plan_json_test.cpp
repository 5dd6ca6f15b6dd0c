// plan_json(): the whole path with a real planner, as the server and the CLI run it.

#include <gtest/gtest.h>

#include "armplan/api/api.hpp"
#include "test_util.hpp"

namespace armplan::api::test {
namespace {

using nlohmann::json;

TEST(PlanJson, SeedDirectPlans) {
  Planner planner;
  const JsonResponse r = plan_json(planned_example("seed-direct.json"), planner);
  ASSERT_EQ(r.http_status, 200) << r.body.dump();
  EXPECT_FALSE(r.error.has_value());
  const Expected<PlanResult> result = parse_plan_response(r.body);
  ASSERT_TRUE(result.has_value()) << result.error().message;
  EXPECT_TRUE(result->status == PlanStatus::optimal || result->status == PlanStatus::acceptable);
  EXPECT_EQ(result->steps, direct_horizon_steps(5.0, 0.2));
  EXPECT_TRUE(result->min_clearance_m.has_value());
}

TEST(PlanJson, ErrorsCarryTheirHttpStatus) {
  Planner planner;
  const JsonResponse bad = plan_json("{", planner);
  EXPECT_EQ(bad.http_status, 400);
  EXPECT_EQ(bad.error, ErrorCode::invalid_json);
  EXPECT_TRUE(parse_error_body(bad.body).has_value());

  json j = json::parse(planned_example("seed-direct.json"));
  j["start"][1] = 3.0;
  const JsonResponse limits = plan_json(j.dump(), planner);
  EXPECT_EQ(limits.http_status, 422);
  EXPECT_EQ(limits.error, ErrorCode::start_out_of_limits);
  EXPECT_EQ(limits.body.at("error").at("field"), "/start/1");
}

TEST(PlanJson, IterationLimitIsNotConverged) {
  Planner planner;
  json j = json::parse(planned_example("seed-direct.json"));
  j["solver"] = {{"max_iterations", 1}};
  const JsonResponse r = plan_json(j.dump(), planner);
  EXPECT_EQ(r.http_status, 422) << r.body.dump();
  EXPECT_EQ(r.error, ErrorCode::not_converged);
  EXPECT_TRUE(parse_error_body(r.body).has_value()) << r.body.dump();
}

// One planner serves many requests (the server's workers reuse theirs).
TEST(PlanJson, PlannerIsReusable) {
  Planner planner;
  const std::string body = planned_example("seed-direct.json");
  const JsonResponse first = plan_json(body, planner);
  const JsonResponse invalid = plan_json("[]", planner);
  const JsonResponse second = plan_json(body, planner);
  ASSERT_EQ(first.http_status, 200);
  ASSERT_EQ(second.http_status, 200);
  EXPECT_EQ(invalid.http_status, 400);
  EXPECT_EQ(first.body.at("controls"), second.body.at("controls"));
}

}  // namespace
}  // namespace armplan::api::test
