#include "initial_guess.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace armplan::detail {
namespace {

JointVector clamp_to_limits(const Arm& arm, JointVector q) {
  for (int j = 0; j < q.size(); ++j)
    q[j] = std::clamp(q[j], arm.joint_min_rad[static_cast<size_t>(j)], arm.joint_max_rad[static_cast<size_t>(j)]);
  return q;
}

// Levenberg-Marquardt on the position error, projected onto the joint box after every step.
bool solve_ik(const Arm& arm, const Eigen::Vector3d& target, JointVector& q) {
  double damping = 1e-3;
  const int n = arm.joint_count();
  for (int iter = 0; iter < 100; ++iter) {
    const KinematicsWithDerivatives kin = end_effector_derivatives(arm.chain, q);
    const Eigen::Vector3d err = target - kin.position;
    if (err.norm() < 1e-10) return true;
    const JointMatrix jtj = kin.jacobian.transpose() * kin.jacobian;
    const JointVector step =
        (jtj + damping * JointMatrix::Identity(n, n)).ldlt().solve(kin.jacobian.transpose() * err);
    const JointVector trial = clamp_to_limits(arm, q + step);
    if ((target - end_effector_position(arm.chain, trial)).norm() < err.norm()) {
      q = trial;
      damping = std::max(damping * 0.3, 1e-9);
    } else {
      damping *= 10.0;
      if (damping > 1e6) break;
    }
  }
  return (target - end_effector_position(arm.chain, q)).norm() < 1e-9;
}

// A fixed-seed generator, so that the same request always gets the same guesses.
double unit_random(std::uint64_t& state) {
  state = state * 6364136223846793005ULL + 1442695040888963407ULL;
  return static_cast<double>(state >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace

InitialGuess zero_controls_guess(const std::vector<double>& start, int steps) {
  InitialGuess g{"zero_controls", {}};
  const size_t n = start.size();
  g.z.assign(2 * n * static_cast<size_t>(steps), 0.0);
  for (int k = 0; k < steps; ++k)
    std::copy(start.begin(), start.end(), g.z.begin() + static_cast<std::ptrdiff_t>(2 * n * static_cast<size_t>(k) + n));
  return g;
}

std::vector<JointVector> inverse_kinematics_solutions(const Arm& arm, const Eigen::Vector3d& target_m,
                                                      const std::vector<double>& start, int max_solutions) {
  const int n = arm.joint_count();
  const JointVector q_start = Eigen::Map<const Eigen::VectorXd>(start.data(), n);
  std::vector<JointVector> seeds{q_start};
  std::uint64_t state = 0x5eed2024ULL;
  constexpr int kRandomSeeds = 24;
  for (int s = 0; s < kRandomSeeds; ++s) {
    JointVector q(n);
    for (int j = 0; j < n; ++j) {
      const double lo = arm.joint_min_rad[static_cast<size_t>(j)], hi = arm.joint_max_rad[static_cast<size_t>(j)];
      q[j] = lo + (hi - lo) * unit_random(state);
    }
    seeds.push_back(q);
  }
  std::vector<JointVector> found;
  for (JointVector q : seeds) {
    if (!solve_ik(arm, target_m, q)) continue;
    const bool known = std::any_of(found.begin(), found.end(),
                                   [&](const JointVector& f) { return (f - q).lpNorm<Eigen::Infinity>() < 1e-3; });
    if (!known) found.push_back(q);
  }
  std::stable_sort(found.begin(), found.end(), [&](const JointVector& a, const JointVector& b) {
    return (a - q_start).lpNorm<Eigen::Infinity>() < (b - q_start).lpNorm<Eigen::Infinity>();
  });
  if (static_cast<int>(found.size()) > max_solutions) found.resize(static_cast<size_t>(std::max(0, max_solutions)));
  return found;
}

InitialGuess straight_path_guess(const Arm& arm, const std::vector<double>& start, const JointVector& goal,
                                 double dt_s, int steps, std::string name) {
  const int n = arm.joint_count();
  const JointVector q0 = Eigen::Map<const Eigen::VectorXd>(start.data(), n);
  const JointVector delta = goal - q0;
  // Steps needed to arrive at 80% of the limits: a little room keeps the guess off the bounds.
  double needed = 1.0;
  for (int j = 0; j < n; ++j) {
    const size_t uj = static_cast<size_t>(j);
    const double speed = 0.8 * (delta[j] >= 0 ? arm.velocity_max_rad_s[uj] : -arm.velocity_min_rad_s[uj]);
    if (std::abs(delta[j]) > 0) needed = std::max(needed, speed > 0 ? std::abs(delta[j]) / (speed * dt_s) : 1e9);
  }
  const double arrive = std::ceil(needed);
  InitialGuess g{std::move(name), std::vector<double>(static_cast<size_t>(2 * n * steps), 0.0)};
  JointVector previous = q0;
  for (int k = 0; k < steps; ++k) {
    const JointVector next = q0 + delta * std::min(1.0, (k + 1) / arrive);
    double* a = g.z.data() + 2 * n * k;
    for (int j = 0; j < n; ++j) {
      a[j] = (next[j] - previous[j]) / dt_s;
      a[n + j] = next[j];
    }
    previous = next;
  }
  return g;
}

std::vector<InitialGuess> initial_guesses(const Problem& problem, const std::vector<double>& start, int steps,
                                          StartingStrategy strategy, int max_starts) {
  if (strategy == StartingStrategy::zero_controls) return {zero_controls_guess(start, steps)};
  // Deliberate starts first (nearest inverse-kinematics solution first), so that max_starts = 1
  // means the most promising single start; zero controls close the list as the baseline.
  std::vector<InitialGuess> guesses;
  const std::vector<JointVector> goals =
      inverse_kinematics_solutions(problem.arm, problem.target_m, start, std::max(1, max_starts - 1));
  for (size_t i = 0; i < goals.size(); ++i)
    guesses.push_back(straight_path_guess(problem.arm, start, goals[i], problem.dt_s, steps, "ik_path_" + std::to_string(i)));
  if (static_cast<int>(guesses.size()) < max_starts || guesses.empty()) guesses.push_back(zero_controls_guess(start, steps));
  return guesses;
}

}  // namespace armplan::detail
