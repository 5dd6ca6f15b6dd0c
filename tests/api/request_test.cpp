// Request parsing: defaults, the chain form, boundary values, and the bounds checked before allocation.

#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <sstream>

#include "armplan/api/api.hpp"
#include "armplan/solver/kinematics.hpp"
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
      {"collision", {{"model", "arm"}, {"continuous", true}}},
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
  json spheres = json::array();
  for (const CollisionSphere& c : preset.collision_spheres) {
    spheres.push_back({{"frame", c.frame}, {"center", {c.center_m.x(), c.center_m.y(), c.center_m.z()}}, {"radius", c.radius_m}});
  }
  json j = seed();
  j["arm"] = {{"preset", "custom"}, {"chain", chain}, {"joint_min", preset.joint_min_rad}, {"joint_max", preset.joint_max_rad},
              {"collision_spheres", spheres}};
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

  // As many obstacles as allowed. (With the default setting the clearance rows bound them further:
  // Obstacles.TooManyClearanceRowsNameWhatToReduce.)
  json many = seed();
  many["obstacles"] = json(std::vector<json>(limits::kMaxObstacles, {{"center", {5, 5, 5}}, {"radius", 0.1}}));
  many["collision"] = {{"model", "end_effector"}};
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
  allowed.emplace_back("urdf");
  EXPECT_EQ(e.details.at("allowed"), json(allowed));
}

// ------------------------------------------------------------------ URDF arms (issue #14)

std::string panda_urdf() {
  std::ifstream in(std::string(ARMPLAN_SOURCE_DIR) + "/solver/urdf/panda.urdf");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

json panda_urdf_request() {
  return {{"method", "direct"},
          // The preset's ignored pairs, by link name: these links' spheres overlap in every configuration.
          {"arm",
           {{"urdf", panda_urdf()},
            {"base_link", "panda_link0"},
            {"tip_link", "panda_flange"},
            {"self_collision_ignore",
             json::array({json::array({"panda_link3", "panda_link5"}), json::array({"panda_link5", "panda_link7"})})}}},
          {"start", {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785}},
          {"target", {0.45, 0.35, 0.35}}};
}

TEST(Request, UrdfArmReadsTheChainBetweenItsLinks) {
  const PlanRequest r = parse_ok(panda_urdf_request().dump());
  const Arm& arm = r.problem.arm;
  EXPECT_EQ(arm.name, "urdf");
  EXPECT_EQ(arm.joint_count(), 7);
  EXPECT_EQ(arm.collision_spheres.size(), panda_arm().collision_spheres.size());
  EXPECT_EQ(arm.joint_max_rad, panda_arm().joint_max_rad);
  EXPECT_EQ(arm.self_collision_ignore, panda_arm().self_collision_ignore);
  // Overrides apply to the URDF's limits as to a preset's; a tool offset moves the end effector.
  json j = panda_urdf_request();
  j["arm"]["velocity_max"] = {1, 1, 1, 1, 1, 1, 1};
  j["arm"]["tool_offset"] = {0, 0, 0.1};
  const PlanRequest o = parse_ok(j.dump());
  EXPECT_EQ(o.problem.arm.velocity_max_rad_s, std::vector<double>(7, 1.0));
  const JointVector q = Eigen::Map<const Eigen::VectorXd>(o.problem.start_rad.data(), 7);
  EXPECT_NEAR((end_effector_position(o.problem.arm.chain, q) - end_effector_position(arm.chain, q)).norm(), 0.1, 1e-12);
}

TEST(Request, UrdfRefusalsNameTheMemberAndTheElement) {
  struct Case {
    const char* name;
    std::function<void(json&)> edit;
    std::string field, rule, says;
  };
  const std::vector<Case> cases = {
      {"not a string", [](json& j) { j["arm"]["urdf"] = 5; }, "/arm/urdf", "type", "string"},
      {"too large", [](json& j) { j["arm"]["urdf"] = std::string(600 * 1024, ' '); }, "/arm/urdf", "maxLength", "bytes"},
      {"malformed", [](json& j) { j["arm"]["urdf"] = "<robot"; }, "/arm/urdf", "urdf", "parser"},
      {"no base_link", [](json& j) { j["arm"].erase("base_link"); }, "/arm/base_link", "required", ""},
      {"unknown base_link", [](json& j) { j["arm"]["base_link"] = "table"; }, "/arm/base_link", "urdf", "table"},
      {"tip above base", [](json& j) { j["arm"]["base_link"] = "panda_link5"; j["arm"]["tip_link"] = "panda_link2"; },
       "/arm/tip_link", "urdf", "not below"},
      {"floating",
       [](json& j) {
         std::string x = j["arm"]["urdf"];
         const std::string from = "name=\"panda_joint3\" type=\"revolute\"";
         x.replace(x.find(from), from.size(), "name=\"panda_joint3\" type=\"floating\"");
         j["arm"]["urdf"] = x;
       },
       "/arm/urdf", "urdf", "joint \"panda_joint3\" is floating"},
      {"spheres by frame", [](json& j) { j["arm"]["collision_spheres"] = {{{"frame", 2}, {"center", {0, 0, 0}}, {"radius", 0.1}}}; },
       "/arm/collision_spheres/0/frame", "link, not frame", "link"},
      {"spheres off the chain", [](json& j) { j["arm"]["collision_spheres"] = {{{"link", "gripper"}, {"center", {0, 0, 0}}, {"radius", 0.1}}}; },
       "/arm/collision_spheres", "urdf", "gripper"},
      {"with a chain", [](json& j) { j["arm"]["chain"] = json::array({{{"type", "translation"}, {"axis", "z"}, {"value", 1}}}); },
       "/arm/chain", "not with urdf", ""},
      {"other preset", [](json& j) { j["arm"]["preset"] = "panda"; }, "/arm/preset", "enum", "urdf"},
      {"link names without urdf", [](json& j) { j["arm"].erase("urdf"); }, "/arm/base_link", "urdf only", ""},
      {"urdf preset without urdf", [](json& j) { j["arm"] = {{"preset", "urdf"}}; }, "/arm/urdf", "required", ""},
      {"start of the wrong size", [](json& j) { j["start"] = {0, 0, 0}; }, "/start", "", ""},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    json j = panda_urdf_request();
    c.edit(j);
    const ApiError e = parse_error(j.dump());
    EXPECT_EQ(e.field, c.field) << e.message;
    if (!c.rule.empty()) {
      EXPECT_EQ(e.details.value("rule", ""), c.rule) << e.message;
    }
    EXPECT_NE(e.message.find(c.says), std::string::npos) << e.message;
  }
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

// ------------------------------------------------------------------ collision geometry (issue #12)

json two_link_chain() {
  return {{{"type", "rotation"}, {"axis", "y"}, {"joint", 0}},
          {{"type", "translation"}, {"axis", "z"}, {"value", 0.5}},
          {{"type", "rotation"}, {"axis", "y"}, {"joint", 1}},
          {{"type", "translation"}, {"axis", "z"}, {"value", 0.4}}};
}

json two_link_request() {
  return {{"method", "direct"},
          {"arm", {{"chain", two_link_chain()}, {"joint_min", {-2.5, -2.5}}, {"joint_max", {2.5, 2.5}}}},
          {"start", {0.2, 0.4}},
          {"target", {-0.5, 0.0, 0.55}},
          {"obstacles", {{{"center", {-0.05, 0.0, 0.95}}, {"radius", 0.1}}}}};
}

TEST(Collision, DefaultsAreTheWholeArmAlongTheMotion) {
  const PlanRequest r = parse_ok(example("seed-direct.json"));
  EXPECT_EQ(r.problem.collision.model, CollisionModel::arm);
  EXPECT_TRUE(r.problem.collision.continuous);
  EXPECT_EQ(r.problem.collision.substeps, 0);  // automatic
  // The preset brings its own spheres, for its link lengths.
  EXPECT_FALSE(r.problem.arm.collision_spheres.empty());
  EXPECT_EQ(r.problem.arm.collision_spheres.size(), puma560_collision_spheres().size());
  json j = seed();
  j["arm"] = {{"link_lengths", {0.7, 0.25, 0.5, 0.02, 0.09, 0.5}}};
  const std::vector<CollisionSphere> longer = parse_ok(j.dump()).problem.arm.collision_spheres;
  const std::vector<CollisionSphere> expected = puma560_collision_spheres({0.7, 0.25, 0.5, 0.02, 0.09, 0.5});
  ASSERT_EQ(longer.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) EXPECT_EQ(longer[i].center_m, expected[i].center_m) << i;
}

TEST(Collision, SettingIsRead) {
  json j = seed();
  j["collision"] = {{"model", "end_effector"}, {"continuous", false}, {"substeps", 7}};
  const PlanRequest r = parse_ok(j.dump());
  EXPECT_EQ(r.problem.collision.model, CollisionModel::end_effector);
  EXPECT_FALSE(r.problem.collision.continuous);
  EXPECT_EQ(r.problem.collision.substeps, 7);
  j["collision"] = {{"substeps", limits::kMaxSubsteps}};
  EXPECT_EQ(parse_ok(j.dump()).problem.collision.substeps, limits::kMaxSubsteps);
  j["collision"] = json::object();
  EXPECT_EQ(parse_ok(j.dump()).problem.collision.model, CollisionModel::arm);
}

TEST(Collision, SpheresReplaceThePresetsAndSitOnAnyFrame) {
  json j = seed();
  j["arm"] = {{"collision_spheres",
               {{{"frame", 0}, {"center", {0, 0, 0.3}}, {"radius", 0.1}},
                {{"frame", 9}, {"center", {0, 0, 0}}, {"radius", 0}},  // the end-effector frame; a point
                {{"frame", 8.0}, {"center", {0, 0.01, 0.2}}, {"radius", 0.05}}}}};
  const Arm arm = parse_ok(j.dump()).problem.arm;
  ASSERT_EQ(arm.collision_spheres.size(), 3u);
  EXPECT_EQ(arm.collision_spheres[1].frame, 9);
  EXPECT_EQ(arm.collision_spheres[1].radius_m, 0.0);
  EXPECT_EQ(arm.collision_spheres[2].frame, 8);
  EXPECT_EQ(arm.collision_spheres[2].center_m, Eigen::Vector3d(0, 0.01, 0.2));
  // The chain still is the preset's.
  EXPECT_EQ(arm.chain.transforms.size(), puma560_chain().transforms.size());

  json many = seed();
  many["arm"] = {{"collision_spheres", json(std::vector<json>(limits::kMaxCollisionSpheres,
                                                             {{"frame", 8}, {"center", {0, 0, 0.2}}, {"radius", 0.05}}))}};
  EXPECT_EQ(parse_ok(many.dump()).problem.arm.collision_spheres.size(), limits::kMaxCollisionSpheres);
}

TEST(Collision, ACustomChainNeedsSpheresOrTheEndEffectorModel) {
  json j = two_link_request();
  ApiError e = parse_error(j.dump());
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.field, "/arm/collision_spheres");
  EXPECT_EQ(e.details.at("rule"), "required");
  EXPECT_NE(e.message.find("end_effector"), std::string::npos) << e.message;

  // The seed's point model needs no spheres; nor does a chain without obstacles.
  j["collision"] = {{"model", "end_effector"}};
  EXPECT_TRUE(parse_ok(j.dump()).problem.arm.collision_spheres.empty());
  json free = two_link_request();
  free["obstacles"] = json::array();
  EXPECT_TRUE(parse_ok(free.dump()).problem.obstacles.empty());

  json with_spheres = two_link_request();
  with_spheres["arm"]["collision_spheres"] = {{{"frame", 1}, {"center", {0, 0, 0.25}}, {"radius", 0.04}},
                                              {{"frame", 4}, {"center", {0, 0, 0}}, {"radius", 0.03}}};
  const PlanRequest r = parse_ok(with_spheres.dump());
  ASSERT_EQ(r.problem.arm.collision_spheres.size(), 2u);
  EXPECT_EQ(r.problem.arm.collision_spheres[1].frame, 4);  // = chain length: the end-effector frame

  with_spheres["arm"]["collision_spheres"][1]["frame"] = 5;
  e = parse_error(with_spheres.dump());
  EXPECT_EQ(e.field, "/arm/collision_spheres/1/frame");
  EXPECT_EQ(e.details.at("rule"), "maximum");
  EXPECT_EQ(e.details.at("limit"), 4);
  EXPECT_NE(e.message.find("frames 0..4"), std::string::npos) << e.message;
}

TEST(Obstacles, EveryKindIsRead) {
  json j = seed();
  j["obstacles"] = {
      {{"type", "sphere"}, {"center", {0.55, -0.29, 0.86}}, {"radius", 0.1}},
      {{"type", "box"}, {"center", {-0.6, 0.0, 0.3}}, {"size", {0.2, 0.3, 0.6}}},
      {{"type", "box"}, {"center", {-0.6, 0.5, 0.3}}, {"size", {0.2, 0.3, 0.6}},
       {"orientation", {0.9238795325112867, 0, 0, 0.3826834323650898}}},
      {{"type", "plane"}, {"point", {0, 0, -0.05}}, {"normal", {0, 0, 1}}}};
  const std::vector<Obstacle> o = parse_ok(j.dump()).problem.obstacles;
  ASSERT_EQ(o.size(), 4u);
  EXPECT_EQ(o[0].kind, Obstacle::Kind::sphere);
  EXPECT_EQ(o[0].radius_m, 0.1);
  EXPECT_EQ(o[1].kind, Obstacle::Kind::box);
  EXPECT_EQ(o[1].center_m, Eigen::Vector3d(-0.6, 0.0, 0.3));
  EXPECT_EQ(o[1].size_m, Eigen::Vector3d(0.2, 0.3, 0.6));
  EXPECT_EQ(o[1].orientation.coeffs(), Eigen::Quaterniond::Identity().coeffs());  // the default
  EXPECT_EQ(o[2].orientation.w(), 0.9238795325112867);  // already unit: kept as given
  EXPECT_EQ(o[2].orientation.z(), 0.3826834323650898);
  EXPECT_EQ(o[3].kind, Obstacle::Kind::plane);
  EXPECT_EQ(o[3].center_m, Eigen::Vector3d(0, 0, -0.05));  // the plane's point
  EXPECT_EQ(o[3].normal, Eigen::Vector3d(0, 0, 1));
}

TEST(Obstacles, NormalsAndQuaternionsAreScaledToUnitLength) {
  json j = seed();
  j["obstacles"] = {{{"type", "plane"}, {"point", {0, 0, -0.05}}, {"normal", {0, 3, 4}}},
                    {{"type", "box"}, {"center", {-0.6, 0.0, 0.3}}, {"size", {0.2, 0.3, 0.6}},
                     {"orientation", {1.0000005, 0, 0, 0}}}};  // within rounding of unit
  const std::vector<Obstacle> o = parse_ok(j.dump()).problem.obstacles;
  ASSERT_EQ(o.size(), 2u);
  EXPECT_NEAR(o[0].normal.y(), 0.6, 1e-15);
  EXPECT_NEAR(o[0].normal.z(), 0.8, 1e-15);
  EXPECT_NEAR(o[0].normal.norm(), 1.0, 1e-15);
  EXPECT_EQ(o[1].orientation.w(), 1.0);
  // A non-unit quaternion beyond rounding is refused, naming its norm.
  j["obstacles"][1]["orientation"] = {0.99999, 0, 0, 0};
  const ApiError e = parse_error(j.dump());
  EXPECT_EQ(e.field, "/obstacles/1/orientation");
  EXPECT_EQ(e.details.at("rule"), "unit");
  EXPECT_NEAR(e.details.at("norm").get<double>(), 0.99999, 1e-12);
  EXPECT_EQ(e.details.at("tolerance"), limits::kUnitTolerance);
  // A zero normal.
  j["obstacles"][1] = {{"type", "plane"}, {"point", {0, 0, 0}}, {"normal", {0, 0, 0}}};
  const ApiError z = parse_error(j.dump());
  EXPECT_EQ(z.field, "/obstacles/1/normal");
  EXPECT_EQ(z.details.at("rule"), "non-zero");
}

TEST(Obstacles, MembersOfAnotherTypeAreRefused) {
  json j = seed();
  j["obstacles"] = {{{"type", "plane"}, {"point", {0, 0, -0.05}}, {"normal", {0, 0, 1}}, {"radius", 0.1}}};
  ApiError e = parse_error(j.dump());
  EXPECT_EQ(e.field, "/obstacles/0/radius");
  EXPECT_EQ(e.details.at("rule"), "unknown field");
  EXPECT_EQ(e.details.at("allowed"), json({"type", "point", "normal"}));
  j["obstacles"] = {{{"type", "torus"}, {"center", {0, 0, 0}}}};
  e = parse_error(j.dump());
  EXPECT_EQ(e.field, "/obstacles/0/type");
  EXPECT_EQ(e.details.at("allowed"), json({"sphere", "box", "plane"}));
}

TEST(Obstacles, StartInCollisionNamesTheObstacleAndTheSphere) {
  json j = seed();
  // Beside the forearm of the arm standing straight up, clear of its end effector.
  j["start"] = {0, 0, 0};
  j["obstacles"][1] = {{"center", {0.12, -0.15, 1.3}}, {"radius", 0.05}};
  const ApiError e = parse_error(j.dump());
  EXPECT_EQ(e.code, ErrorCode::start_in_collision);
  EXPECT_EQ(e.field, "/obstacles/1");
  EXPECT_EQ(e.details.at("obstacle"), 1);
  EXPECT_EQ(e.details.at("body"), "collision_sphere");
  const int sphere = e.details.at("sphere").get<int>();
  const std::vector<CollisionSphere> spheres = puma560_collision_spheres();
  ASSERT_GE(sphere, 0);
  ASSERT_LT(sphere, static_cast<int>(spheres.size()));
  EXPECT_EQ(spheres[static_cast<std::size_t>(sphere)].frame, 8) << "a forearm sphere";  // frame 8: the forearm's
  EXPECT_NE(e.message.find("collision sphere " + std::to_string(sphere)), std::string::npos) << e.message;
  // The seed's point model does not see it.
  j["collision"] = {{"model", "end_effector"}, {"continuous", false}};
  EXPECT_TRUE(parse_plan_request(j.dump()).has_value());
  // With the point model, a start inside is blamed on the end effector.
  j["obstacles"][1] = {{"center", {0.0203, -0.15, 1.5356}}, {"radius", 0.1}};
  const ApiError point = parse_error(j.dump());
  EXPECT_EQ(point.code, ErrorCode::start_in_collision);
  EXPECT_EQ(point.details, (json{{"obstacle", 1}, {"body", "end_effector"}}));
}

TEST(Obstacles, TooManyClearanceRowsNameWhatToReduce) {
  json j = seed();
  j["direct"]["terminal_time"] = 100;
  j["obstacles"] = json(std::vector<json>(100, {{"center", {5, 5, 5}}, {"radius", 0.1}}));
  ApiError e = parse_error(j.dump());
  EXPECT_EQ(e.field, "/obstacles");
  EXPECT_EQ(e.details.at("rule"), "clearance_rows");
  EXPECT_EQ(e.details.at("limit"), limits::kMaxClearanceRows);
  EXPECT_EQ(e.details.at("steps"), 501);
  EXPECT_EQ(e.details.at("obstacles"), 100);
  EXPECT_EQ(e.details.at("bodies"), puma560_collision_spheres().size());
  EXPECT_GT(e.details.at("rows").get<double>(), limits::kMaxClearanceRows);
  // The seed's formulation needs one row per step and obstacle.
  j["collision"] = {{"model", "end_effector"}, {"continuous", false}};
  EXPECT_EQ(parse_ok(j.dump()).problem.obstacles.size(), 100u);
  j["collision"] = {{"substeps", 64}};
  j["direct"]["terminal_time"] = 5;
  e = parse_error(j.dump());
  EXPECT_EQ(e.field, "/collision/substeps");
  EXPECT_EQ(e.details.at("substeps"), 64);
}

TEST(Request, FromParsedJsonMatchesFromText) {
  const std::string text = example("full-request.json");
  const Expected<PlanRequest> from_json = plan_request_from_json(json::parse(text));
  ASSERT_TRUE(from_json.has_value());
  expect_same_request(*from_json, parse_ok(text));
}

}  // namespace
}  // namespace armplan::api::test
