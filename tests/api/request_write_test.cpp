// serialize_plan_request: the inverse of the parser, exactly (every double through text and back).

#include <gtest/gtest.h>

#include <algorithm>

#include "armplan/api/api.hpp"
#include "common/catalogue.hpp"
#include "test_util.hpp"

namespace armplan::api::test {
namespace {

using nlohmann::json;

// The request parse_plan_request would produce for `r`: an empty weights.R ("all 1") spelled out.
PlanRequest normalised(PlanRequest r) {
  if (r.problem.weights.R.empty()) r.problem.weights.R.assign(static_cast<std::size_t>(r.problem.arm.joint_count()), 1.0);
  return r;
}

PlanRequest seed_request(Method method) {
  PlanRequest r = armplan::testing::seed_request(method);
  r.solver.time_limit_ms = std::min(r.solver.time_limit_ms, limits::kMaxTimeLimitMs);  // see wire_request
  return r;
}

PlanRequest reparse(const PlanRequest& r) {
  const json body = serialize_plan_request(r);
  Expected<PlanRequest> back = parse_plan_request(dump_json(body));
  if (!back) {
    ADD_FAILURE() << "refused: " << dump_json(error_body(back.error())) << "\n" << body.dump();
    return {};
  }
  // The same through an already parsed document.
  Expected<PlanRequest> from_json = plan_request_from_json(body);
  EXPECT_TRUE(from_json.has_value());
  if (from_json) expect_same_request(*from_json, *back);
  return std::move(back).value();
}

class CatalogueRoundTrip : public ::testing::TestWithParam<armplan::testing::CatalogueEntry> {};

// The catalogue's requests as a caller could send them: its time limits are beyond the contract's
// (minutes, for the sanitizer runs), and the parser rightly refuses those.
PlanRequest wire_request(const armplan::testing::CatalogueEntry& entry) {
  PlanRequest r = entry.request;
  r.solver.time_limit_ms = std::min(r.solver.time_limit_ms, limits::kMaxTimeLimitMs);
  return r;
}

TEST_P(CatalogueRoundTrip, ParseOfSerializeIsTheRequest) {
  for (const Method method : {Method::direct, Method::mpc}) {
    PlanRequest r = wire_request(GetParam());
    r.method = method;
    SCOPED_TRACE(armplan::to_string(method));
    expect_same_request(reparse(r), normalised(r));
  }
}

INSTANTIATE_TEST_SUITE_P(Catalogue, CatalogueRoundTrip, ::testing::ValuesIn(armplan::testing::problem_catalogue()),
                         [](const auto& param_info) { return param_info.param.name; });

class ExampleRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(ExampleRoundTrip, SerializeOfParseReparsesToTheSameRequest) {
  const Expected<PlanRequest> parsed = parse_plan_request(example(GetParam()));
  ASSERT_TRUE(parsed.has_value()) << dump_json(error_body(parsed.error()));
  // A URDF arm is written as the chain it resolved to (urdf_arm.cpp: elementary transforms only).
  PlanRequest expected = *parsed;
  if (expected.problem.arm.name == "urdf") expected.problem.arm.name = "custom";
  expect_same_request(reparse(*parsed), expected);
  // A fixed point: serialising the re-parsed request writes the same document.
  EXPECT_EQ(serialize_plan_request(reparse(*parsed)), serialize_plan_request(*parsed));
}

INSTANTIATE_TEST_SUITE_P(Examples, ExampleRoundTrip,
                         ::testing::Values("seed-direct.json", "seed-mpc.json", "full-request.json", "panda-direct.json",
                                           "ur5e-mpc.json", "puma560-6-direct.json", "urdf-panda-direct.json",
                                           "panda-pose-mpc.json"));

TEST(SerializeRequest, WritesEveryMember) {
  const json body = serialize_plan_request(*parse_plan_request(example("seed-mpc.json")));
  for (const char* key :
       {"method", "start", "target", "obstacles", "collision", "dt", "arm", "weights", "direct", "mpc", "solver"}) {
    EXPECT_TRUE(body.contains(key)) << key;
  }
  EXPECT_EQ(body.at("method"), "mpc");
  EXPECT_EQ(body.at("arm").at("preset"), "puma560");
  EXPECT_EQ(body.at("arm").at("link_lengths"), json(kPuma560LinkLengthsM));
  EXPECT_FALSE(body.at("arm").contains("chain"));
  EXPECT_EQ(body.at("mpc").size(), 6u);
  EXPECT_EQ(body.at("solver").size(), 7u);
  EXPECT_EQ(body.at("solver").at("linear_solver"), "armplan_ldl");
  EXPECT_EQ(body.at("weights").at("R"), json({1.0, 1.0, 1.0}));
  // The preset's own spheres are implied by the preset; the default setting is spelled out.
  EXPECT_FALSE(body.at("arm").contains("collision_spheres"));
  EXPECT_EQ(body.at("collision"), (json{{"model", "arm"}, {"continuous", true}, {"self_collision", true}}));
  EXPECT_EQ(body.at("obstacles").at(0), (json{{"type", "sphere"}, {"center", {0.55, -0.29, 0.86}}, {"radius", 0.10}}));
}

TEST(SerializeRequest, ObstacleKindsAndTheCollisionSettingRoundTrip) {
  PlanRequest r = seed_request(Method::mpc);
  Obstacle box;
  box.kind = Obstacle::Kind::box;
  box.center_m = {-0.6, 0.1, 0.3};
  box.size_m = {0.2, 1.0 / 3.0, 0.6};
  box.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  Obstacle plane;
  plane.kind = Obstacle::Kind::plane;
  plane.center_m = {0, 0, -0.05};
  plane.normal = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  r.problem.obstacles.push_back(box);
  r.problem.obstacles.push_back(plane);
  r.problem.collision = {CollisionModel::end_effector, false, 9};
  const json body = serialize_plan_request(r);
  EXPECT_EQ(body.at("collision"),
            (json{{"model", "end_effector"}, {"continuous", false}, {"self_collision", true}, {"substeps", 9}}));
  EXPECT_EQ(body.at("obstacles").at(2).at("type"), "box");
  EXPECT_EQ(body.at("obstacles").at(2).at("orientation").at(0), box.orientation.w());
  EXPECT_FALSE(body.at("obstacles").at(2).contains("radius"));
  EXPECT_EQ(body.at("obstacles").at(3), (json{{"type", "plane"}, {"point", {0.0, 0.0, -0.05}},
                                              {"normal", {plane.normal.x(), plane.normal.y(), plane.normal.z()}}}));
  expect_same_request(reparse(r), normalised(r));

  // Automatic substeps (0) are written by leaving the member out.
  r.problem.collision = {CollisionModel::arm, true, 0};
  EXPECT_FALSE(serialize_plan_request(r).at("collision").contains("substeps"));
  expect_same_request(reparse(r), normalised(r));

  // Self-collision off.
  r.problem.collision.self_collision = false;
  EXPECT_EQ(serialize_plan_request(r).at("collision").at("self_collision"), false);
  EXPECT_FALSE(reparse(r).problem.collision.self_collision);
}

TEST(SerializeRequest, IgnoredSelfCollisionPairsAreWrittenUnlessThePresetsOwn) {
  PlanRequest r = seed_request(Method::direct);
  r.problem.arm = panda_arm();
  r.problem.start_rad = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
  EXPECT_FALSE(serialize_plan_request(r).at("arm").contains("self_collision_ignore"));
  EXPECT_EQ(reparse(r).problem.arm.self_collision_ignore, panda_arm().self_collision_ignore);
  // Another list is written, and reads back.
  const std::vector<std::array<int, 2>> more = {{3, 5}, {5, 7}, {1, 7}};
  r.problem.arm.self_collision_ignore = more;
  EXPECT_EQ(serialize_plan_request(r).at("arm").at("self_collision_ignore"), json(more));
  EXPECT_EQ(reparse(r).problem.arm.self_collision_ignore, more);
  // So does an empty one: then this start, where links 3 and 5 overlap as they always do, is refused.
  r.problem.arm.self_collision_ignore.clear();
  const json empty = serialize_plan_request(r);
  EXPECT_EQ(empty.at("arm").at("self_collision_ignore"), json::array());
  const Expected<PlanRequest> refused = parse_plan_request(empty.dump());
  ASSERT_FALSE(refused.has_value());
  EXPECT_EQ(refused.error().code, ErrorCode::start_in_collision);
  EXPECT_EQ(refused.error().field, "/start");
  EXPECT_EQ(refused.error().details.at("links"), json({3, 5}));
  // The Panda's chain as a custom arm: its list is written whenever it is not empty.
  r.problem.arm.name = "custom";
  r.problem.arm.self_collision_ignore = {{3, 5}, {5, 7}, {2, 6}};
  EXPECT_EQ(serialize_plan_request(r).at("arm").at("self_collision_ignore"), json(r.problem.arm.self_collision_ignore));
  EXPECT_EQ(reparse(r).problem.arm.self_collision_ignore, r.problem.arm.self_collision_ignore);
  r.problem.arm.self_collision_ignore.clear();
  EXPECT_FALSE(serialize_plan_request(r).at("arm").contains("self_collision_ignore"));
}

TEST(SerializeRequest, SpheresAreWrittenUnlessThePresetsOwn) {
  // Spheres of the preset's own for other link lengths follow the lengths: nothing to write.
  PlanRequest r = seed_request(Method::direct);
  r.problem.arm = puma560_arm({0.7, 0.25, 0.5, 0.02, 0.09, 0.5});
  EXPECT_FALSE(serialize_plan_request(r).at("arm").contains("collision_spheres"));
  expect_same_request(reparse(r), normalised(r));

  // Other spheres on the preset are written and replace the preset's.
  r.problem.arm.collision_spheres.pop_back();
  r.problem.arm.collision_spheres.push_back({9, Eigen::Vector3d(0.0, 1.0 / 3.0, 0.05), 0.07});
  const json arm = serialize_plan_request(r).at("arm");
  EXPECT_EQ(arm.at("preset"), "puma560");
  ASSERT_EQ(arm.at("collision_spheres").size(), r.problem.arm.collision_spheres.size());
  EXPECT_EQ(arm.at("collision_spheres").back(), (json{{"frame", 9}, {"center", {0.0, 1.0 / 3.0, 0.05}}, {"radius", 0.07}}));
  expect_same_request(reparse(r), normalised(r));

  // None at all is written too (the parser refuses it with obstacles under the arm model, so plan the point).
  r.problem.arm.collision_spheres.clear();
  r.problem.collision.model = CollisionModel::end_effector;
  EXPECT_EQ(serialize_plan_request(r).at("arm").at("collision_spheres"), json::array());
  expect_same_request(reparse(r), normalised(r));

  // A chain's spheres are always written.
  PlanRequest chain = seed_request(Method::direct);
  chain.problem.arm = armplan::testing::planar_two_link_arm();
  chain.problem.start_rad = {0.2, 0.4};
  chain.problem.target_m = {-0.5, 0.0, 0.55};
  chain.problem.obstacles = {{{-0.05, 0.0, 0.95}, 0.1}};
  const json chain_arm = serialize_plan_request(chain).at("arm");
  EXPECT_EQ(chain_arm.at("preset"), "custom");
  EXPECT_EQ(chain_arm.at("collision_spheres").size(), chain.problem.arm.collision_spheres.size());
  expect_same_request(reparse(chain), normalised(chain));
}

TEST(SerializeRequest, ModifiedPresetStaysAPresetWithOverrides) {
  PlanRequest r = seed_request(Method::direct);
  r.problem.arm = puma560_arm({0.7, 0.25, 0.4, 0.0, 0.08, 0.45});  // a zero length too
  r.problem.arm.joint_max_rad[1] = 1.5;
  r.problem.arm.velocity_min_rad_s = {-0.5, -0.25, -2.0};
  const json arm = serialize_plan_request(r).at("arm");
  EXPECT_EQ(arm.at("preset"), "puma560");
  EXPECT_EQ(arm.at("link_lengths"), json({0.7, 0.25, 0.4, 0.0, 0.08, 0.45}));
  EXPECT_EQ(arm.at("joint_max").at(1), 1.5);
  expect_same_request(reparse(r), normalised(r));
}

TEST(SerializeRequest, ChainArmsAreWrittenAsChains) {
  PlanRequest r = seed_request(Method::mpc);
  r.problem.arm = armplan::testing::seven_joint_arm();
  r.problem.arm.chain.transforms[1].offset_rad = 0.25;  // a rotation with an offset
  ElementaryTransform constant;
  constant.kind = ElementaryTransform::Kind::rotation;
  constant.axis = Axis::x;
  constant.offset_rad = -0.5;  // no joint: a constant rotation
  r.problem.arm.chain.transforms.push_back(constant);
  r.problem.start_rad = {0.1, 0.3, -0.2, 0.5, 0.1, -0.4, 0.2};
  r.problem.target_m = {0.35, 0.3, 0.7};
  r.problem.obstacles.clear();
  r.problem.weights.R = {1, 2, 3, 4, 5, 6, 7};
  r.solver.starting_strategy = StartingStrategy::zero_controls;
  r.mpc.warm_start_duals = false;
  const json body = serialize_plan_request(r);
  EXPECT_EQ(body.at("arm").at("preset"), "custom");
  EXPECT_FALSE(body.at("arm").contains("link_lengths"));
  EXPECT_FALSE(body.at("arm").at("chain").back().contains("joint"));
  expect_same_request(reparse(r), r);

  // The puma560 chain under the name "custom" stays a chain (and keeps its name).
  PlanRequest custom = seed_request(Method::direct);
  custom.problem.arm.name = "custom";
  EXPECT_EQ(serialize_plan_request(custom).at("arm").at("preset"), "custom");
  expect_same_request(reparse(custom), normalised(custom));
}

TEST(SerializeRequest, AwkwardDoublesSurviveText) {
  PlanRequest r = seed_request(Method::direct);
  r.problem.dt_s = 0.1 + 0.2;  // 0.30000000000000004
  r.problem.target_m = {1.0 / 3.0, -2.0 / 7.0, 5e-324 + 0.7};
  r.problem.start_rad = {-0.1, 1e-17, 0.7853981633974483};
  r.solver.tolerance = 1.2345678901234567e-9;
  r.solver.time_limit_ms = 12345.678901234567;
  r.direct.terminal_time_s = 3.0;
  expect_same_request(reparse(r), normalised(r));
}

}  // namespace
}  // namespace armplan::api::test
