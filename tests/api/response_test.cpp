// The 200 body: exactly the documented members, doubles at full precision, and a PlanResult that
// round-trips; failed results become the documented error bodies.

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "armplan/api/api.hpp"
#include "test_util.hpp"

namespace armplan::api::test {
namespace {

using nlohmann::json;

std::set<std::string> keys(const json& object) {
  std::set<std::string> out;
  for (const auto& item : object.items()) out.insert(item.key());
  return out;
}

// Awkward doubles on purpose: nothing short prints them exactly.
PlanResult sample(Method method) {
  PlanResult r;
  r.method = method;
  r.status = method == Method::direct ? PlanStatus::optimal : PlanStatus::reached;
  r.ipopt_status = "Solve_Succeeded";
  r.steps = 2;
  r.dt_s = 0.2;
  r.controls_rad_s = {{0.1, -1.0 / 3.0, 2e-17}, {std::nextafter(1.0, 2.0), 0.0, -0.25}};
  r.joints_rad = {{-0.785398, -0.785398, -1.047198}, {-0.765398, -0.8520646666666666, -1.047198}, {0.1, 0.2, 0.3}};
  r.end_effector_m = {Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(M_PI, M_E, -1e-300), Eigen::Vector3d(1, 2, 3)};
  r.distance_to_target_m = {1.0 / 7.0, 0.5, 1e-5 / 3.0};
  r.final_distance_m = 1e-5 / 3.0;
  r.min_clearance_m = 0.123456789012345678;
  r.min_clearance_at = ClearanceLocation{1, 0.3125, 4, 1};
  r.substeps = 5;
  r.cost = 12.345678901234567;
  r.reached = method == Method::mpc;
  r.iterations = 42;
  if (method == Method::mpc) {
    r.step_iterations = {30, 12};
    r.step_solve_ms = {1.5, 0.75};
  }
  r.solve_ms = 3.25;
  r.total_ms = 4.125;
  r.starts = {{"zero_controls", PlanStatus::infeasible, "Infeasible_Problem_Detected", 20, 0.0, 1.0},
              {"ik_path_0", PlanStatus::optimal, "Solve_Succeeded", 22, 12.345678901234567, 2.25}};
  r.chosen_start = 1;
  return r;
}

// The problem the sample plans: the puma560 preset, the default collision setting.
Problem problem() {
  Problem p;
  p.arm = puma560_arm();
  p.start_rad = {-0.785398, -0.785398, -1.047198};
  p.obstacles = {{{0.55, -0.29, 0.86}, 0.10}, {{0.60, 0.06, 0.86}, 0.10}};
  return p;
}

json serialize_plan(const PlanResult& r) { return api::serialize_plan(r, problem()); }

TEST(Response, DirectHasExactlyTheDocumentedMembers) {
  const json body = serialize_plan(sample(Method::direct));
  EXPECT_EQ(keys(body), (std::set<std::string>{"method", "status", "steps", "dt", "controls", "joints", "end_effector",
                                               "distance_to_target", "final_distance", "min_clearance",
                                               "min_clearance_at", "min_self_clearance", "min_self_clearance_at", "arm",
                                               "obstacles", "collision", "cost", "solver", "timing"}));
  EXPECT_EQ(keys(body.at("solver")), (std::set<std::string>{"iterations", "status", "starts", "chosen_start",
                                                            "linear_solver", "linear_solver_fallbacks", "solves"}));
  EXPECT_EQ(keys(body.at("timing")), (std::set<std::string>{"solve_ms", "total_ms"}));
  EXPECT_EQ(keys(body.at("solver").at("starts").at(0)),
            (std::set<std::string>{"name", "status", "ipopt_status", "iterations", "cost", "solve_ms"}));
  EXPECT_EQ(body.at("method"), "direct");
  EXPECT_EQ(body.at("status"), "optimal");
  EXPECT_EQ(body.at("solver").at("status"), "Solve_Succeeded");
  EXPECT_TRUE(body.at("solver").at("starts").at(0).at("cost").is_null());  // that start gave no plan
  EXPECT_EQ(body.at("solver").at("starts").at(0).at("status"), "infeasible");
}

TEST(Response, MpcAddsReachedAndPerStepFigures) {
  const json body = serialize_plan(sample(Method::mpc));
  EXPECT_EQ(keys(body), (std::set<std::string>{"method", "status", "steps", "dt", "controls", "joints", "end_effector",
                                               "distance_to_target", "final_distance", "min_clearance",
                                               "min_clearance_at", "min_self_clearance", "min_self_clearance_at", "arm",
                                               "obstacles", "collision", "cost", "reached", "solver",
                                               "timing"}));
  EXPECT_EQ(keys(body.at("solver")),
            (std::set<std::string>{"iterations", "status", "step_iterations", "starts", "chosen_start", "linear_solver",
                                   "linear_solver_fallbacks", "solves"}));
  EXPECT_EQ(keys(body.at("timing")), (std::set<std::string>{"solve_ms", "total_ms", "step_solve_ms"}));
  EXPECT_EQ(body.at("reached"), true);
  EXPECT_EQ(body.at("status"), "reached");
}

TEST(Response, ShapesFollowSteps) {
  const json body = serialize_plan(sample(Method::direct));
  EXPECT_EQ(body.at("controls").size(), 2u);
  EXPECT_EQ(body.at("joints").size(), 3u);
  EXPECT_EQ(body.at("end_effector").size(), 3u);
  EXPECT_EQ(body.at("end_effector").at(1).size(), 3u);
  EXPECT_EQ(body.at("distance_to_target").size(), 3u);
}

void expect_same_result(const PlanResult& a, const PlanResult& b) {
  EXPECT_EQ(a.method, b.method);
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.ipopt_status, b.ipopt_status);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.dt_s, b.dt_s);
  EXPECT_EQ(a.controls_rad_s, b.controls_rad_s);
  EXPECT_EQ(a.joints_rad, b.joints_rad);
  EXPECT_EQ(a.end_effector_m, b.end_effector_m);
  EXPECT_EQ(a.distance_to_target_m, b.distance_to_target_m);
  EXPECT_EQ(a.final_distance_m, b.final_distance_m);
  EXPECT_EQ(a.min_clearance_m, b.min_clearance_m);
  ASSERT_EQ(a.min_clearance_at.has_value(), b.min_clearance_at.has_value());
  if (a.min_clearance_at) {
    EXPECT_EQ(a.min_clearance_at->step, b.min_clearance_at->step);
    EXPECT_EQ(a.min_clearance_at->s, b.min_clearance_at->s);
    EXPECT_EQ(a.min_clearance_at->body, b.min_clearance_at->body);
    EXPECT_EQ(a.min_clearance_at->obstacle, b.min_clearance_at->obstacle);
  }
  EXPECT_EQ(a.substeps, b.substeps);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.reached, b.reached);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_EQ(a.step_iterations, b.step_iterations);
  EXPECT_EQ(a.solve_ms, b.solve_ms);
  EXPECT_EQ(a.total_ms, b.total_ms);
  EXPECT_EQ(a.step_solve_ms, b.step_solve_ms);
  ASSERT_EQ(a.starts.size(), b.starts.size());
  for (std::size_t i = 0; i < a.starts.size(); ++i) {
    EXPECT_EQ(a.starts[i].name, b.starts[i].name);
    EXPECT_EQ(a.starts[i].status, b.starts[i].status);
    EXPECT_EQ(a.starts[i].ipopt_status, b.starts[i].ipopt_status);
    EXPECT_EQ(a.starts[i].iterations, b.starts[i].iterations);
    EXPECT_EQ(a.starts[i].solve_ms, b.starts[i].solve_ms);
    if (is_plan(a.starts[i].status)) {
      EXPECT_EQ(a.starts[i].cost, b.starts[i].cost);
    }
  }
  EXPECT_EQ(a.chosen_start, b.chosen_start);
}

// Through text, as a client sees it: every double comes back bit for bit.
TEST(Response, RoundTripsThroughText) {
  for (const Method m : {Method::direct, Method::mpc}) {
    const PlanResult original = sample(m);
    const std::string text = dump_json(serialize_plan(original));
    const Expected<PlanResult> back = parse_plan_response(json::parse(text));
    ASSERT_TRUE(back.has_value()) << back.error().message;
    expect_same_result(original, *back);
  }
}

TEST(Response, NoObstaclesMeansNullClearance) {
  PlanResult r = sample(Method::direct);
  r.min_clearance_m.reset();
  r.min_clearance_at.reset();
  r.chosen_start = -1;
  const json body = serialize_plan(r);
  EXPECT_TRUE(body.at("min_clearance").is_null());
  EXPECT_TRUE(body.at("min_clearance_at").is_null());
  EXPECT_TRUE(body.at("solver").at("chosen_start").is_null());
  const Expected<PlanResult> back = parse_plan_response(body);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_FALSE(back->min_clearance_m.has_value());
  EXPECT_FALSE(back->min_clearance_at.has_value());
  EXPECT_EQ(back->chosen_start, -1);
}

TEST(Response, SaysWhereTheClearanceIsSmallest) {
  const json body = serialize_plan(sample(Method::direct));
  const json& at = body.at("min_clearance_at");
  EXPECT_EQ(keys(at), (std::set<std::string>{"step", "s", "time", "body", "sphere", "obstacle"}));
  EXPECT_EQ(at.at("step"), 1);
  EXPECT_EQ(at.at("s"), 0.3125);
  EXPECT_EQ(at.at("time"), (1 + 0.3125) * 0.2);
  EXPECT_EQ(at.at("body"), "collision_sphere");
  EXPECT_EQ(at.at("sphere"), 4);
  EXPECT_EQ(at.at("obstacle"), 1);
  // The seed's point: no sphere index.
  PlanResult r = sample(Method::direct);
  r.min_clearance_at = ClearanceLocation{0, 1.0, -1, 0};
  const json point = serialize_plan(r).at("min_clearance_at");
  EXPECT_EQ(point, (json{{"step", 0}, {"s", 1.0}, {"time", 0.2}, {"body", "end_effector"}, {"obstacle", 0}}));
}

TEST(Response, SaysWhereTheArmComesClosestToItself) {
  PlanResult r = sample(Method::direct);
  EXPECT_TRUE(serialize_plan(r).at("min_self_clearance").is_null());
  EXPECT_TRUE(serialize_plan(r).at("min_self_clearance_at").is_null());
  r.min_self_clearance_m = 0.0421;
  r.min_self_clearance_at = SelfClearanceLocation{1, 0.5, 0, 3};
  const json body = serialize_plan(r);
  EXPECT_EQ(body.at("min_self_clearance"), 0.0421);
  EXPECT_EQ(body.at("min_self_clearance_at"),
            (json{{"step", 1}, {"s", 0.5}, {"time", 0.30000000000000004}, {"sphere_a", 0}, {"sphere_b", 3}}));
  const Expected<PlanResult> back = parse_plan_response(body);
  ASSERT_TRUE(back.has_value()) << back.error().message << " at " << back.error().field;
  EXPECT_EQ(back->min_self_clearance_m, 0.0421);
  ASSERT_TRUE(back->min_self_clearance_at.has_value());
  EXPECT_EQ(back->min_self_clearance_at->sphere_b, 3);
  // One without the other is not a response.
  json broken = body;
  broken["min_self_clearance_at"] = nullptr;
  EXPECT_EQ(parse_plan_response(broken).error().field, "/min_self_clearance_at");
  broken = body;
  broken["min_self_clearance_at"]["sphere_b"] = 14;  // the PUMA's spheres are 0..13
  EXPECT_EQ(parse_plan_response(broken).error().field, "/min_self_clearance_at/sphere_b");
  broken["min_self_clearance_at"]["sphere_b"] = 0;  // sphere_a
  EXPECT_EQ(parse_plan_response(broken).error().field, "/min_self_clearance_at/sphere_b");
}

TEST(Response, EchoesTheResolvedArmAndCollisionSetting) {
  const json body = serialize_plan(sample(Method::direct));
  const json& arm = body.at("arm");
  EXPECT_EQ(keys(arm), (std::set<std::string>{"preset", "chain", "joint_min", "joint_max", "velocity_min", "velocity_max",
                                              "collision_spheres", "self_collision_ignore"}));
  const Arm puma = puma560_arm();
  EXPECT_EQ(arm.at("preset"), "puma560");
  EXPECT_EQ(arm.at("joint_min"), json(puma.joint_min_rad));
  EXPECT_EQ(arm.at("velocity_max"), json(puma.velocity_max_rad_s));
  // The chain in the request's format: Tz(L1) Rz(q1) Ty(-L2) ...
  ASSERT_EQ(arm.at("chain").size(), puma.chain.transforms.size());
  EXPECT_EQ(arm.at("chain").at(0), (json{{"type", "translation"}, {"axis", "z"}, {"value", kPuma560LinkLengthsM[0]}}));
  EXPECT_EQ(arm.at("chain").at(1), (json{{"type", "rotation"}, {"axis", "z"}, {"offset", 0.0}, {"joint", 0}, {"sign", 1.0}}));
  EXPECT_EQ(arm.at("chain").at(3).at("sign"), -1.0);
  ASSERT_EQ(arm.at("collision_spheres").size(), puma.collision_spheres.size());
  const CollisionSphere& last = puma.collision_spheres.back();
  EXPECT_EQ(arm.at("collision_spheres").back(),
            (json{{"frame", last.frame}, {"center", {last.center_m.x(), last.center_m.y(), last.center_m.z()}},
                  {"radius", last.radius_m}}));
  EXPECT_EQ(arm.at("self_collision_ignore"), json::array());
  EXPECT_EQ(body.at("collision"), (json{{"model", "arm"}, {"continuous", true}, {"self_collision", true}, {"substeps", 5}}));

  // The chain sent back as a custom arm (with its spheres) is the same arm.
  json request = json::parse(example("seed-direct.json"));
  request["arm"] = arm;
  request["arm"]["preset"] = "custom";
  const Expected<PlanRequest> back = parse_plan_request(request.dump());
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->problem.arm.chain.transforms.size(), puma.chain.transforms.size());
  EXPECT_EQ(back->problem.arm.collision_spheres.size(), puma.collision_spheres.size());

  // And parse_plan_response gives them back.
  PlannedSetting setting;
  const Expected<PlanResult> parsed = parse_plan_response(body, &setting);
  ASSERT_TRUE(parsed.has_value()) << parsed.error().message << " at " << parsed.error().field;
  EXPECT_EQ(setting.arm.name, "puma560");
  EXPECT_EQ(setting.arm.joint_count(), 3);
  EXPECT_EQ(setting.arm.joint_max_rad, puma.joint_max_rad);
  ASSERT_EQ(setting.arm.collision_spheres.size(), puma.collision_spheres.size());
  EXPECT_EQ(setting.arm.collision_spheres[2].center_m, puma.collision_spheres[2].center_m);
  EXPECT_EQ(setting.collision.model, CollisionModel::arm);
  EXPECT_TRUE(setting.collision.continuous);
  EXPECT_EQ(setting.collision.substeps, 5);
  ASSERT_EQ(setting.obstacles.size(), 2U);
  EXPECT_EQ(setting.obstacles[1].center_m, Eigen::Vector3d(0.60, 0.06, 0.86));
  EXPECT_EQ(body.at("obstacles").at(0), (json{{"type", "sphere"}, {"center", {0.55, -0.29, 0.86}}, {"radius", 0.10}}));
  Problem again;
  again.arm = setting.arm;
  again.collision = setting.collision;
  again.obstacles = setting.obstacles;
  EXPECT_EQ(api::serialize_plan(*parsed, again), body);
}

TEST(Response, TheSeedFormulationIsEchoed) {
  Problem p = problem();
  p.collision = {CollisionModel::end_effector, false, 0};
  PlanResult r = sample(Method::mpc);
  r.substeps = 0;
  r.min_clearance_at = ClearanceLocation{1, 1.0, -1, 0};
  const json body = api::serialize_plan(r, p);
  EXPECT_EQ(body.at("collision"),
            (json{{"model", "end_effector"}, {"continuous", false}, {"self_collision", true}, {"substeps", 0}}));
  EXPECT_EQ(body.at("min_clearance_at").at("body"), "end_effector");
  EXPECT_FALSE(body.at("min_clearance_at").contains("sphere"));
  PlannedSetting setting;
  ASSERT_TRUE(parse_plan_response(body, &setting).has_value());
  EXPECT_EQ(setting.collision.model, CollisionModel::end_effector);
  EXPECT_FALSE(setting.collision.continuous);
}

TEST(Response, ParseRefusesOtherShapes) {
  json body = serialize_plan(sample(Method::direct));
  json extra = body;
  extra["colour"] = 1;
  EXPECT_EQ(parse_plan_response(extra).error().field, "/colour");
  json mpc_only = body;
  mpc_only["reached"] = true;
  EXPECT_EQ(parse_plan_response(mpc_only).error().field, "/reached");
  json short_joints = body;
  short_joints["joints"].erase(0);
  EXPECT_EQ(parse_plan_response(short_joints).error().field, "/joints");
  json failure = body;
  failure["status"] = "infeasible";
  EXPECT_EQ(parse_plan_response(failure).error().field, "/status");
  json no_arm = body;
  no_arm.erase("arm");
  EXPECT_EQ(parse_plan_response(no_arm).error().field, "/arm");
  json no_collision = body;
  no_collision.erase("collision");
  EXPECT_EQ(parse_plan_response(no_collision).error().field, "/collision");
  json point_with_sphere = body;
  point_with_sphere["min_clearance_at"]["body"] = "end_effector";
  EXPECT_EQ(parse_plan_response(point_with_sphere).error().field, "/min_clearance_at/sphere");
  json at_without_clearance = body;
  at_without_clearance["min_clearance"] = nullptr;
  EXPECT_EQ(parse_plan_response(at_without_clearance).error().field, "/min_clearance_at");
  json bad_frame = body;
  bad_frame["arm"]["collision_spheres"][0]["frame"] = 10;
  EXPECT_EQ(parse_plan_response(bad_frame).error().field, "/arm/collision_spheres/0/frame");
  json other_joints = body;
  other_joints["arm"]["chain"].erase(1);  // joint 0 gone: a chain that is not valid
  EXPECT_EQ(parse_plan_response(other_joints).error().field, "/arm/chain");
}

// ------------------------------------------------------------------ failures

PlanRequest seed_request() {
  Expected<PlanRequest> r = parse_plan_request(example("seed-direct.json"));
  EXPECT_TRUE(r.has_value());
  return r ? *r : PlanRequest{};
}

PlanResult failed(PlanStatus status, Method method = Method::direct) {
  PlanResult r;
  r.method = method;
  r.status = status;
  r.message = "why it failed";
  return r;
}

TEST(ErrorFromResult, StatusesMapToCodes) {
  const PlanRequest req = seed_request();
  const std::pair<PlanStatus, ErrorCode> table[] = {
      {PlanStatus::invalid_problem, ErrorCode::invalid_request},
      {PlanStatus::start_out_of_limits, ErrorCode::start_out_of_limits},
      {PlanStatus::start_in_collision, ErrorCode::start_in_collision},
      {PlanStatus::target_in_collision, ErrorCode::target_in_collision},
      {PlanStatus::infeasible, ErrorCode::infeasible},
      {PlanStatus::iteration_limit, ErrorCode::not_converged},
      {PlanStatus::time_limit, ErrorCode::time_limit_exceeded},
      {PlanStatus::numerical_failure, ErrorCode::solver_failed},
  };
  for (const auto& [status, code] : table) {
    EXPECT_EQ(error_code_for(status), code) << to_string(status);
    const ApiError e = error_from_result(failed(status), req);
    EXPECT_EQ(e.code, code) << to_string(status);
    EXPECT_EQ(e.message, "why it failed");
    EXPECT_TRUE(parse_error_body(error_body(e)).has_value()) << error_body(e).dump();
  }
  for (const PlanStatus s : {PlanStatus::optimal, PlanStatus::acceptable, PlanStatus::reached, PlanStatus::step_limit}) {
    EXPECT_FALSE(error_code_for(s).has_value());
  }
}

TEST(ErrorFromResult, BlamesTheJointOrObstacle) {
  const PlanRequest req = seed_request();
  PlanResult r = failed(PlanStatus::start_out_of_limits);
  r.violation = ConstraintViolation{"joint_limit", 0, 2, 0.1};
  ApiError e = error_from_result(r, req);
  EXPECT_EQ(e.field, "/start/2");
  EXPECT_EQ(e.details.at("joint"), 2);
  EXPECT_EQ(e.details.at("value"), req.problem.start_rad[2]);
  EXPECT_EQ(e.details.at("joint_min"), req.problem.arm.joint_min_rad[2]);

  r = failed(PlanStatus::start_in_collision);
  r.violation = ConstraintViolation{"obstacle", 0, 1, 0.05, 6};
  e = error_from_result(r, req);
  EXPECT_EQ(e.field, "/obstacles/1");
  EXPECT_EQ(e.details, (json{{"obstacle", 1}, {"body", "collision_sphere"}, {"sphere", 6}}));
  r.violation->body = -1;
  EXPECT_EQ(error_from_result(r, req).details, (json{{"obstacle", 1}, {"body", "end_effector"}}));

  r = failed(PlanStatus::target_in_collision);
  EXPECT_EQ(error_from_result(r, req).field, "/target");  // no index known
  r.violation = ConstraintViolation{"obstacle", -1, 0, 0.05};
  EXPECT_EQ(error_from_result(r, req).field, "/obstacles/0");
  r.violation = ConstraintViolation{"obstacle", -1, 7, 0.05};  // out of range: never a dangling pointer
  EXPECT_EQ(error_from_result(r, req).field, "/target");
}

// check_request()'s refusals that the parser checks first still name the member (should the two disagree).
TEST(ErrorFromResult, TheSolversRefusalsOfCollisionMembersNameThem) {
  PlanRequest req = seed_request();
  const auto field_of = [&](const std::string& message) {
    PlanResult r = failed(PlanStatus::invalid_problem);
    r.message = message;
    return error_from_result(r, req);
  };
  ApiError e = field_of("the collision constraints would need 5e+06 rows (steps x samples per step x bodies x obstacles), "
                        "more than 400000");
  EXPECT_EQ(e.code, ErrorCode::invalid_request);
  EXPECT_EQ(e.field, "/obstacles");
  EXPECT_EQ(e.details.at("rule"), "clearance_rows");
  EXPECT_EQ(e.message.rfind("/obstacles: ", 0), 0u) << e.message;
  req.problem.collision.substeps = 64;
  EXPECT_EQ(field_of("the collision constraints would need 5e+06 rows").field, "/collision/substeps");
  EXPECT_EQ(field_of("collision model \"arm\" needs the arm's collision spheres").field, "/arm/collision_spheres");
  EXPECT_EQ(field_of("obstacle 1 needs a unit normal").field, "/obstacles/1");
  EXPECT_EQ(field_of("obstacle 7 needs a unit normal").field, "");  // no such obstacle: no dangling pointer
  e = field_of("start must be finite");
  EXPECT_EQ(e.field, "");
  EXPECT_EQ(e.details, (json{{"rule", "problem"}}));
}

TEST(ErrorFromResult, InfeasibleCarriesTheViolation) {
  const PlanRequest req = seed_request();
  PlanResult r = failed(PlanStatus::infeasible);
  r.ipopt_status = "Infeasible_Problem_Detected";
  r.violation = ConstraintViolation{"obstacle", 7, 1, 0.012};
  const json body = error_body(error_from_result(r, req));
  const json& d = body.at("error").at("details");
  EXPECT_EQ(body.at("error").at("code"), "infeasible");
  EXPECT_FALSE(body.at("error").contains("field"));
  EXPECT_EQ(d.at("ipopt_status"), "Infeasible_Problem_Detected");
  EXPECT_EQ(d.at("violation"),
            (json{{"kind", "obstacle"}, {"step", 7}, {"index", 1}, {"amount", 0.012}, {"body", "end_effector"}}));
  EXPECT_FALSE(d.contains("trajectory"));
  r.violation = ConstraintViolation{"obstacle", 7, 1, 0.012, 3};
  EXPECT_EQ(error_from_result(r, req).details.at("violation").at("sphere"), 3);
  r.violation = ConstraintViolation{"joint_limit", 7, 2, 0.012};
  EXPECT_EQ(error_from_result(r, req).details.at("violation"),
            (json{{"kind", "joint_limit"}, {"step", 7}, {"index", 2}, {"amount", 0.012}}));
}

TEST(ErrorFromResult, MpcFailureCarriesTheExecutedTrajectory) {
  const PlanRequest req = seed_request();
  PlanResult r = sample(Method::mpc);
  r.status = PlanStatus::time_limit;
  r.ipopt_status = "Maximum_CpuTime_Exceeded";
  r.failed_step = 2;
  const ApiError e = error_from_result(r, req);
  EXPECT_EQ(e.code, ErrorCode::time_limit_exceeded);
  EXPECT_EQ(e.details.at("failed_step"), 2);
  EXPECT_EQ(e.details.at("time_limit_ms"), req.solver.time_limit_ms);
  const json& t = e.details.at("trajectory");
  EXPECT_EQ(keys(t), (std::set<std::string>{"steps", "controls", "joints", "end_effector", "distance_to_target"}));
  EXPECT_EQ(t.at("steps"), 2);
  EXPECT_EQ(t.at("joints").size(), 3u);
}

TEST(ErrorBody, HasTheDocumentedShape) {
  const ApiError with_field = make_error(ErrorCode::invalid_request, "/dt: must be > 0", "/dt", {{"rule", "exclusiveMinimum"}});
  const json body = error_body(with_field);
  EXPECT_EQ(keys(body), (std::set<std::string>{"error"}));
  EXPECT_EQ(keys(body.at("error")), (std::set<std::string>{"code", "message", "field", "details"}));
  EXPECT_EQ(body.at("error").at("code"), "invalid_request");
  EXPECT_EQ(body.at("error").at("field"), "/dt");

  const json no_field = error_body(make_error(ErrorCode::overloaded, "queue full"));
  EXPECT_EQ(keys(no_field.at("error")), (std::set<std::string>{"code", "message", "details"}));
  EXPECT_EQ(no_field.at("error").at("details"), json::object());

  const std::optional<ApiError> back = parse_error_body(body);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->code, ErrorCode::invalid_request);
  EXPECT_EQ(back->message, with_field.message);
  EXPECT_EQ(back->field, "/dt");
  EXPECT_EQ(back->details, with_field.details);
  EXPECT_FALSE(parse_error_body(json{{"error", {{"code", "no_such_code"}, {"message", ""}, {"details", json::object()}}}}));
  EXPECT_FALSE(parse_error_body(json{{"error", {{"code", "overloaded"}, {"message", ""}}}}));
}

// The service's envelope comes off in api, the one place that knows it: the plan or error inside
// is then read as strictly as without it.
TEST(ServiceEnvelope, PlansAndErrorsUnwrap) {
  const PlanResult original = sample(Method::mpc);
  json body = serialize_plan(original);
  body["request_id"] = "req-7";
  body["timing"]["queue_ms"] = 12.5;
  ServiceEnvelope envelope;
  const Expected<PlanResult> plan = parse_service_plan(dump_json(body), &envelope);
  ASSERT_TRUE(plan.has_value()) << plan.error().message;
  expect_same_result(original, *plan);
  EXPECT_EQ(envelope.request_id, "req-7");
  ASSERT_TRUE(envelope.queue_ms.has_value());
  EXPECT_EQ(*envelope.queue_ms, 12.5);
  // Without an envelope: a file's body, envelope empty.
  ServiceEnvelope none;
  ASSERT_TRUE(parse_service_plan(dump_json(serialize_plan(original)), &none).has_value());
  EXPECT_EQ(none.request_id, "");
  EXPECT_FALSE(none.queue_ms.has_value());
  // An envelope member of the wrong type is not taken off, and the strict reading refuses it.
  body["request_id"] = 7;
  EXPECT_FALSE(parse_service_plan(dump_json(body)).has_value());
  EXPECT_EQ(parse_service_plan("{").error().code, ErrorCode::invalid_json);

  const ApiError refused = make_error(ErrorCode::start_in_collision, "the start touches obstacle 0", "/start", {{"obstacle", 0}});
  const std::optional<ApiError> error = parse_service_error(service_error_text(refused, "req-8"), &envelope);
  ASSERT_TRUE(error.has_value());
  EXPECT_EQ(error->code, ErrorCode::start_in_collision);
  EXPECT_EQ(error->field, "/start");
  EXPECT_EQ(error->details, refused.details);
  EXPECT_EQ(envelope.request_id, "req-8");
  EXPECT_FALSE(parse_service_error(R"({"error": {"code": "overloaded", "message": "", "details": {}}, "extra": 1})"));
  EXPECT_FALSE(parse_service_error("not json"));
}

// One builder of error bodies: a client's own codes get the service's shape.
TEST(ErrorBody, AnyCodeHasTheSameShape) {
  const ApiError e = make_error(ErrorCode::overloaded, "queue full", {}, {{"queue", 4}});
  json with_id = error_body(e);
  with_id["request_id"] = "r";
  EXPECT_EQ(error_body("overloaded", "queue full", "", {{"queue", 4}}, "r"), with_id);
  const json client = error_body("transport_error", "connection refused", "", json::object());
  EXPECT_EQ(keys(client.at("error")), (std::set<std::string>{"code", "message", "details"}));
  EXPECT_EQ(keys(client), (std::set<std::string>{"error"}));
}

}  // namespace
}  // namespace armplan::api::test
