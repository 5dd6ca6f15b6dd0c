#include <cmath>
#include <sstream>
#include <stdexcept>

#include "armplan/solver/collision.hpp"
#include "armplan/solver/planner.hpp"
#include "armplan/solver/problem.hpp"
#include "armplan/solver/result.hpp"

namespace armplan {

int direct_horizon_steps(double terminal_time_s, double dt_s) {
  // 3 / 0.1 is 29.999...96 in binary floating point; the seed means 30.
  const double ratio = std::floor(terminal_time_s / dt_s + 1e-9);
  // Out of int's range (or NaN) the conversion would be undefined: saturate instead.
  if (!(ratio >= 0.0)) return 0;
  if (ratio >= 1e9) return 1000000000;
  return static_cast<int>(ratio) + 1;
}

const char* to_string(Method method) { return method == Method::direct ? "direct" : "mpc"; }

const char* to_string(LinearSolver solver) { return solver == LinearSolver::armplan_ldl ? "armplan_ldl" : "mumps"; }

const char* to_string(PlanStatus status) {
  switch (status) {
    case PlanStatus::optimal: return "optimal";
    case PlanStatus::acceptable: return "acceptable";
    case PlanStatus::reached: return "reached";
    case PlanStatus::step_limit: return "step_limit";
    case PlanStatus::invalid_problem: return "invalid_problem";
    case PlanStatus::start_out_of_limits: return "start_out_of_limits";
    case PlanStatus::start_in_collision: return "start_in_collision";
    case PlanStatus::target_in_collision: return "target_in_collision";
    case PlanStatus::infeasible: return "infeasible";
    case PlanStatus::iteration_limit: return "iteration_limit";
    case PlanStatus::time_limit: return "time_limit";
    case PlanStatus::numerical_failure: return "numerical_failure";
  }
  return "numerical_failure";
}

bool is_plan(PlanStatus status) {
  return status == PlanStatus::optimal || status == PlanStatus::acceptable || status == PlanStatus::reached ||
         status == PlanStatus::step_limit;
}

bool is_refusal(PlanStatus status) {
  return status == PlanStatus::invalid_problem || status == PlanStatus::start_out_of_limits ||
         status == PlanStatus::start_in_collision || status == PlanStatus::target_in_collision;
}

namespace {

// Every refusal of check_request() is made here, so that is_refusal() holds for each.
PlanResult refusal(const PlanRequest& request, PlanStatus status, std::string message, int index = -1,
                   int body = -1) {
  if (!is_refusal(status)) throw std::logic_error("refusal with a status that is_refusal() does not name");
  PlanResult r;
  r.method = request.method;
  r.status = status;
  r.message = std::move(message);
  r.dt_s = request.problem.dt_s;
  if (index >= 0) {
    ConstraintViolation v;
    v.index = index;
    v.body = body;
    v.kind = status == PlanStatus::start_out_of_limits ? "joint_limit" : "obstacle";
    r.violation = v;
  }
  return r;
}

// Unit quaternions and normals are allowed this much rounding.
constexpr double kUnitTolerance = 1e-6;

std::string obstacle_problem(const Obstacle& o) {
  if (!o.center_m.allFinite()) return "needs a finite centre (point)";
  switch (o.kind) {
    case Obstacle::Kind::sphere:
      if (!(o.radius_m > 0.0) || !std::isfinite(o.radius_m)) return "needs a positive radius";
      break;
    case Obstacle::Kind::box:
      if (!o.size_m.allFinite() || !(o.size_m.minCoeff() > 0.0)) return "needs positive side lengths";
      if (!o.orientation.coeffs().allFinite() || std::abs(o.orientation.norm() - 1.0) > kUnitTolerance)
        return "needs a unit quaternion orientation";
      break;
    case Obstacle::Kind::plane:
      if (!o.normal.allFinite() || std::abs(o.normal.norm() - 1.0) > kUnitTolerance) return "needs a unit normal";
      break;
  }
  return {};
}

bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

bool all_non_negative(const std::vector<double>& v) {
  for (double x : v)
    if (!(x >= 0.0) || !std::isfinite(x)) return false;
  return true;
}

}  // namespace

namespace {

// Steps of the largest NLP a plan solves: the direct horizon K, or MPC's H.
int nlp_steps(const PlanRequest& request) {
  return request.method == Method::direct ? direct_horizon_steps(request.direct.terminal_time_s, request.problem.dt_s)
                                          : request.mpc.horizon;
}

// Clearance rows of an NLP of `steps` steps before screening: steps x samples per step x bodies x obstacles.
// Rows per step of the self pairs that could get them. make_clearance_rows keeps a pair whose
// closest approach is within margin + its padding, with its own sample count m_p (the fewest within
// automatic_padding_limit, at most M; M with fixed substeps) rounded up to a divisor of the grid it
// picks, which has the fewest rows of all grids, grid M among them: so the rows are at most the sum
// of m_p rounded up to divisors of M.
double near_self_rows(const Problem& p, int substeps, double margin_m) {
  const std::vector<CollisionBody> bodies = collision_bodies(p.arm, p.collision.model);
  const bool automatic = p.collision.continuous && p.collision.substeps == 0;
  ChainPoses start;
  const bool have_start = static_cast<int>(p.start_rad.size()) == p.arm.joint_count();
  if (automatic && have_start)
    walk_chain_poses(p.arm.chain,
                     Eigen::Map<const Eigen::VectorXd>(p.start_rad.data(), static_cast<Eigen::Index>(p.start_rad.size())),
                     start);
  double rows = 0.0;
  for (const SelfPair& pair : self_collision_pairs(p)) {
    const CollisionBody& a = bodies[static_cast<size_t>(pair.a)];
    const CollisionBody& b = bodies[static_cast<size_t>(pair.b)];
    int samples = p.collision.continuous ? substeps : 1;
    if (automatic) {
      // The same limit as make_clearance_rows takes from the pair's clearance at the start.
      const double limit =
          have_start ? automatic_padding_limit((point_position(start, a.frame, a.center_m) -
                                                point_position(start, b.frame, b.center_m))
                                                       .norm() -
                                                   a.radius_m - b.radius_m,
                                               margin_m)
                     : kAutoSubstepPaddingM;
      for (samples = 1; samples < substeps; ++samples)
        if (self_pair_padding(p.arm, a, b, p.dt_s / samples) <= limit) break;
    }
    const double padding = p.collision.continuous ? self_pair_padding(p.arm, a, b, p.dt_s / samples) : 0.0;
    if (self_pair_closest(p.arm, a, b) > margin_m + padding + 1e-9) continue;
    while (substeps % samples != 0) ++samples;
    rows += samples;
  }
  return rows;
}

double clearance_rows_of(const Problem& p, int steps, double margin_m) {
  const double bodies = static_cast<double>(collision_bodies(p.arm, p.collision.model).size());
  const int substeps = std::max(1, substeps_for(p));
  return static_cast<double>(steps) *
         (substeps * bodies * static_cast<double>(p.obstacles.size()) + near_self_rows(p, substeps, margin_m));
}

}  // namespace

double clearance_row_bound(const PlanRequest& request) {
  return clearance_rows_of(request.problem, nlp_steps(request), request.solver.obstacle_margin_m);
}

double plan_work(const PlanRequest& request) {
  const Problem& p = request.problem;
  const int steps = nlp_steps(request);
  const double per_nlp =
      2.0 * static_cast<double>(p.arm.joint_count()) * steps + clearance_rows_of(p, steps, request.solver.obstacle_margin_m);
  const double starts =
      request.solver.starting_strategy == StartingStrategy::multi_start ? request.solver.max_starts : 1;
  const double nlps = request.method == Method::direct ? starts : starts + request.mpc.max_steps - 1;
  return nlps * per_nlp;
}

std::optional<PlanResult> check_request(const PlanRequest& request) {
  const Problem& p = request.problem;
  auto invalid = [&](const std::string& why) { return refusal(request, PlanStatus::invalid_problem, why); };
  if (std::string why = validate_arm(p.arm); !why.empty()) return invalid("arm: " + why);
  const size_t n = static_cast<size_t>(p.arm.joint_count());
  if (p.start_rad.size() != n) return invalid("start must have one angle per joint");
  if (!all_finite(p.start_rad)) return invalid("start must be finite");
  if (!p.target_m.allFinite()) return invalid("target must be finite");
  if (!(p.dt_s > 0.0) || !std::isfinite(p.dt_s)) return invalid("dt must be positive");
  const Weights& w = p.weights;
  if (w.Q.size() != 3 || w.Q_terminal.size() != 3) return invalid("Q and Q_terminal must have 3 entries");
  if (!w.R.empty() && w.R.size() != n) return invalid("R must have one entry per joint");
  if (!all_non_negative(w.Q) || !all_non_negative(w.R) || !all_non_negative(w.Q_terminal) ||
      !all_non_negative({w.orientation, w.orientation_terminal}))
    return invalid("weights must be finite and non-negative");
  if (p.target_orientation && (!p.target_orientation->coeffs().allFinite() ||
                               std::abs(p.target_orientation->norm() - 1.0) > kUnitTolerance))
    return invalid("target_orientation must be a unit quaternion");
  for (size_t i = 0; i < p.obstacles.size(); ++i) {
    if (std::string why = obstacle_problem(p.obstacles[i]); !why.empty())
      return invalid("obstacle " + std::to_string(i) + " " + why);
  }
  if (p.collision.model == CollisionModel::arm && p.arm.collision_spheres.empty() && !p.obstacles.empty())
    return invalid("collision model \"arm\" needs the arm's collision spheres");
  if (p.collision.substeps < 0 || p.collision.substeps > kMaxSubsteps)
    return invalid("collision substeps must be in 0.." + std::to_string(kMaxSubsteps));
  const SolverSettings& s = request.solver;
  if (!(s.tolerance > 0.0) || !(s.time_limit_ms > 0.0) || s.max_iterations < 1 || s.max_starts < 1 ||
      !(s.obstacle_margin_m >= 0.0) || !std::isfinite(s.time_limit_ms))
    return invalid("solver settings out of range");
  if (request.method == Method::direct) {
    if (!(request.direct.terminal_time_s > 0.0) || !std::isfinite(request.direct.terminal_time_s) ||
        direct_horizon_steps(request.direct.terminal_time_s, p.dt_s) < 1)
      return invalid("terminal_time must be positive");
  } else {
    const MpcSettings& m = request.mpc;
    if (m.horizon < 1 || m.max_steps < 1 || !(m.stop_distance_m > 0.0) || !(m.terminal_weight >= 0.0) ||
        !std::isfinite(m.terminal_weight) || !(m.stop_angle_rad > 0.0))
      return invalid("mpc settings out of range");
  }

  {
    // Rows of the largest NLP, before pruning: bounded so that memory stays bounded.
    const double rows = clearance_row_bound(request);
    if (rows > kMaxClearanceRows) {
      std::ostringstream why;
      why << "the collision constraints would need " << rows << " rows (steps x samples per step x (bodies x obstacles + sphere pairs that can meet)), more than "
          << kMaxClearanceRows;
      return invalid(why.str());
    }
  }
  for (size_t j = 0; j < n; ++j) {
    if (p.start_rad[j] < p.arm.joint_min_rad[j] || p.start_rad[j] > p.arm.joint_max_rad[j]) {
      std::ostringstream why;
      why << "start angle of joint " << j << " (" << p.start_rad[j] << " rad) is outside ["
          << p.arm.joint_min_rad[j] << ", " << p.arm.joint_max_rad[j] << "]";
      return refusal(request, PlanStatus::start_out_of_limits, why.str(), static_cast<int>(j));
    }
  }
  if (const std::optional<Clearance> c = configuration_clearance(p, p.start_rad); c && c->value_m < 0.0) {
    std::ostringstream why;
    why << "at the start, " << (c->at.body < 0 ? std::string("the end effector") : "collision sphere " + std::to_string(c->at.body))
        << " is " << -c->value_m << " m inside obstacle " << c->at.obstacle;
    return refusal(request, PlanStatus::start_in_collision, why.str(), c->at.obstacle, c->at.body);
  }
  if (const std::optional<SelfClearance> c = configuration_self_clearance(p, p.start_rad); c && c->value_m < 0.0) {
    const int la = link_of_frame(p.arm.chain, p.arm.collision_spheres[static_cast<size_t>(c->at.sphere_a)].frame);
    const int lb = link_of_frame(p.arm.chain, p.arm.collision_spheres[static_cast<size_t>(c->at.sphere_b)].frame);
    std::ostringstream why;
    why << "at the start, collision spheres " << c->at.sphere_a << " (link " << la << ") and " << c->at.sphere_b
        << " (link " << lb << ") overlap by " << -c->value_m
        << " m: the arm is in self-collision (if these links overlap by design, ignore the pair [" << la << ", " << lb
        << "])";
    PlanResult r = refusal(request, PlanStatus::start_in_collision, why.str(), c->at.sphere_b, c->at.sphere_a);
    r.violation->kind = "self_collision";
    r.violation->amount = -c->value_m;
    return r;
  }
  // The tool can only reach the target inside an obstacle when the target point itself is inside
  // (with the margin), or, with the arm model, when a sphere centred on the tool point would be.
  double tool_radius = 0.0;
  if (p.collision.model == CollisionModel::arm) {
    for (const CollisionSphere& c : p.arm.collision_spheres)
      if (c.frame == static_cast<int>(p.arm.chain.transforms.size()) && c.center_m.isZero(0.0))
        tool_radius = std::max(tool_radius, c.radius_m);
  }
  for (size_t i = 0; i < p.obstacles.size(); ++i) {
    const double target_gap = signed_distance(p.obstacles[i], p.target_m) - tool_radius - s.obstacle_margin_m;
    if (target_gap < 0.0) {
      std::ostringstream why;
      why << "the target is inside obstacle " << i << " (by " << -target_gap
          << " m, margin" << (tool_radius > 0.0 ? " and the tool's sphere" : "") << " included): it can never be reached";
      return refusal(request, PlanStatus::target_in_collision, why.str(), static_cast<int>(i));
    }
  }
  return std::nullopt;
}

}  // namespace armplan
