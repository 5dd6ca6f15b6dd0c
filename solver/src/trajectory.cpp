#include "trajectory.hpp"

#include "armplan/solver/collision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace armplan::detail {
namespace {

JointVector as_joint_vector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

double r_weight(const Problem& problem, size_t j) { return problem.weights.R.empty() ? 1.0 : problem.weights.R[j]; }

}  // namespace

TerminalWeights direct_terminal_weights(const Problem& problem) {
  return {Eigen::Map<const Eigen::Vector3d>(problem.weights.Q_terminal.data()), problem.weights.orientation_terminal};
}

TerminalWeights mpc_terminal_weights(const Problem& problem, double terminal_weight) {
  const TerminalWeights direct = direct_terminal_weights(problem);
  return {terminal_weight * direct.position, terminal_weight * direct.orientation};
}

double orientation_cost_at(const Problem& problem, const std::vector<double>& q) {
  if (!problem.target_orientation) return 0.0;
  ChainPoses poses;
  walk_chain_poses(problem.arm.chain, as_joint_vector(q), poses);
  return orientation_cost(poses, problem.target_orientation->toRotationMatrix(), false).value;
}

double stage_cost(const Problem& problem, const Eigen::Vector3d& position, double orientation_cost,
                  const std::vector<double>& control) {
  const Eigen::Vector3d e = position - problem.target_m;
  double c = problem.weights.orientation * orientation_cost;
  for (int m = 0; m < 3; ++m) c += problem.weights.Q[static_cast<size_t>(m)] * e[m] * e[m];
  for (size_t j = 0; j < control.size(); ++j) c += r_weight(problem, j) * control[j] * control[j];
  return problem.dt_s * c;
}

void fill_trajectory(PlanResult& result, const Problem& problem, const std::vector<std::vector<double>>& controls,
                     const TerminalWeights& terminal, bool clearances) {
  const size_t n = problem.start_rad.size();
  result.steps = static_cast<int>(controls.size());
  result.dt_s = problem.dt_s;
  result.controls_rad_s = controls;
  result.joints_rad.assign(1, problem.start_rad);
  result.joints_rad.reserve(controls.size() + 1);
  for (const std::vector<double>& a : controls) {
    std::vector<double> next = result.joints_rad.back();
    for (size_t j = 0; j < n; ++j) next[j] += problem.dt_s * a[j];
    result.joints_rad.push_back(std::move(next));
  }
  result.end_effector_m.clear();
  result.distance_to_target_m.clear();
  for (size_t k = 0; k < result.joints_rad.size(); ++k) {
    const Eigen::Vector3d p = end_effector_position(problem.arm.chain, as_joint_vector(result.joints_rad[k]));
    result.end_effector_m.push_back(p);
    result.distance_to_target_m.push_back((p - problem.target_m).norm());
  }
  result.final_distance_m = result.distance_to_target_m.back();
  std::vector<double> orientation_costs(result.joints_rad.size(), 0.0);
  result.orientation_error_rad.clear();
  result.final_orientation_error_rad.reset();
  if (problem.target_orientation) {
    const Eigen::Matrix3d target = problem.target_orientation->toRotationMatrix();
    ChainPoses poses;
    for (size_t k = 0; k < result.joints_rad.size(); ++k) {
      walk_chain_poses(problem.arm.chain, as_joint_vector(result.joints_rad[k]), poses);
      orientation_costs[k] = orientation_cost(poses, target, false).value;
      result.orientation_error_rad.push_back(orientation_error_rad(poses, target));
    }
    result.final_orientation_error_rad = result.orientation_error_rad.back();
  }
  result.min_clearance_m.reset();
  result.min_clearance_at.reset();
  result.min_self_clearance_m.reset();
  result.min_self_clearance_at.reset();
  if (clearances) fill_motion_clearances(result, problem);
  double cost = 0.0;
  for (size_t k = 0; k < controls.size(); ++k)
    cost += stage_cost(problem, result.end_effector_m[k], orientation_costs[k], controls[k]);
  const Eigen::Vector3d e = result.end_effector_m.back() - problem.target_m;
  cost += e.dot(terminal.position.cwiseProduct(e)) + terminal.orientation * orientation_costs.back();
  result.cost = cost;
}

void fill_motion_clearances(PlanResult& result, const Problem& problem) {
  result.substeps = substeps_for(problem);
  result.min_clearance_m.reset();
  result.min_clearance_at.reset();
  if (const std::optional<Clearance> c = motion_clearance(problem, result.joints_rad)) {
    result.min_clearance_m = c->value_m;
    result.min_clearance_at = c->at;
  }
  result.min_self_clearance_m.reset();
  result.min_self_clearance_at.reset();
  if (const std::optional<SelfClearance> c = motion_self_clearance(problem, result.joints_rad)) {
    result.min_self_clearance_m = c->value_m;
    result.min_self_clearance_at = c->at;
  }
}

namespace {

// Calls visit(k, p, g, slack) for every clearance sample of the stated trajectory: slack (m) is
// the sample's clearance minus what it must keep (negative: the row is violated).
template <class Visit>
void for_each_clearance_sample(const Problem& problem, const ClearanceRows& rows,
                               const std::vector<double>& start_clearance, const std::vector<double>& start,
                               const double* z, int steps, Visit&& visit) {
  if (rows.pairs.empty()) return;
  const int n = static_cast<int>(start.size());
  ChainPoses poses;
  for (int k = 0; k < steps; ++k) {
    const double* a = z + 2 * n * k;
    const double* x = a + n;
    const double* x_prev = k == 0 ? start.data() : z + 2 * n * (k - 1) + n;
    const Eigen::Map<const Eigen::VectorXd> from(x_prev, n), control(a, n), to(x, n);
    for (int g = 0; g < rows.samples_per_step; ++g) {
      const std::vector<int>& at = rows.pairs_at[static_cast<size_t>(g)];
      if (at.empty()) continue;
      const JointVector q = rows.continuous ? JointVector(from + rows.fraction(g) * problem.dt_s * control) : JointVector(to);
      walk_chain_poses(problem.arm.chain, q, poses);
      for (const int p : at) {
        const ClearancePair& pair = rows.pairs[static_cast<size_t>(p)];
        const CollisionBody& b = rows.bodies[static_cast<size_t>(pair.body)];
        const CollisionBody& other = rows.bodies[static_cast<size_t>(pair.is_self() ? pair.other : pair.body)];
        const double d = pair_clearance(problem, rows, pair, point_position(poses, b.frame, b.center_m),
                                        point_position(poses, other.frame, other.center_m));
        visit(k, p, g, d - required_clearance(problem, rows, p, k, g, start_clearance));
      }
    }
  }
}

}  // namespace

std::optional<ConstraintViolation> worst_violation(const Problem& problem, const ClearanceRows& rows,
                                                   const std::vector<double>& start_clearance,
                                                   const std::vector<double>& start,
                                                   const std::vector<double>& previous_control, const double* z,
                                                   int steps, double tolerance, const std::vector<char>& posed) {
  const int n = static_cast<int>(start.size());
  ConstraintViolation worst;
  worst.amount = tolerance;
  auto consider = [&](const char* kind, int step, int index, double amount, int body = -1) {
    if (amount > worst.amount) worst = {kind, step, index, amount, body};
  };
  const Arm& arm = problem.arm;
  for (int k = 0; k < steps; ++k) {
    const double* a = z + 2 * n * k;
    const double* x = a + n;
    const double* x_prev = k == 0 ? start.data() : z + 2 * n * (k - 1) + n;
    for (int j = 0; j < n; ++j) {
      const size_t uj = static_cast<size_t>(j);
      consider("dynamics", k + 1, j, std::abs(x[j] - x_prev[j] - problem.dt_s * a[j]));
      consider("velocity_limit", k, j, std::max(a[j] - arm.velocity_max_rad_s[uj], arm.velocity_min_rad_s[uj] - a[j]));
      consider("joint_limit", k + 1, j, std::max(x[j] - arm.joint_max_rad[uj], arm.joint_min_rad[uj] - x[j]));
      if (!arm.acceleration_max_rad_s2.empty()) {
        const double before = k > 0 ? z[2 * n * (k - 1) + j] : (previous_control.empty() ? 0.0 : previous_control[uj]);
        consider("acceleration_limit", k, j, std::abs(a[j] - before) - arm.acceleration_max_rad_s2[uj] * problem.dt_s);
      }
    }
  }
  const size_t pairs = rows.pairs.size();
  for_each_clearance_sample(problem, rows, start_clearance, start, z, steps, [&](int k, int p, int, double slack) {
    if (!posed.empty() && !posed[static_cast<size_t>(k) * pairs + static_cast<size_t>(p)]) return;
    const ClearancePair& pair = rows.pairs[static_cast<size_t>(p)];
    const int sphere = rows.bodies[static_cast<size_t>(pair.body)].sphere;
    if (pair.is_self()) {
      consider("self_collision", k + 1, rows.bodies[static_cast<size_t>(pair.other)].sphere, -slack, sphere);
    } else {
      consider("obstacle", k + 1, pair.obstacle, -slack, sphere);
    }
  });
  if (worst.step < 0) return std::nullopt;
  return worst;
}

std::vector<double> pair_slacks(const Problem& problem, const ClearanceRows& rows,
                                const std::vector<double>& start_clearance, const std::vector<double>& start,
                                const double* z, int steps) {
  const size_t pairs = rows.pairs.size();
  std::vector<double> slack(static_cast<size_t>(steps) * pairs, std::numeric_limits<double>::infinity());
  for_each_clearance_sample(problem, rows, start_clearance, start, z, steps, [&](int k, int p, int, double s) {
    double& worst = slack[static_cast<size_t>(k) * pairs + static_cast<size_t>(p)];
    worst = std::min(worst, s);
  });
  return slack;
}

}  // namespace armplan::detail
