#pragma once
// The planning problem and the settings of the two methods, as plain structs. Units in names.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <vector>

#include "armplan/solver/arm.hpp"

namespace armplan {

// An obstacle: solid space the modelled bodies keep out of.
// (Sphere members first: {centre, radius} still makes a sphere.)
struct Obstacle {
  enum class Kind { sphere, box, plane };
  // sphere: its centre; box: its centre; plane: a point on the plane.
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  double radius_m = 0.0;                                  // sphere: > 0
  Kind kind = Kind::sphere;
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();       // box: full side lengths, each > 0
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // box: box frame -> world, unit
  // plane: unit normal; the solid is the half-space on the side opposite the normal.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};

// What must stay clear of the obstacles, and when.
enum class CollisionModel {
  arm,           // every collision sphere of the arm (Arm::collision_spheres)
  end_effector,  // the end-effector point (the seed's Eq. 7)
};

struct CollisionSettings {
  CollisionModel model = CollisionModel::arm;
  // true: clearance holds for every t of the executed motion (joints linear in t between steps);
  // false: at the steps X_1..X_K only (the seed's).
  bool continuous = true;
  // Continuous only: samples per step at which the padded constraints are posed, for every
  // (body, obstacle) pair; 0 lets each pair take the fewest that keep its padding
  // <= kAutoSubstepPaddingM (see collision.hpp and solver/src/clearance_rows.hpp).
  int substeps = 0;
  // CollisionModel::arm only: the arm's spheres on links at least two apart keep apart too (the
  // margin included, under the same continuous guarantee), except Arm::self_collision_ignore.
  bool self_collision = true;
};

// Diagonals of the weight matrices of Eqs. 10-12.
struct Weights {
  std::vector<double> Q = {1.0, 1.0, 1.0};           // 3, on the end-effector error of every stage
  std::vector<double> R;                             // n, on the joint velocities (empty = all 1)
  std::vector<double> Q_terminal = {10.0, 10.0, 10.0};  // 3, on the terminal error (direct)
  // With Problem::target_orientation: on the orientation cost 3 - tr(R_t' R(X)) = 2 (1 - cos theta)
  // (kinematics.hpp) of every stage (times dt, as Q) and of the terminal state (direct; MPC with
  // terminal_weight).
  double orientation = 1.0;
  double orientation_terminal = 10.0;
};

struct Problem {
  Arm arm;
  std::vector<double> start_rad;     // n joint angles X_0
  Eigen::Vector3d target_m = Eigen::Vector3d::Zero();
  // A pose target: the end-effector frame's orientation in the base frame (unit). Absent: position only.
  std::optional<Eigen::Quaterniond> target_orientation;
  std::vector<Obstacle> obstacles;   // what the modelled bodies stay out of (collision)
  double dt_s = 0.2;
  Weights weights;
  CollisionSettings collision;
};

enum class StartingStrategy {
  zero_controls,  // every control 0, every state the start (what a CasADi user writes)
  multi_start,    // zero controls plus straight joint paths to inverse-kinematics solutions; best wins
};

// The linear solver of Ipopt's KKT systems. armplan_ldl (the default) is armplan's own LDL' behind
// Ipopt's MA27 interface (solver/kkt, libhsl.so found at run time through the executable's DT_RPATH,
// the system path or LD_LIBRARY_PATH). Where that library cannot be loaded, plans use MUMPS and say
// so (PlanResult::linear_solver); a solve whose step computation breaks down with armplan_ldl is
// repeated with MUMPS (PlanResult::linear_solver_fallbacks).
enum class LinearSolver { mumps, armplan_ldl };

struct SolverSettings {
  double tolerance = 1e-8;        // Ipopt's tol
  int max_iterations = 3000;      // per Ipopt solve
  double time_limit_ms = 10000;   // wall clock for the whole plan (all starts, all MPC steps)
  StartingStrategy starting_strategy = StartingStrategy::multi_start;
  int max_starts = 4;             // multi_start: at most this many initial guesses (>= 1)
  // Every clearance constraint asks for at least this much (m); a small margin absorbs the
  // solver's tolerance so that the reported clearance is never negative. Larger values are a
  // safety margin.
  double obstacle_margin_m = 1e-6;
  LinearSolver linear_solver = LinearSolver::armplan_ldl;
  // Pose only the clearance rows that can bind (solver/src/clearance_rows.hpp, "Screening"); a
  // plan holds every row either way. false poses them all (for measuring what screening buys).
  bool screen_clearance_rows = true;
};

struct DirectSettings {
  double terminal_time_s = 5.0;  // K = floor(T/dt + 1e-9) + 1 controls
};

struct MpcSettings {
  int horizon = 10;                // H predicted controls per step
  double stop_distance_m = 1e-3;   // stop once ||T(X_k) - P|| < stop_distance
  double stop_angle_rad = 1e-2;    // ... and, with a target orientation, its error theta < stop_angle
  int max_steps = 500;             // at most this many applied controls
  // Terminal cost terminal_weight * e_H' Q_terminal e_H on the horizon's last state; 0 is the seed's V = 0.
  double terminal_weight = 0.0;
  bool warm_start_duals = true;    // shift multipliers as well as primal values between steps
};

// K of Eq. 8, robust to 3/0.1 = 29.999... in floating point. Saturates at 1e9 (and gives 0 for
// a negative or NaN ratio), so any input is safe; callers bound K far below that.
int direct_horizon_steps(double terminal_time_s, double dt_s);

}  // namespace armplan
