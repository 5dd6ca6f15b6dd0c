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

TEST(Response, DirectHasExactlyTheDocumentedMembers) {
  const json body = serialize_plan(sample(Method::direct));
  EXPECT_EQ(keys(body), (std::set<std::string>{"method", "status", "steps", "dt", "controls", "joints", "end_effector",
                                               "distance_to_target", "final_distance", "min_clearance", "cost",
                                               "solver", "timing"}));
  EXPECT_EQ(keys(body.at("solver")), (std::set<std::string>{"iterations", "status", "starts", "chosen_start",
                                                            "linear_solver", "linear_solver_fallbacks"}));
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
                                               "distance_to_target", "final_distance", "min_clearance", "cost",
                                               "reached", "solver", "timing"}));
  EXPECT_EQ(keys(body.at("solver")),
            (std::set<std::string>{"iterations", "status", "step_iterations", "starts", "chosen_start", "linear_solver",
                                   "linear_solver_fallbacks"}));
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
  r.chosen_start = -1;
  const json body = serialize_plan(r);
  EXPECT_TRUE(body.at("min_clearance").is_null());
  EXPECT_TRUE(body.at("solver").at("chosen_start").is_null());
  const Expected<PlanResult> back = parse_plan_response(body);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_FALSE(back->min_clearance_m.has_value());
  EXPECT_EQ(back->chosen_start, -1);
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
  r.violation = ConstraintViolation{"obstacle", 0, 1, 0.05};
  e = error_from_result(r, req);
  EXPECT_EQ(e.field, "/obstacles/1");
  EXPECT_EQ(e.details.at("obstacle"), 1);

  r = failed(PlanStatus::target_in_collision);
  EXPECT_EQ(error_from_result(r, req).field, "/target");  // no index known
  r.violation = ConstraintViolation{"obstacle", -1, 0, 0.05};
  EXPECT_EQ(error_from_result(r, req).field, "/obstacles/0");
  r.violation = ConstraintViolation{"obstacle", -1, 7, 0.05};  // out of range: never a dangling pointer
  EXPECT_EQ(error_from_result(r, req).field, "/target");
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
  EXPECT_EQ(d.at("violation"), (json{{"kind", "obstacle"}, {"step", 7}, {"index", 1}, {"amount", 0.012}}));
  EXPECT_FALSE(d.contains("trajectory"));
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

}  // namespace
}  // namespace armplan::api::test
