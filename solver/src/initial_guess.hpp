#pragma once
// Initial guesses for the shooting NLP. The problem is not convex: where Ipopt starts decides
// which local optimum it finds, so the multi-start strategy offers it several deliberate starts.

#include <string>
#include <vector>

#include "armplan/solver/problem.hpp"

namespace armplan::detail {

struct InitialGuess {
  std::string name;
  std::vector<double> z;  // stacked [a_0, X_1, ..., a_{N-1}, X_N]
};

// Every control zero and every state the start.
InitialGuess zero_controls_guess(const std::vector<double>& start, int steps);

// Distinct joint configurations within limits whose end effector is at `target_m` (to 1e-9 m),
// nearest to `start` first (max-norm), found by damped least squares from deterministic seeds.
std::vector<JointVector> inverse_kinematics_solutions(const Arm& arm, const Eigen::Vector3d& target_m,
                                                      const std::vector<double>& start, int max_solutions);

// A straight joint path from start towards `goal` at 80% of the velocity limits, then holding.
InitialGuess straight_path_guess(const Arm& arm, const std::vector<double>& start, const JointVector& goal,
                                 double dt_s, int steps, std::string name);

// The guesses of a strategy: zero_controls alone; or for multi_start up to max_starts guesses:
// straight paths to inverse-kinematics solutions of the target (nearest first), then zero
// controls (with max_starts = 1: the nearest path alone, or zero controls if the target has no
// inverse-kinematics solution).
std::vector<InitialGuess> initial_guesses(const Problem& problem, const std::vector<double>& start, int steps,
                                          StartingStrategy strategy, int max_starts);

}  // namespace armplan::detail
