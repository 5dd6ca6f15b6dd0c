#pragma once
// Turning a control sequence into the reported trajectory and figures. Everything a result
// reports is recomputed here from the controls, so it holds by construction, not by trust in
// the solver's internal variables.

#include <vector>

#include "armplan/solver/problem.hpp"
#include "armplan/solver/result.hpp"
#include "clearance_rows.hpp"

namespace armplan::detail {

using Eigen3 = Eigen::Vector3d;

// The terminal state's weights: a diagonal on its position error, and one on its orientation cost
// (with a target orientation). Direct: Q_terminal and orientation_terminal; mpc: both times
// terminal_weight.
struct TerminalWeights {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double orientation = 0.0;
};
TerminalWeights direct_terminal_weights(const Problem& problem);
TerminalWeights mpc_terminal_weights(const Problem& problem, double terminal_weight);

// The orientation cost 3 - tr(R_t' R(q)) of the end-effector frame, 0 without a target orientation.
double orientation_cost_at(const Problem& problem, const std::vector<double>& q);

// Fills steps, controls, joints (simulated by Eq. 4 from the start), end effector, distances,
// final distance, orientation errors, cost and (with `clearances`) the min clearances. The cost
// sums the stage costs of every applied control and adds the terminal state's (zero weights for
// mpc's reported cost).
void fill_trajectory(PlanResult& result, const Problem& problem, const std::vector<std::vector<double>>& controls,
                     const TerminalWeights& terminal, bool clearances = true);

// The min clearance and min self-clearance of result.joints_rad (and where they are), and
// result.substeps: the costly part of fill_trajectory (~1 ms on the seed, exact to 0.1 mm), which
// a multi-start plan computes for its winner only.
void fill_motion_clearances(PlanResult& result, const Problem& problem);

// Stage cost dt * (e'Qe + a'Ra + w_o c_o) of one state and control, c_o its orientation cost.
double stage_cost(const Problem& problem, const Eigen::Vector3d& position, double orientation_cost,
                  const std::vector<double>& control);

// Largest violation of the problem's constraints by a stated trajectory of states X_1..X_N and
// controls (stacked as the NLP's variables), or nullopt if all hold within `tolerance`. Clearance
// is checked as the NLP poses it (`rows`, with the start's clearances): every sample keeps its
// required clearance, which is what makes the motion between samples clear. A non-empty `posed`
// (steps x pairs, as ShootingNlp::configure takes it) limits the clearance check to those rows.
// With acceleration limits, `previous_control` is the velocity before a_0 (zeros: at rest).
std::optional<ConstraintViolation> worst_violation(const Problem& problem, const ClearanceRows& rows,
                                                   const std::vector<double>& start_clearance,
                                                   const std::vector<double>& start,
                                                   const std::vector<double>& previous_control, const double* variables,
                                                   int steps, double tolerance, const std::vector<char>& posed = {});

// Per step k and pair p (index k * pairs + p): the smallest slack (m) of the pair's samples in the
// step, clearance minus required clearance; +infinity for a pair with no sample. Negative: violated.
std::vector<double> pair_slacks(const Problem& problem, const ClearanceRows& rows,
                                const std::vector<double>& start_clearance, const std::vector<double>& start,
                                const double* variables, int steps);

}  // namespace armplan::detail
