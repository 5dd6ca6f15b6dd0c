#pragma once
// What a plan returns: an explicit status, the trajectory, its figures (all recomputed from the
// trajectory itself), and solver statistics. No exceptions cross the library boundary.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "armplan/solver/problem.hpp"

namespace armplan {

enum class Method { direct, mpc };

enum class PlanStatus {
  optimal,              // direct: Ipopt converged to tolerance
  acceptable,           // direct: Ipopt stopped at its acceptable level
  reached,              // mpc: ||T(X_k) - P|| < stop_distance (and theta < stop_angle)
  step_limit,           // mpc: max_steps controls applied without reaching (the method, not a fault)
  invalid_problem,      // preconditions broken (see message); nothing was solved
  start_out_of_limits,  // start outside the joint limits
  start_in_collision,   // start's end effector inside an obstacle (violation.index names it)
  target_in_collision,  // target inside an obstacle: it can never be reached
  infeasible,           // Ipopt found no feasible point; violation says where
  iteration_limit,      // Ipopt's max_iterations reached
  time_limit,           // the wall-clock time limit passed
  numerical_failure,    // Ipopt failed otherwise (restoration failure, NaN, internal error ...)
};

const char* to_string(PlanStatus status);
const char* to_string(Method method);
const char* to_string(LinearSolver solver);
// True for the statuses that come with a usable plan.
bool is_plan(PlanStatus status);
// True for the statuses check_request() refuses a request with, before anything is solved.
bool is_refusal(PlanStatus status);

// The most violated constraint of an iterate, for infeasible and failed solves.
struct ConstraintViolation {
  // "dynamics" | "obstacle" | "self_collision" | "joint_limit" | "velocity_limit" | "acceleration_limit"
  std::string kind;
  int step = -1;     // state index k (1..K) for state constraints, control index for velocities
  int index = -1;    // joint index; obstacle index for "obstacle"; the second sphere for "self_collision"
  double amount = 0.0;  // rad, rad/s or m (for clearances: how far the required clearance is missed)
  int body = -1;        // "obstacle", "self_collision": collision sphere index (-1: the end effector)
};

// Where the motion comes closest to an obstacle.
struct ClearanceLocation {
  int step = 0;        // control index k: the motion from joints[k] to joints[k+1]
  double s = 1.0;      // fraction of that step, in [0, 1]
  int body = -1;       // collision sphere index; -1 for the end effector (CollisionModel::end_effector)
  int obstacle = 0;    // obstacle index; the time is (step + s) * dt_s
};

// Where the motion brings two of the arm's spheres (on links at least two apart) closest.
struct SelfClearanceLocation {
  int step = 0;
  double s = 1.0;
  int sphere_a = 0, sphere_b = 0;  // collision sphere indices, sphere_a on the lower link
};

// One initial guess of the multi-start strategy and how its solve ended.
struct StartReport {
  std::string name;  // "zero_controls", "ik_path_0", ...
  PlanStatus status = PlanStatus::numerical_failure;
  std::string ipopt_status;
  int iterations = 0;
  double cost = 0.0;  // meaningful when is_plan(status)
  double solve_ms = 0.0;
};

struct PlanResult {
  Method method = Method::direct;
  PlanStatus status = PlanStatus::numerical_failure;
  std::string message;       // human-readable, for errors and non-optimal outcomes
  std::string ipopt_status;  // Ipopt's own name for the final (or failing) solve

  int steps = 0;  // number of controls
  double dt_s = 0.0;
  std::vector<std::vector<double>> controls_rad_s;  // steps x n
  std::vector<std::vector<double>> joints_rad;      // (steps + 1) x n, joints[0] = start
  std::vector<Eigen::Vector3d> end_effector_m;      // steps + 1
  std::vector<double> distance_to_target_m;         // steps + 1
  double final_distance_m = 0.0;
  // With a target orientation: the angle (rad) between the end-effector frame and it, per state and
  // at the last (both empty / absent without one).
  std::vector<double> orientation_error_rad;  // steps + 1
  std::optional<double> final_orientation_error_rad;
  // The smallest signed distance (m) between a modelled body's surface and an obstacle's, under the
  // problem's collision setting: over X_1..X_K, or along the whole executed motion when
  // continuous (exact to 0.1 mm); none without obstacles or steps.
  std::optional<double> min_clearance_m;
  std::optional<ClearanceLocation> min_clearance_at;
  // Self-collision (CollisionSettings::self_collision with the arm model): the smallest distance
  // (m) between the surfaces of two spheres checked against each other, under the same setting
  // (exact to 0.1 mm along the motion); none when no pair is checked.
  std::optional<double> min_self_clearance_m;
  std::optional<SelfClearanceLocation> min_self_clearance_at;
  int substeps = 0;  // samples per step of the continuous constraints (0: at the steps only)
  // Clearance constraint rows of the (last) NLP solved, after pruning: screened along the motion,
  // one soft-minimum row per posed (step, pair); with every row posed, one per sample.
  int clearance_rows = 0;
  // Sizes of the last NLP solved: variables, constraint rows, and the nonzeros of the lower
  // triangle of Ipopt's KKT matrix (Hessian + Jacobian + the n + m diagonal entries).
  int nlp_variables = 0, nlp_rows = 0, kkt_nonzeros = 0;
  double cost = 0.0;   // direct: Eq. 9 including the terminal term; mpc: executed stage costs
  bool reached = false;  // mpc: final distance < stop_distance (and orientation error < stop_angle)

  int iterations = 0;               // total Ipopt iterations (all starts, all steps)
  std::vector<int> step_iterations;  // mpc: per applied step
  double solve_ms = 0.0;             // time inside Ipopt
  double total_ms = 0.0;             // whole plan including setup and checks
  std::vector<double> step_solve_ms;  // mpc: per applied step

  std::optional<ConstraintViolation> violation;  // infeasible / failed outcomes
  int failed_step = -1;  // mpc: index of the step whose solve failed
  std::vector<StartReport> starts;  // direct (and mpc's first step): every initial guess tried
  int chosen_start = -1;            // index into starts of the plan returned

  // The linear solver Ipopt factorised with: the one requested, or mumps when armplan_ldl's
  // libhsl.so cannot be loaded in this process.
  LinearSolver linear_solver = LinearSolver::mumps;
  // Ipopt solves (starts, MPC steps, retries) repeated with MUMPS because the step computation broke
  // down with armplan_ldl; 0 in the normal case.
  int linear_solver_fallbacks = 0;
  // Ipopt solves in all: one per start and per MPC step, plus the re-solves of screening
  // (SolverSettings::screen_clearance_rows) and of MPC steps retried cold; a repeat with MUMPS is
  // counted in linear_solver_fallbacks, not here.
  int solves = 0;
  // Of those, screened solves stopped early because their iterate broke a row left out, and
  // resumed with it (planner.cpp, kWatchRowsBelowMu). Not part of the answer's JSON.
  int interrupted_solves = 0;
};

}  // namespace armplan
