#include "armplan/api/response.hpp"

#include <array>
#include <string>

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

json vector3(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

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

nlohmann::json serialize_plan(const PlanResult& r) {
  const bool mpc = r.method == Method::mpc;
  json out = json::object();
  out["method"] = armplan::to_string(r.method);
  out["status"] = armplan::to_string(r.status);
  put_trajectory(out, r);
  out["dt"] = r.dt_s;
  out["final_distance"] = r.final_distance_m;
  out["min_clearance"] = r.min_clearance_m ? json(*r.min_clearance_m) : json(nullptr);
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
                 {"linear_solver_fallbacks", r.linear_solver_fallbacks}};
  if (mpc) solver["step_iterations"] = r.step_iterations;
  out["solver"] = std::move(solver);

  json timing = {{"solve_ms", r.solve_ms}, {"total_ms", r.total_ms}};
  if (mpc) timing["step_solve_ms"] = r.step_solve_ms;
  out["timing"] = std::move(timing);
  return out;
}

Expected<PlanResult> parse_plan_response(const nlohmann::json& body) {
  try {
    require_object(body, "");
    PlanResult r;
    r.method = read_enum(required_member(body, "", "method"), "/method", {"direct", "mpc"}) == 0 ? Method::direct
                                                                                                 : Method::mpc;
    const bool mpc = r.method == Method::mpc;
    if (mpc) {
      require_members(body, "", {"method", "status", "steps", "dt", "controls", "joints", "end_effector",
                                 "distance_to_target", "final_distance", "min_clearance", "cost", "reached", "solver",
                                 "timing"});
    } else {
      require_members(body, "", {"method", "status", "steps", "dt", "controls", "joints", "end_effector",
                                 "distance_to_target", "final_distance", "min_clearance", "cost", "solver", "timing"});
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
    const json& clearance = required_member(body, "", "min_clearance");
    if (!clearance.is_null()) r.min_clearance_m = read_finite(clearance, "/min_clearance");
    r.cost = read_finite(required_member(body, "", "cost"), "/cost");
    if (mpc) r.reached = read_bool(required_member(body, "", "reached"), "/reached");

    const json& solver = required_member(body, "", "solver");
    if (mpc) {
      expect_object(solver, "/solver", {"iterations", "status", "step_iterations", "starts", "chosen_start",
                                        "linear_solver", "linear_solver_fallbacks"});
    } else {
      expect_object(solver, "/solver", {"iterations", "status", "starts", "chosen_start", "linear_solver",
                                        "linear_solver_fallbacks"});
    }
    r.linear_solver = read_enum(required_member(solver, "/solver", "linear_solver"), "/solver/linear_solver",
                                {"armplan_ldl", "mumps"}) == 0
                          ? LinearSolver::armplan_ldl
                          : LinearSolver::mumps;
    r.linear_solver_fallbacks = read_integer(required_member(solver, "/solver", "linear_solver_fallbacks"),
                                             "/solver/linear_solver_fallbacks", 0, kMaxInt);
    r.iterations = read_integer(required_member(solver, "/solver", "iterations"), "/solver/iterations", 0, kMaxInt);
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

ApiError error_from_result(const PlanResult& r, const PlanRequest& request) {
  ApiError e;
  e.code = error_code_for(r.status).value_or(ErrorCode::internal_error);
  const int index = r.violation ? r.violation->index : -1;
  const auto obstacle_known = index >= 0 && static_cast<std::size_t>(index) < request.problem.obstacles.size();
  switch (r.status) {
    case PlanStatus::invalid_problem:
      e.message = status_message(r, "the problem is inconsistent");
      e.details = {{"rule", "problem"}};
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
      e.message = status_message(r, "the start's end effector is inside an obstacle");
      if (obstacle_known) {
        e.field = "/obstacles/" + std::to_string(index);
        e.details = {{"obstacle", index}};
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
        e.details["violation"] = {{"kind", r.violation->kind},
                                  {"step", r.violation->step},
                                  {"index", r.violation->index},
                                  {"amount", r.violation->amount}};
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
