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
  // The default setting, echoed with the arm it planned for.
  EXPECT_TRUE(result->min_clearance_at.has_value());
  EXPECT_GE(result->substeps, 1);
  EXPECT_EQ(r.body.at("collision").at("model"), "arm");
  EXPECT_EQ(r.body.at("collision").at("continuous"), true);
  EXPECT_EQ(r.body.at("collision").at("substeps"), result->substeps);
  EXPECT_EQ(r.body.at("arm").at("preset"), "puma560");
  EXPECT_EQ(r.body.at("arm").at("collision_spheres").size(), puma560_collision_spheres().size());
  EXPECT_EQ(r.body.at("min_clearance_at").at("body"), "collision_sphere");
}

// Every obstacle kind, and the seed's formulation, through the whole path.
TEST(PlanJson, BoxesPlanesAndTheSeedFormulationPlan) {
  Planner planner;
  json j = json::parse(planned_example("seed-direct.json"));
  j["obstacles"].push_back({{"type", "box"}, {"center", {-0.6, 0.0, 0.3}}, {"size", {0.2, 0.3, 0.6}},
                            {"orientation", {0.9238795325112867, 0, 0, 0.3826834323650898}}});
  j["obstacles"].push_back({{"type", "plane"}, {"point", {0, 0, -0.05}}, {"normal", {0, 0, 2}}});
  JsonResponse r = plan_json(j.dump(), planner);
  ASSERT_EQ(r.http_status, 200) << r.body.dump();
  EXPECT_GE(r.body.at("min_clearance").get<double>(), -1e-6);
  j["collision"] = {{"model", "end_effector"}, {"continuous", false}};
  r = plan_json(j.dump(), planner);
  ASSERT_EQ(r.http_status, 200) << r.body.dump();
  EXPECT_EQ(r.body.at("collision"),
            (json{{"model", "end_effector"}, {"continuous", false}, {"self_collision", true}, {"substeps", 0}}));
  EXPECT_TRUE(r.body.at("min_self_clearance").is_null());  // the tool point has no pairs
  EXPECT_EQ(r.body.at("min_clearance_at").at("body"), "end_effector");
  EXPECT_EQ(r.body.at("min_clearance_at").at("s"), 1.0);  // at the steps only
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

// plan_json leaves these refusals to the planner (it makes them itself): its answer must be the one
// parse_plan_request gives, member for member, for each kind.
TEST(PlanJson, RefusalsAreTheParsersToTheLetter) {
  Planner planner;
  const json seed = json::parse(planned_example("seed-direct.json"));
  std::vector<json> refused(3, seed);
  refused[0]["start"][2] = -3.0;  // out of the joint's limits
  // An obstacle around the start's tool point, and one around the target.
  const Eigen::Vector3d tool = end_effector_position(puma560_arm().chain, JointVector(Eigen::Vector3d(
                                                                              seed["start"][0], seed["start"][1], seed["start"][2])));
  refused[1]["obstacles"].push_back({{"center", {tool.x(), tool.y(), tool.z()}}, {"radius", 0.05}});
  refused[2]["obstacles"].push_back({{"center", seed["target"]}, {"radius", 0.05}});
  const ErrorCode expected[] = {ErrorCode::start_out_of_limits, ErrorCode::start_in_collision,
                                ErrorCode::target_in_collision};
  for (size_t i = 0; i < refused.size(); ++i) {
    const std::string body = refused[i].dump();
    const Expected<PlanRequest> parsed = parse_plan_request(body);
    ASSERT_FALSE(parsed.has_value()) << i;
    ASSERT_EQ(parsed.error().code, expected[i]) << parsed.error().message;
    const JsonResponse r = plan_json(body, planner);
    EXPECT_EQ(r.error, expected[i]);
    EXPECT_EQ(r.http_status, http_status(expected[i]));
    EXPECT_EQ(r.body, error_body(parsed.error())) << i;
    // And, as for a parser's refusal, no planner outcome for the logs and metrics.
    const PlanJsonOutcome outcome = plan_json(body, planner, PlanJsonOptions{});
    EXPECT_FALSE(outcome.result.has_value()) << i;
    EXPECT_FALSE(outcome.method.has_value()) << i;
    EXPECT_EQ(outcome.response.body, r.body) << i;
  }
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
