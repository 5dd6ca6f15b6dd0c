// Request parsing: defaults, the chain form, boundary values, and the bounds checked before allocation.

#include <gtest/gtest.h>

#include "armplan/api/api.hpp"
#include "test_util.hpp"

namespace armplan::api::test {
namespace {

using nlohmann::json;

PlanRequest parse_ok(const std::string& body) {
  Expected<PlanRequest> r = parse_plan_request(body);
  if (!r) ADD_FAILURE() << "refused: " << r.error().message << " " << error_body(r.error()).dump();
  return r ? std::move(r).value() : PlanRequest{};
}

ApiError parse_error(const std::string& body) {
  Expected<PlanRequest> r = parse_plan_request(body);
  if (r) {
    ADD_FAILURE() << "accepted: " << body;
    return {};
  }
  return r.error();
}

json seed() { return json::parse(example("seed-direct.json")); }

TEST(Defaults, FullRequestEqualsSeedDirect) {
  // full-request.json spells out every default that seed-direct.json omits (its joint limits are the
  // preset's rounded to 1e-6 rad, hence the tolerance on them alone).
  expect_same_request(parse_ok(example("full-request.json")), parse_ok(example("seed-direct.json")), 1e-6);
}

TEST(Defaults, MinimalRequestEqualsEveryDefaultSpelledOut) {
  const json minimal = {{"method", "mpc"}, {"start", {0.1, 0.2, 0.3}}, {"target", {0.5, 0.5, 0.5}}};
  const Arm puma = *arm_preset("puma560");
  const json spelled = {
      {"method", "mpc"},
      {"start", {0.1, 0.2, 0.3}},
      {"target", {0.5, 0.5, 0.5}},
      {"obstacles", json::array()},
      {"dt", 0.2},
      {"arm",
       {{"preset", "puma560"},
        {"link_lengths", kPuma560LinkLengthsM},
        {"joint_min", puma.joint_min_rad},
        {"joint_max", puma.joint_max_rad},
        {"velocity_min", puma.velocity_min_rad_s},
        {"velocity_max", puma.velocity_max_rad_s}}},
      {"weights", {{"Q", {1, 1, 1}}, {"R", {1, 1, 1}}, {"Q_terminal", {10, 10, 10}}}},
      {"direct", {{"terminal_time", 5}}},
      {"mpc", {{"horizon", 10}, {"stop_distance", 0.001}, {"max_steps", 500}, {"terminal_weight", 0}, {"warm_start_duals", true}}},
      {"solver",
       {{"tolerance", 1e-8},
        {"max_iterations", 3000},
        {"time_limit_ms", 10000},
        {"starting_strategy", "multi_start"},
        {"max_starts", 4},
        {"obstacle_margin", 1e-6}}}};
  const PlanRequest a = parse_ok(minimal.dump());
  expect_same_request(a, parse_ok(spelled.dump()));
  // The defaults are the solver's own defaults, R made explicit.
  PlanRequest expected;
  expected.method = Method::mpc;
  expected.problem.arm = puma;
  expected.problem.start_rad = {0.1, 0.2, 0.3};
  expected.problem.target_m = Eigen::Vector3d(0.5, 0.5, 0.5);
  expected.problem.weights.R = {1.0, 1.0, 1.0};
  expect_same_request(a, expected);
}

TEST(Defaults, SeedMpcReadsItsSettings) {
  const PlanRequest r = parse_ok(example("seed-mpc.json"));
  EXPECT_EQ(r.method, Method::mpc);
  EXPECT_EQ(r.mpc.horizon, 10);
  EXPECT_EQ(r.mpc.stop_distance_m, 0.001);
  EXPECT_EQ(r.mpc.max_steps, 500);
  ASSERT_EQ(r.problem.obstacles.size(), 2u);
  EXPECT_EQ(r.problem.obstacles[1].center_m, Eigen::Vector3d(0.60, 0.06, 0.86));
  EXPECT_EQ(r.problem.obstacles[1].radius_m, 0.10);
}

TEST(Request, EveryFieldIsRead) {
  json j = seed();
  j["method"] = "mpc";
  j["dt"] = 0.1;
  j["arm"] = {{"link_lengths", {0.7, 0.2, 0.4, 0.02, 0.08, 0.4}},
              {"joint_min", {-2, -2, -2}},
              {"joint_max", {2, 2, 2}},
              {"velocity_min", {-0.5, -0.6, -0.7}},
              {"velocity_max", {0.5, 0.6, 0.7}}};
  j["weights"] = {{"Q", {1, 2, 3}}, {"R", {4, 5, 6}}, {"Q_terminal", {7, 8, 9}}};
  j["direct"] = {{"terminal_time", 3}};
  j["mpc"] = {{"horizon", 12}, {"stop_distance", 0.002}, {"max_steps", 300}, {"terminal_weight", 2.5}, {"warm_start_duals", false}};
  j["solver"] = {{"tolerance", 1e-6}, {"max_iterations", 50}, {"time_limit_ms", 1500.5},
                 {"starting_strategy", "zero_controls"}, {"max_starts", 2}, {"obstacle_margin", 0.01}};
  const PlanRequest r = parse_ok(j.dump());
  EXPECT_EQ(r.method, Method::mpc);
  EXPECT_EQ(r.problem.dt_s, 0.1);
  const Arm expected_arm = puma560_arm({0.7, 0.2, 0.4, 0.02, 0.08, 0.4});
  ASSERT_EQ(r.problem.arm.chain.transforms.size(), expected_arm.chain.transforms.size());
  for (std::size_t i = 0; i < expected_arm.chain.transforms.size(); ++i) {
    EXPECT_EQ(r.problem.arm.chain.transforms[i].value_m, expected_arm.chain.transforms[i].value_m);
  }
  EXPECT_EQ(r.problem.arm.joint_min_rad, std::vector<double>({-2, -2, -2}));
  EXPECT_EQ(r.problem.arm.joint_max_rad, std::vector<double>({2, 2, 2}));
  EXPECT_EQ(r.problem.arm.velocity_min_rad_s, std::vector<double>({-0.5, -0.6, -0.7}));
  EXPECT_EQ(r.problem.arm.velocity_max_rad_s, std::vector<double>({0.5, 0.6, 0.7}));
  EXPECT_EQ(r.problem.weights.Q, std::vector<double>({1, 2, 3}));
  EXPECT_EQ(r.problem.weights.R, std::vector<double>({4, 5, 6}));
  EXPECT_EQ(r.problem.weights.Q_terminal, std::vector<double>({7, 8, 9}));
  EXPECT_EQ(r.direct.terminal_time_s, 3.0);
  EXPECT_EQ(r.mpc.horizon, 12);
  EXPECT_EQ(r.mpc.stop_distance_m, 0.002);
  EXPECT_EQ(r.mpc.max_steps, 300);
  EXPECT_EQ(r.mpc.terminal_weight, 2.5);
  EXPECT_FALSE(r.mpc.warm_start_duals);
  EXPECT_EQ(r.solver.tolerance, 1e-6);
  EXPECT_EQ(r.solver.max_iterations, 50);
  EXPECT_EQ(r.solver.time_limit_ms, 1500.5);
  EXPECT_EQ(r.solver.starting_strategy, StartingStrategy::zero_controls);
  EXPECT_EQ(r.solver.max_starts, 2);
  EXPECT_EQ(r.solver.obstacle_margin_m, 0.01);
}

// The puma560 preset written as a chain is the same arm.
TEST(Request, ChainSpellingPuma560IsThePreset) {
  const KinematicChain puma = puma560_chain();
  json chain = json::array();
  for (const auto& t : puma.transforms) {
    const char* axis = t.axis == Axis::x ? "x" : t.axis == Axis::y ? "y" : "z";
    if (t.kind == ElementaryTransform::Kind::translation) {
      chain.push_back({{"type", "translation"}, {"axis", axis}, {"value", t.value_m}});
    } else {
      json rot = {{"type", "rotation"}, {"axis", axis}, {"offset", t.offset_rad}, {"sign", t.sign}};
      if (t.joint >= 0) rot["joint"] = t.joint;
      chain.push_back(rot);
    }
  }
  const Arm preset = *arm_preset("puma560");
  json j = seed();
  j["arm"] = {{"preset", "custom"}, {"chain", chain}, {"joint_min", preset.joint_min_rad}, {"joint_max", preset.joint_max_rad}};
  PlanRequest custom = parse_ok(j.dump());
  EXPECT_EQ(custom.problem.arm.name, "custom");
  // Velocity limits default to +-1 rad/s for a chain, which are also the preset's.
  custom.problem.arm.name = preset.name;
  expect_same_request(custom, parse_ok(example("seed-direct.json")));
}

TEST(Request, ChainDefinesTheJointCount) {
  json j = seed();
  j["arm"] = {{"chain",
               {{{"type", "rotation"}, {"axis", "z"}, {"joint", 0}},
                {{"type", "translation"}, {"axis", "x"}, {"value", 0.5}},
                {{"type", "rotation"}, {"axis", "z"}},
                {{"type", "rotation"}, {"axis", "y"}, {"joint", 1}, {"sign", -1}},
                {{"type", "translation"}, {"axis", "x"}, {"value", 0.5}}}},
              {"joint_min", {-3, -3}},
              {"joint_max", {3, 3}}};
  j["start"] = {0.1, 0.2};
  j["obstacles"] = json::array();
  j["weights"] = {{"R", {2, 3}}};
  const PlanRequest r = parse_ok(j.dump());
  EXPECT_EQ(r.problem.arm.joint_count(), 2);
  EXPECT_EQ(r.problem.arm.velocity_min_rad_s, std::vector<double>({-1, -1}));
  EXPECT_EQ(r.problem.arm.velocity_max_rad_s, std::vector<double>({1, 1}));
  EXPECT_EQ(r.problem.arm.chain.transforms[2].joint, -1);
  EXPECT_EQ(r.problem.arm.chain.transforms[3].sign, -1.0);
  EXPECT_EQ(r.problem.weights.R, std::vector<double>({2, 3}));
  // Sizes follow n = 2 now.
  j["start"] = {0.1, 0.2, 0.3};
  EXPECT_EQ(parse_error(j.dump()).field, "/start");
}

TEST(Request, BoundaryValuesAreAccepted) {
  json j = seed();
  j["dt"] = 0.2;
  j["direct"]["terminal_time"] = 199.8;  // K = 1000 exactly
  j["solver"] = {{"tolerance", 1e-12}, {"max_iterations", 100000}, {"time_limit_ms", 60000}, {"max_starts", 16},
                 {"obstacle_margin", 0.1}};
  j["mpc"] = {{"horizon", 200}, {"max_steps", 10000}, {"stop_distance", 10}, {"terminal_weight", 1e6}};
  j["weights"] = {{"Q", {0, 1e6, 0}}};
  const PlanRequest r = parse_ok(j.dump());
  EXPECT_EQ(direct_horizon_steps(r.direct.terminal_time_s, r.problem.dt_s), limits::kMaxDirectSteps);

  json many = seed();
  many["obstacles"] = json(std::vector<json>(limits::kMaxObstacles, {{"center", {5, 5, 5}}, {"radius", 0.1}}));
  EXPECT_EQ(parse_ok(many.dump()).problem.obstacles.size(), limits::kMaxObstacles);

  json far = seed();
  far["target"] = {100, -100, 100};
  far["dt"] = 10;
  far["direct"]["terminal_time"] = 600;
  EXPECT_EQ(parse_ok(far.dump()).problem.dt_s, 10.0);
}

TEST(Request, IntegralNumbersAreIntegers) {
  json j = seed();
  j["mpc"] = {{"horizon", 12.0}, {"max_steps", 1e3}};
  const PlanRequest r = parse_ok(j.dump());
  EXPECT_EQ(r.mpc.horizon, 12);
  EXPECT_EQ(r.mpc.max_steps, 1000);
}

TEST(Request, KIsOnlyBoundedForTheDirectMethod) {
  json j = json::parse(example("seed-mpc.json"));
  j["dt"] = 0.001;  // with the default T = 5 s, K would be 5001
  EXPECT_EQ(parse_ok(j.dump()).problem.dt_s, 0.001);
  j["method"] = "direct";
  const ApiError e = parse_error(j.dump());
  EXPECT_EQ(e.field, "/dt");
  EXPECT_EQ(e.details.at("rule"), "horizon_steps");
  EXPECT_EQ(e.details.at("limit"), limits::kMaxDirectSteps);
}

TEST(Request, OversizedBodyIsRefusedBeforeParsing) {
  const std::string body(limits::kMaxBodyBytes + 1, ' ');
  const ApiError e = parse_error(body);
  EXPECT_EQ(e.code, ErrorCode::body_too_large);
  EXPECT_EQ(e.details.at("limit_bytes"), limits::kMaxBodyBytes);
}

TEST(Request, ErrorsSayWhatAndWhere) {
  json j = seed();
  j["obstacles"][1]["radius"] = -0.5;
  const ApiError e = parse_error(j.dump());
  EXPECT_EQ(e.field, "/obstacles/1/radius");
  EXPECT_EQ(e.details.at("rule"), "exclusiveMinimum");
  EXPECT_EQ(e.details.at("limit"), 0.0);
  EXPECT_EQ(e.details.at("value"), -0.5);
  EXPECT_NE(e.message.find("> 0"), std::string::npos) << e.message;

  json u = seed();
  u["solver"] = {{"tolerence", 1e-6}};
  const ApiError unknown = parse_error(u.dump());
  EXPECT_EQ(unknown.field, "/solver/tolerence");
  EXPECT_EQ(unknown.details.at("rule"), "unknown field");
  EXPECT_TRUE(unknown.details.at("allowed").is_array());

  json t = seed();
  t["dt"] = "fast";
  const ApiError type = parse_error(t.dump());
  EXPECT_EQ(type.details.at("rule"), "type");
  EXPECT_EQ(type.details.at("expected"), "number");
  EXPECT_EQ(type.details.at("actual"), "string");
}

TEST(Request, InvalidJsonGivesTheBytePosition) {
  const ApiError e = parse_error("{\"method\": \"direct\",\n \"dt\": }");
  EXPECT_EQ(e.code, ErrorCode::invalid_json);
  EXPECT_EQ(e.field, "");
  EXPECT_EQ(e.details.at("byte"), 29u);  // 1-based: the '}' at offset 28 is where parsing stopped
  EXPECT_EQ(e.message.find("[json.exception"), std::string::npos) << e.message;
}

TEST(Request, UnknownPresetListsThePresets) {
  json j = seed();
  j["arm"] = {{"preset", "nope"}};
  const ApiError e = parse_error(j.dump());
  EXPECT_EQ(e.field, "/arm/preset");
  std::vector<std::string> allowed = arm_preset_names();
  allowed.emplace_back("custom");
  EXPECT_EQ(e.details.at("allowed"), json(allowed));
}

TEST(Request, EveryPresetParsesWithItsOwnSize) {
  for (const std::string& name : arm_preset_names()) {
    const Arm arm = *arm_preset(name);
    json j = {{"method", "direct"}, {"arm", {{"preset", name}}}, {"target", {50, 50, 50}}};
    std::vector<double> start;
    for (int k = 0; k < arm.joint_count(); ++k) start.push_back(0.5 * (arm.joint_min_rad[k] + arm.joint_max_rad[k]));
    j["start"] = start;
    EXPECT_EQ(parse_ok(j.dump()).problem.arm.joint_count(), arm.joint_count()) << name;
  }
}

TEST(Request, FromParsedJsonMatchesFromText) {
  const std::string text = example("full-request.json");
  const Expected<PlanRequest> from_json = plan_request_from_json(json::parse(text));
  ASSERT_TRUE(from_json.has_value());
  expect_same_request(*from_json, parse_ok(text));
}

}  // namespace
}  // namespace armplan::api::test
