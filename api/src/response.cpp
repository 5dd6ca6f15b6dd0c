#include "armplan/api/response.hpp"

#include <array>
#include <cstdio>
#include <string>

#include "armplan/api/limits.hpp"
#include "arm_json.hpp"
#include "json_read.hpp"

namespace armplan::api {
namespace {

using namespace detail;

// Every PlanStatus, to read statuses back by name (to_string is the solver's).
constexpr std::array<PlanStatus, 12> kStatuses = {
    PlanStatus::optimal,          PlanStatus::acceptable,          PlanStatus::reached,
    PlanStatus::step_limit,       PlanStatus::invalid_problem,     PlanStatus::start_out_of_limits,
    PlanStatus::start_in_collision, PlanStatus::target_in_collision, PlanStatus::infeasible,
    PlanStatus::iteration_limit,  PlanStatus::time_limit,          PlanStatus::numerical_failure,
};

json points(const std::vector<Eigen::Vector3d>& ps) {
  json out = json::array();
  for (const auto& p : ps) out.push_back(vector3(p));
  return out;
}

// The executed trajectory; the 200 body carries it at top level, MPC failures in details.trajectory.
void put_trajectory(json& out, const PlanResult& r) {
  out["steps"] = r.steps;
  out["controls"] = r.controls_rad_s;
  out["joints"] = r.joints_rad;
  out["end_effector"] = points(r.end_effector_m);
  out["distance_to_target"] = r.distance_to_target_m;
}

// Which body an obstacle refusal is about: {"body": "end_effector"} or {"body": "collision_sphere", "sphere": i}.
void put_body(json& out, int body) {
  if (body >= 0) {
    out["body"] = "collision_sphere";
    out["sphere"] = body;
  } else {
    out["body"] = "end_effector";
  }
}

std::string status_message(const PlanResult& r, const char* fallback) {
  return r.message.empty() ? std::string(fallback) : r.message;
}

// Readers for parse_plan_response.
std::vector<std::vector<double>> read_matrix(const json& body, const std::string& key, std::size_t rows, std::size_t cols) {
  const std::string p = child(std::string(), key);
  const json& v = required_member(body, "", key);
  require_items(v, p, rows, rows);
  std::vector<std::vector<double>> out;
  out.reserve(rows);
  for (std::size_t i = 0; i < rows; ++i) {
    out.push_back(read_numbers(v[i], child(p, i), cols, closed(-1e308, 1e308)));
  }
  return out;
}

std::vector<double> read_any_numbers(const json& v, const std::string& p, std::size_t size) {
  return read_numbers(v, p, size, closed(-1e308, 1e308));
}

double read_finite(const json& v, const std::string& p) { return read_number(v, p, closed(-1e308, 1e308)); }

PlanStatus read_status(const json& v, const std::string& p) {
  std::vector<std::string> names;
  for (const PlanStatus s : kStatuses) names.emplace_back(armplan::to_string(s));
  return kStatuses[read_enum(v, p, names)];
}

constexpr int kMaxInt = 2147483647;

// The arm planned with, as the plan's `arm`: its geometry in the request's format and its limits.
json resolved_arm_json(const Arm& arm) {
  json out = {{"preset", arm.name},
              {"chain", chain_json(arm.chain)},
              {"joint_min", arm.joint_min_rad},
              {"joint_max", arm.joint_max_rad},
              {"velocity_min", arm.velocity_min_rad_s},
              {"velocity_max", arm.velocity_max_rad_s},
              {"collision_spheres", collision_spheres_json(arm.collision_spheres)},
              {"self_collision_ignore", arm.self_collision_ignore}};
  if (!arm.acceleration_max_rad_s2.empty()) out["acceleration_max"] = arm.acceleration_max_rad_s2;
  return out;
}

const char* model_name(CollisionModel model) { return model == CollisionModel::arm ? "arm" : "end_effector"; }

json clearance_location_json(const ClearanceLocation& at, double dt_s) {
  json out = {{"step", at.step}, {"s", at.s}, {"time", (at.step + at.s) * dt_s}, {"obstacle", at.obstacle}};
  put_body(out, at.body);
  return out;
}

json self_clearance_location_json(const SelfClearanceLocation& at, double dt_s) {
  return {{"step", at.step}, {"s", at.s}, {"time", (at.step + at.s) * dt_s}, {"sphere_a", at.sphere_a}, {"sphere_b", at.sphere_b}};
}

SelfClearanceLocation read_self_clearance_location(const json& v, int steps) {
  const std::string ptr = "/min_self_clearance_at";
  require_object(v, ptr);
  expect_object(v, ptr, {"step", "s", "time", "sphere_a", "sphere_b"});
  SelfClearanceLocation at;
  at.step = read_integer(required_member(v, ptr, "step"), ptr + "/step", 0, std::max(0, steps - 1));
  at.s = read_number(required_member(v, ptr, "s"), ptr + "/s", closed(0.0, 1.0));
  read_finite(required_member(v, ptr, "time"), ptr + "/time");  // (step + s) * dt, not stored
  at.sphere_a = read_integer(required_member(v, ptr, "sphere_a"), ptr + "/sphere_a", 0, kMaxInt);
  at.sphere_b = read_integer(required_member(v, ptr, "sphere_b"), ptr + "/sphere_b", 0, kMaxInt);
  return at;
}

Arm read_resolved_arm(const json& body) {
  const std::string ptr = "/arm";
  const json& v = required_member(body, "", "arm");
  expect_object(v, ptr, {"preset", "chain", "joint_min", "joint_max", "velocity_min", "velocity_max", "acceleration_max",
                         "collision_spheres", "self_collision_ignore"});
  Arm arm;
  arm.name = read_string(required_member(v, ptr, "preset"), "/arm/preset");
  arm.chain = read_chain(required_member(v, ptr, "chain"), "/arm/chain");
  const auto n = static_cast<std::size_t>(arm.chain.joint_count);
  arm.joint_min_rad = read_any_numbers(required_member(v, ptr, "joint_min"), "/arm/joint_min", n);
  arm.joint_max_rad = read_any_numbers(required_member(v, ptr, "joint_max"), "/arm/joint_max", n);
  arm.velocity_min_rad_s = read_any_numbers(required_member(v, ptr, "velocity_min"), "/arm/velocity_min", n);
  arm.velocity_max_rad_s = read_any_numbers(required_member(v, ptr, "velocity_max"), "/arm/velocity_max", n);
  if (const json* a = find_member(v, "acceleration_max")) {
    arm.acceleration_max_rad_s2 = read_any_numbers(*a, "/arm/acceleration_max", n);
  }
  // A preset's own spheres may be more than a request may give: no count bound here.
  const json& spheres = required_member(v, ptr, "collision_spheres");
  require_array(spheres, "/arm/collision_spheres");
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    const std::string p = child(std::string("/arm/collision_spheres"), i);
    const json& item = spheres[i];
    expect_object(item, p, {"frame", "center", "radius"});
    CollisionSphere s;
    s.frame = read_integer(required_member(item, p, "frame"), child(p, "frame"), 0,
                           static_cast<int>(arm.chain.transforms.size()));
    const std::vector<double> c = read_any_numbers(required_member(item, p, "center"), child(p, "center"), 3);
    s.center_m = Eigen::Vector3d(c[0], c[1], c[2]);
    s.radius_m = read_number(required_member(item, p, "radius"), child(p, "radius"), closed(0.0, 1e308));
    arm.collision_spheres.push_back(s);
  }
  const json& ignore = required_member(v, ptr, "self_collision_ignore");
  require_array(ignore, "/arm/self_collision_ignore");
  const int links = moving_link_count(arm.chain);
  for (std::size_t i = 0; i < ignore.size(); ++i) {
    const std::string p = child(std::string("/arm/self_collision_ignore"), i);
    require_items(ignore[i], p, 2, 2);
    arm.self_collision_ignore.push_back(
        {read_integer(ignore[i][0], child(p, 0), 0, links), read_integer(ignore[i][1], child(p, 1), 0, links)});
  }
  return arm;
}

CollisionSettings read_resolved_collision(const json& body, int& substeps) {
  const std::string ptr = "/collision";
  const json& v = required_member(body, "", "collision");
  expect_object(v, ptr, {"model", "continuous", "substeps", "self_collision"});
  CollisionSettings c;
  c.model = read_enum(required_member(v, ptr, "model"), "/collision/model", {"arm", "end_effector"}) == 0
                ? CollisionModel::arm
                : CollisionModel::end_effector;
  c.continuous = read_bool(required_member(v, ptr, "continuous"), "/collision/continuous");
  c.self_collision = read_bool(required_member(v, ptr, "self_collision"), "/collision/self_collision");
  substeps = read_integer(required_member(v, ptr, "substeps"), "/collision/substeps", 0, limits::kMaxSubsteps);
  c.substeps = substeps;
  return c;
}

ClearanceLocation read_clearance_location(const json& v, int steps) {
  const std::string ptr = "/min_clearance_at";
  require_object(v, ptr);
  const bool sphere = read_enum(required_member(v, ptr, "body"), "/min_clearance_at/body",
                                {"end_effector", "collision_sphere"}) == 1;
  if (sphere) {
    require_members(v, ptr, {"step", "s", "time", "body", "sphere", "obstacle"});
  } else {
    require_members(v, ptr, {"step", "s", "time", "body", "obstacle"});
  }
  ClearanceLocation at;
  at.step = read_integer(required_member(v, ptr, "step"), "/min_clearance_at/step", 0, std::max(0, steps - 1));
  at.s = read_number(required_member(v, ptr, "s"), "/min_clearance_at/s", closed(0.0, 1.0));
  read_finite(required_member(v, ptr, "time"), "/min_clearance_at/time");  // (step + s) * dt, not stored
  at.body = sphere ? read_integer(required_member(v, ptr, "sphere"), "/min_clearance_at/sphere", 0, kMaxInt) : -1;
  at.obstacle = read_integer(required_member(v, ptr, "obstacle"), "/min_clearance_at/obstacle", 0, kMaxInt);
  return at;
}

}  // namespace

std::optional<ErrorCode> error_code_for(PlanStatus status) {
  switch (status) {
    case PlanStatus::optimal:
    case PlanStatus::acceptable:
    case PlanStatus::reached:
    case PlanStatus::step_limit: return std::nullopt;
    case PlanStatus::invalid_problem: return ErrorCode::invalid_request;
    case PlanStatus::start_out_of_limits: return ErrorCode::start_out_of_limits;
    case PlanStatus::start_in_collision: return ErrorCode::start_in_collision;
    case PlanStatus::target_in_collision: return ErrorCode::target_in_collision;
    case PlanStatus::infeasible: return ErrorCode::infeasible;
    case PlanStatus::iteration_limit: return ErrorCode::not_converged;
    case PlanStatus::time_limit: return ErrorCode::time_limit_exceeded;
    case PlanStatus::numerical_failure: return ErrorCode::solver_failed;
  }
  return ErrorCode::internal_error;
}

nlohmann::json serialize_plan(const PlanResult& r, const Problem& problem) {
  const bool mpc = r.method == Method::mpc;
  json out = json::object();
  out["method"] = armplan::to_string(r.method);
  out["status"] = armplan::to_string(r.status);
  put_trajectory(out, r);
  out["dt"] = r.dt_s;
  out["final_distance"] = r.final_distance_m;
  if (r.final_orientation_error_rad) {
    out["orientation_error"] = r.orientation_error_rad;
    out["final_orientation_error"] = *r.final_orientation_error_rad;
  }
  out["min_clearance"] = r.min_clearance_m ? json(*r.min_clearance_m) : json(nullptr);
  out["min_clearance_at"] = r.min_clearance_m && r.min_clearance_at ? clearance_location_json(*r.min_clearance_at, r.dt_s)
                                                                     : json(nullptr);
  out["min_self_clearance"] = r.min_self_clearance_m ? json(*r.min_self_clearance_m) : json(nullptr);
  out["min_self_clearance_at"] = r.min_self_clearance_m && r.min_self_clearance_at
                                     ? self_clearance_location_json(*r.min_self_clearance_at, r.dt_s)
                                     : json(nullptr);
  out["arm"] = resolved_arm_json(problem.arm);
  json obstacles = json::array();
  for (const Obstacle& o : problem.obstacles) obstacles.push_back(obstacle_json(o));
  out["obstacles"] = std::move(obstacles);
  out["collision"] = {{"model", model_name(problem.collision.model)},
                      {"continuous", problem.collision.continuous},
                      {"self_collision", problem.collision.self_collision},
                      {"substeps", r.substeps}};
  out["cost"] = r.cost;
  if (mpc) out["reached"] = r.reached;

  json starts = json::array();
  for (const StartReport& s : r.starts) {
    starts.push_back({{"name", s.name},
                      {"status", armplan::to_string(s.status)},
                      {"ipopt_status", s.ipopt_status},
                      {"iterations", s.iterations},
                      // A start that gave no plan has no meaningful cost.
                      {"cost", is_plan(s.status) ? json(s.cost) : json(nullptr)},
                      {"solve_ms", s.solve_ms}});
  }
  json solver = {{"iterations", r.iterations},
                 {"status", r.ipopt_status},
                 {"starts", std::move(starts)},
                 {"chosen_start", r.chosen_start >= 0 ? json(r.chosen_start) : json(nullptr)},
                 {"linear_solver", armplan::to_string(r.linear_solver)},
                 {"linear_solver_fallbacks", r.linear_solver_fallbacks},
                 {"solves", r.solves}};
  if (mpc) solver["step_iterations"] = r.step_iterations;
  out["solver"] = std::move(solver);

  json timing = {{"solve_ms", r.solve_ms}, {"total_ms", r.total_ms}};
  if (mpc) timing["step_solve_ms"] = r.step_solve_ms;
  out["timing"] = std::move(timing);
  return out;
}

Expected<PlanResult> parse_plan_response(const nlohmann::json& body, PlannedSetting* setting) {
  try {
    require_object(body, "");
    PlanResult r;
    r.method = read_enum(required_member(body, "", "method"), "/method", {"direct", "mpc"}) == 0 ? Method::direct
                                                                                                 : Method::mpc;
    const bool mpc = r.method == Method::mpc;
    if (mpc) {
      require_members(body, "", {"method", "status", "steps", "dt", "controls", "joints", "end_effector",
                                 "distance_to_target", "final_distance", "orientation_error", "final_orientation_error",
                                 "min_clearance", "min_clearance_at", "min_self_clearance", "min_self_clearance_at", "arm",
                                 "obstacles", "collision", "cost", "reached", "solver", "timing"});
    } else {
      require_members(body, "", {"method", "status", "steps", "dt", "controls", "joints", "end_effector",
                                 "distance_to_target", "final_distance", "orientation_error", "final_orientation_error",
                                 "min_clearance", "min_clearance_at", "min_self_clearance", "min_self_clearance_at", "arm",
                                 "obstacles", "collision", "cost", "solver", "timing"});
    }
    r.status = read_status(required_member(body, "", "status"), "/status");
    if (!is_plan(r.status)) fail("/status", "enum", "is not the status of a plan");
    r.steps = read_integer(required_member(body, "", "steps"), "/steps", 0, kMaxInt);
    const auto steps = static_cast<std::size_t>(r.steps);
    r.dt_s = read_finite(required_member(body, "", "dt"), "/dt");
    const json& joints = required_member(body, "", "joints");
    require_items(joints, "/joints", steps + 1, steps + 1);
    require_array(joints[0], "/joints/0");
    const std::size_t n = joints[0].size();
    r.controls_rad_s = read_matrix(body, "controls", steps, n);
    r.joints_rad = read_matrix(body, "joints", steps + 1, n);
    for (const auto& p : read_matrix(body, "end_effector", steps + 1, 3)) r.end_effector_m.emplace_back(p[0], p[1], p[2]);
    r.distance_to_target_m = read_any_numbers(required_member(body, "", "distance_to_target"), "/distance_to_target", steps + 1);
    r.final_distance_m = read_finite(required_member(body, "", "final_distance"), "/final_distance");
    // Both or neither (a pose target's).
    const json* orientation = find_member(body, "orientation_error");
    const json* final_orientation = find_member(body, "final_orientation_error");
    if ((orientation == nullptr) != (final_orientation == nullptr)) {
      fail(orientation == nullptr ? "/orientation_error" : "/final_orientation_error", "required",
           "orientation_error and final_orientation_error come together");
    }
    if (orientation != nullptr) {
      r.orientation_error_rad = read_any_numbers(*orientation, "/orientation_error", steps + 1);
      r.final_orientation_error_rad = read_finite(*final_orientation, "/final_orientation_error");
    }
    const json& clearance = required_member(body, "", "min_clearance");
    if (!clearance.is_null()) r.min_clearance_m = read_finite(clearance, "/min_clearance");
    const json& at = required_member(body, "", "min_clearance_at");
    // Null when min_clearance is (the service sets both or neither).
    if (clearance.is_null() && !at.is_null()) {
      fail("/min_clearance_at", "type", "must be null when min_clearance is", {{"expected", "null"}, {"actual", type_name(at)}});
    }
    if (!at.is_null()) r.min_clearance_at = read_clearance_location(at, r.steps);
    const json& self_clearance = required_member(body, "", "min_self_clearance");
    if (!self_clearance.is_null()) r.min_self_clearance_m = read_finite(self_clearance, "/min_self_clearance");
    const json& self_at = required_member(body, "", "min_self_clearance_at");
    if (self_clearance.is_null() != self_at.is_null()) {
      fail("/min_self_clearance_at", "type", "is null exactly when min_self_clearance is");
    }
    if (!self_at.is_null()) r.min_self_clearance_at = read_self_clearance_location(self_at, r.steps);
    const Arm arm = read_resolved_arm(body);
    if (r.min_self_clearance_at) {
      const int spheres = static_cast<int>(arm.collision_spheres.size());
      const SelfClearanceLocation& where = *r.min_self_clearance_at;
      for (const auto& [member, index] : {std::pair<const char*, int>{"sphere_a", where.sphere_a}, {"sphere_b", where.sphere_b}}) {
        if (index >= spheres) {
          fail(std::string("/min_self_clearance_at/") + member, "maximum",
               "names collision sphere " + std::to_string(index) + " of an arm with " + std::to_string(spheres));
        }
      }
      if (where.sphere_a == where.sphere_b) fail("/min_self_clearance_at/sphere_b", "pair", "must differ from sphere_a");
    }
    if (arm.joint_count() != static_cast<int>(n)) {
      fail("/arm/chain", "chain", "has " + std::to_string(arm.joint_count()) + " joints, the trajectory " + std::to_string(n));
    }
    const CollisionSettings collision = read_resolved_collision(body, r.substeps);
    std::vector<Obstacle> obstacles = read_obstacle_list(&required_member(body, "", "obstacles"));
    if (setting != nullptr) {
      setting->arm = arm;
      setting->collision = collision;
      setting->obstacles = std::move(obstacles);
    }
    r.cost = read_finite(required_member(body, "", "cost"), "/cost");
    if (mpc) r.reached = read_bool(required_member(body, "", "reached"), "/reached");

    const json& solver = required_member(body, "", "solver");
    if (mpc) {
      expect_object(solver, "/solver", {"iterations", "status", "step_iterations", "starts", "chosen_start",
                                        "linear_solver", "linear_solver_fallbacks", "solves"});
    } else {
      expect_object(solver, "/solver", {"iterations", "status", "starts", "chosen_start", "linear_solver",
                                        "linear_solver_fallbacks", "solves"});
    }
    r.linear_solver = read_enum(required_member(solver, "/solver", "linear_solver"), "/solver/linear_solver",
                                {"armplan_ldl", "mumps"}) == 0
                          ? LinearSolver::armplan_ldl
                          : LinearSolver::mumps;
    r.linear_solver_fallbacks = read_integer(required_member(solver, "/solver", "linear_solver_fallbacks"),
                                             "/solver/linear_solver_fallbacks", 0, kMaxInt);
    r.iterations = read_integer(required_member(solver, "/solver", "iterations"), "/solver/iterations", 0, kMaxInt);
    r.solves = read_integer(required_member(solver, "/solver", "solves"), "/solver/solves", 0, kMaxInt);
    r.ipopt_status = read_string(required_member(solver, "/solver", "status"), "/solver/status");
    const json& starts = required_member(solver, "/solver", "starts");
    require_array(starts, "/solver/starts");
    for (std::size_t i = 0; i < starts.size(); ++i) {
      const std::string p = child(std::string("/solver/starts"), i);
      const json& s = starts[i];
      expect_object(s, p, {"name", "status", "ipopt_status", "iterations", "cost", "solve_ms"});
      StartReport report;
      report.name = read_string(required_member(s, p, "name"), child(p, "name"));
      report.status = read_status(required_member(s, p, "status"), child(p, "status"));
      report.ipopt_status = read_string(required_member(s, p, "ipopt_status"), child(p, "ipopt_status"));
      report.iterations = read_integer(required_member(s, p, "iterations"), child(p, "iterations"), 0, kMaxInt);
      const json& cost = required_member(s, p, "cost");
      if (!cost.is_null()) report.cost = read_finite(cost, child(p, "cost"));
      report.solve_ms = read_finite(required_member(s, p, "solve_ms"), child(p, "solve_ms"));
      r.starts.push_back(std::move(report));
    }
    const json& chosen = required_member(solver, "/solver", "chosen_start");
    r.chosen_start = chosen.is_null() ? -1
                                      : read_integer(chosen, "/solver/chosen_start", 0,
                                                     static_cast<int>(r.starts.empty() ? 0 : r.starts.size() - 1));
    const json& timing = required_member(body, "", "timing");
    if (mpc) {
      expect_object(timing, "/timing", {"solve_ms", "total_ms", "step_solve_ms"});
      const json& it = required_member(solver, "/solver", "step_iterations");
      require_items(it, "/solver/step_iterations", 0, steps);
      for (std::size_t i = 0; i < it.size(); ++i) {
        r.step_iterations.push_back(read_integer(it[i], child(std::string("/solver/step_iterations"), i), 0, kMaxInt));
      }
      const json& ms = required_member(timing, "/timing", "step_solve_ms");
      require_array(ms, "/timing/step_solve_ms");
      r.step_solve_ms = read_any_numbers(ms, "/timing/step_solve_ms", ms.size());
    } else {
      expect_object(timing, "/timing", {"solve_ms", "total_ms"});
    }
    r.solve_ms = read_finite(required_member(timing, "/timing", "solve_ms"), "/timing/solve_ms");
    r.total_ms = read_finite(required_member(timing, "/timing", "total_ms"), "/timing/total_ms");
    return r;
  } catch (ReadError& e) {
    return std::move(e.error);
  } catch (const std::exception& e) {
    return make_error(ErrorCode::internal_error, std::string("unexpected failure reading a response: ") + e.what());
  }
}

namespace {

// Takes the envelope's members off `body` (an object); a member of the wrong type stays, for the
// strict reading after to refuse.
void take_envelope(json& body, ServiceEnvelope& envelope, bool plan) {
  if (!body.is_object()) return;
  if (const auto id = body.find("request_id"); id != body.end() && id->is_string()) {
    envelope.request_id = id->get<std::string>();
    body.erase(id);
  }
  if (!plan) return;
  if (const auto t = body.find("timing"); t != body.end() && t->is_object()) {
    if (const auto q = t->find("queue_ms"); q != t->end() && q->is_number()) {
      envelope.queue_ms = q->get<double>();
      t->erase(q);
    }
  }
}

}  // namespace

Expected<PlanResult> parse_service_plan(std::string_view text, ServiceEnvelope* envelope, PlannedSetting* setting) {
  json body = json::parse(text.begin(), text.end(), nullptr, false);
  if (body.is_discarded()) return make_error(ErrorCode::invalid_json, "the response is not valid JSON");
  ServiceEnvelope found;
  take_envelope(body, found, true);
  if (envelope) *envelope = std::move(found);
  return parse_plan_response(body, setting);
}

std::optional<ApiError> parse_service_error(std::string_view text, ServiceEnvelope* envelope) {
  json body = json::parse(text.begin(), text.end(), nullptr, false);
  if (body.is_discarded()) return std::nullopt;
  ServiceEnvelope found;
  take_envelope(body, found, false);
  if (envelope) *envelope = std::move(found);
  return parse_error_body(body);
}

Expected<PlanResult> parse_plan_response_text(std::string_view text, PlannedSetting* setting) {
  return parse_service_plan(text, nullptr, setting);
}

ApiError error_from_result(const PlanResult& r, const PlanRequest& request) {
  ApiError e;
  e.code = error_code_for(r.status).value_or(ErrorCode::internal_error);
  const int index = r.violation ? r.violation->index : -1;
  const bool self_collision = r.violation && r.violation->kind == "self_collision";
  const auto obstacle_known =
      !self_collision && index >= 0 && static_cast<std::size_t>(index) < request.problem.obstacles.size();
  switch (r.status) {
    case PlanStatus::invalid_problem:
      e.message = status_message(r, "the problem is inconsistent");
      e.details = {{"rule", "problem"}};
      // The parser checks these before check_request() does; should the two ever disagree, the
      // solver's refusal still names the member (by check_request()'s wording).
      if (r.message.rfind("the collision constraints would need", 0) == 0) {
        e.field = request.problem.collision.substeps > 0 ? "/collision/substeps" : "/obstacles";
        e.details = {{"rule", "clearance_rows"}, {"limit", limits::kMaxClearanceRows}};
      } else if (r.message.rfind("collision model \"arm\" needs", 0) == 0) {
        e.field = "/arm/collision_spheres";
        e.details = {{"rule", "required"}};
      } else if (r.message.rfind("collision substeps", 0) == 0) {
        e.field = "/collision/substeps";
      } else if (int i = -1; std::sscanf(r.message.c_str(), "obstacle %d ", &i) == 1 && i >= 0 &&
                             static_cast<std::size_t>(i) < request.problem.obstacles.size()) {
        e.field = "/obstacles/" + std::to_string(i);
      }
      if (!e.field.empty()) e.message = e.field + ": " + e.message;  // as the parser's messages start
      break;
    case PlanStatus::start_out_of_limits: {
      e.message = status_message(r, "the start is outside the joint limits");
      const Arm& arm = request.problem.arm;
      const auto j = static_cast<std::size_t>(index);
      if (index >= 0 && j < request.problem.start_rad.size() && j < arm.joint_min_rad.size() &&
          j < arm.joint_max_rad.size()) {
        e.field = "/start/" + std::to_string(j);
        e.details = {{"joint", j},
                     {"value", request.problem.start_rad[j]},
                     {"joint_min", arm.joint_min_rad[j]},
                     {"joint_max", arm.joint_max_rad[j]}};
      } else {
        e.field = "/start";
      }
      break;
    }
    case PlanStatus::start_in_collision:
      e.message = status_message(r, "at the start, the arm is inside an obstacle");
      if (obstacle_known) {
        e.field = "/obstacles/" + std::to_string(index);
        e.details = {{"obstacle", index}};
        put_body(e.details, r.violation->body);
      } else if (self_collision) {
        // Two of the arm's own spheres overlap: the start is to blame (or a missing ignored pair).
        const Arm& arm = request.problem.arm;
        const auto link = [&](int sphere) {
          return sphere >= 0 && static_cast<std::size_t>(sphere) < arm.collision_spheres.size()
                     ? link_of_frame(arm.chain, arm.collision_spheres[static_cast<std::size_t>(sphere)].frame)
                     : -1;
        };
        e.field = "/start";
        e.details = {{"rule", "self_collision"},
                     {"sphere_a", r.violation->body},
                     {"sphere_b", index},
                     {"links", {link(r.violation->body), link(index)}},
                     {"overlap", r.violation->amount}};
      } else {
        e.field = "/start";
      }
      break;
    case PlanStatus::target_in_collision:
      e.message = status_message(r, "the target is inside an obstacle and can never be reached");
      if (obstacle_known) {
        e.field = "/obstacles/" + std::to_string(index);
        e.details = {{"obstacle", index}};
      } else {
        e.field = "/target";
      }
      break;
    case PlanStatus::infeasible:
    case PlanStatus::iteration_limit:
    case PlanStatus::time_limit:
    case PlanStatus::numerical_failure: {
      const char* fallback = r.status == PlanStatus::infeasible        ? "the solver found no feasible plan"
                             : r.status == PlanStatus::iteration_limit ? "the solver did not converge within max_iterations"
                             : r.status == PlanStatus::time_limit      ? "the time limit passed before a plan was found"
                                                                       : "the solver failed";
      e.message = status_message(r, fallback);
      e.details = json::object();
      e.details["ipopt_status"] = r.ipopt_status;
      e.details["linear_solver"] = armplan::to_string(r.linear_solver);
      e.details["linear_solver_fallbacks"] = r.linear_solver_fallbacks;
      if (r.violation) {
        json v = {{"kind", r.violation->kind},
                  {"step", r.violation->step},
                  {"index", r.violation->index},
                  {"amount", r.violation->amount}};
        if (r.violation->kind == "obstacle") put_body(v, r.violation->body);
        if (r.violation->kind == "self_collision") v["sphere"] = r.violation->body;  // index: the other sphere
        e.details["violation"] = std::move(v);
      }
      if (r.status == PlanStatus::iteration_limit) e.details["max_iterations"] = request.solver.max_iterations;
      if (r.status == PlanStatus::time_limit) e.details["time_limit_ms"] = request.solver.time_limit_ms;
      if (r.method == Method::mpc) {
        // The steps MPC did execute before the failing one are still a valid (partial) motion.
        if (r.failed_step >= 0) e.details["failed_step"] = r.failed_step;
        json trajectory = json::object();
        put_trajectory(trajectory, r);
        e.details["trajectory"] = std::move(trajectory);
      }
      break;
    }
    default:
      e.code = ErrorCode::internal_error;
      e.message = std::string("a plan (status ") + armplan::to_string(r.status) + ") was reported as a failure";
      break;
  }
  return e;
}

}  // namespace armplan::api
