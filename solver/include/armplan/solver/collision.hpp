#pragma once
// Collision geometry: the bodies a problem keeps clear of its obstacles, signed distances, the
// smooth constraint functions the NLP poses, and the bound that makes clearance between sub-steps
// a guarantee.
//
// The guarantee. Let d(t) be the exact signed distance between a body's surface and an obstacle
// while the joints move linearly in time between steps, and samples tau apart along each step.
// - First order: a body's centre moves at most v_b m/s whenever every joint stays within its
//   velocity limits (body_speed_bound), and a signed distance is 1-Lipschitz, so between samples
//   a and b, d(t) >= max(d_a - v_b (t - t_a), d_b - v_b (t_b - t)) >= (d_a + d_b - v_b tau) / 2:
//   samples with d >= m + v_b tau / 2 give d(t) >= m.
// - Second order: with constant joint velocities the centre accelerates at most
//   A_b = w_b (v_b + p_b) (w_b: the sum of the joint speeds that turn it, body_turn_rate_bound; p_b:
//   the sum of the speeds of the prismatic joints that move it, whose axes turn with the rotations
//   before them, the Coriolis term: 0 for a revolute arm), and outside
//   a convex obstacle the distance's Hessian is at most 1/D, D the centre's distance (spheres: from
//   the centre; boxes: from the box; planes: 0). The first-order bound keeps the centre at
//   D >= r_o + r_b - v_b tau / 2 between samples that keep d >= 0, so d'' <= K = A_b + v_b^2 / that.
//   At an interior minimum d' = 0, the nearest sample is within tau / 2, so d_min >= d_sample -
//   K tau^2 / 8: samples with d >= m + K tau^2 / 8 give d(t) >= m.
// The padding is the smaller of the two (sample_padding). Next to the start, whose distance d_0 is
// data, the first sample asks for the smaller of v_b tau + 2 m - d_0 (first order) and
// m + K (tau - t_0)^2 / 2 with t_0 = sqrt(2 (d_0 - m) / K) (second order), when that is more
// (first_sample_clearance). The constraint functions below are <= the exact distance (boxes) or
// equal to it (spheres, planes), so a sample that satisfies its constraint satisfies the bound.
//
// Units: metres, seconds.

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "armplan/solver/problem.hpp"
#include "armplan/solver/result.hpp"

namespace armplan {

// Continuous clearance with substeps = 0 (auto) uses the fewest samples per step that keep every
// (body, obstacle) pair's padding at or below this.
inline constexpr double kAutoSubstepPaddingM = 0.02;
inline constexpr int kMaxSubsteps = 64;
// The padding the automatic choice keeps one pair's samples within: kAutoSubstepPaddingM, or, for
// a pair whose clearance at the start (m) leaves less than twice that beyond the margin, half of
// what it leaves, as far as the problem's samples per step (substeps_for) allow. A row needs
// margin + padding at every sample whatever the motion, so with a padding wider than the start's
// clearance the arm could not stay where it is, and a start a millimetre from a table was
// refused "infeasible" (the padding shrinks as samples get closer: both bounds grow with the spacing).
double automatic_padding_limit(double start_clearance_m, double margin_m);
// Largest number of clearance rows (steps x samples x bodies x obstacles) one NLP may have.
inline constexpr double kMaxClearanceRows = 400000;

// A sphere of the model: for CollisionModel::end_effector the end-effector point (radius 0,
// sphere -1); for CollisionModel::arm the arm's collision spheres (sphere = its index).
struct CollisionBody {
  int frame = 0;
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  // in the frame
  double radius_m = 0.0;
  int sphere = -1;
};

std::vector<CollisionBody> collision_bodies(const Arm& arm, CollisionModel model);

// Exact signed distance (m) from the point to the obstacle's surface, negative inside.
double signed_distance(const Obstacle& obstacle, const Eigen::Vector3d& point_m);

// The value, gradient and Hessian (in the point) of the function the NLP bounds from below for
// one body and obstacle: sphere ||p - c||^2 (bound (r_o + D)^2), plane n'(p - q) (bound D), box a
// log-sum-exp of its six face planes minus log(6)/beta (bound D), where D is the distance the body's
// centre must keep (its radius + margin + padding). The box function is smooth and at most the
// exact distance: it equals the distance to the nearest face plane up to kBoxSmoothingM in front
// of a face, and keeps sqrt(2) (edges) to sqrt(3) (corners) times D from edges and corners, which is
// how conservative it is.
inline constexpr double kBoxSmoothingM = 0.002;  // log(6) / beta
struct ConstraintFunction {
  double value = 0.0;
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
  Eigen::Matrix3d hessian = Eigen::Matrix3d::Zero();
};
ConstraintFunction constraint_function(const Obstacle& obstacle, const Eigen::Vector3d& point_m);
// Lower bound of constraint_function for a required centre distance D (m).
double constraint_lower_bound(const Obstacle& obstacle, double required_m);
// The distance D that constraint_function's value certifies (the inverse of the bound).
double certified_distance(const Obstacle& obstacle, double value);

// Largest speed (m/s) of the body's centre for any configuration and any joint velocities within
// the arm's limits: the sum over the joint rotations that move it of |q_dot|max times an upper
// bound on the centre's distance from that rotation's axis: exact for the nearest one (only
// constant transforms lie between), else the distance from the nearest one's origin plus the
// lengths of the translations between.
double body_speed_bound(const Arm& arm, const CollisionBody& body);

// Sum (rad/s) of the largest speeds of the joint rotations that turn the body.
double body_turn_rate_bound(const Arm& arm, const CollisionBody& body);

// The clearance (m) a sample of `body` against `obstacle` must keep beyond the margin when samples
// are tau_s apart, so that the motion between samples keeps the margin (see the top of this file).
double sample_padding(const Arm& arm, const CollisionBody& body, const Obstacle& obstacle, double tau_s);

// The clearance (m) the first sample after the start must keep, given the start's clearance d0_m.
double first_sample_clearance(const Arm& arm, const CollisionBody& body, const Obstacle& obstacle, double tau_s,
                              double margin_m, double d0_m);

// Samples per step for continuous clearance (settings.substeps, or the automatic choice: the fewest
// that keep every pair's sample_padding <= kAutoSubstepPaddingM).
int substeps_for(const Problem& problem);

// The point every configuration keeps the body within `reach_m` of (the frame before its first
// moving rotation), for pruning pairs that can never come close.
struct BodyReach {
  Eigen::Vector3d anchor_m;
  double reach_m;
};
BodyReach body_reach(const Arm& arm, const CollisionBody& body);

// The clearance of the executed motion of `joints` (steps + 1 states, dt apart, linear in between)
// under the problem's collision setting: at the states 1..K, or along the whole motion (sampled,
// then refined to < 0.1 mm where the minimum may lie). nullopt without obstacles or steps.
struct Clearance {
  double value_m = 0.0;
  ClearanceLocation at;
};
std::optional<Clearance> motion_clearance(const Problem& problem, const std::vector<std::vector<double>>& joints);

// Bounds of one step of the motion, joints linear from q to q + dq (s in [0, 1] along it): the
// body's centre moves at most travel_m per unit s and accelerates at most turn * travel_m (the
// rotations' |dq| up to the body, times travel plus the prismatic joints' |dq|, over travel),
// seen from the frame before transform `from_transform` (0: the base; a self pair's lower
// sphere's frame: the motion relative to it).
struct StepMotionBounds {
  double travel_m = 0.0;
  double turn = 0.0;
};
StepMotionBounds step_motion_bounds(const Arm& arm, const CollisionBody& body, const JointVector& dq,
                                    int from_transform = 0);

// A lower bound (m) of the body's clearance from the obstacle over a part of such a step `length`
// long (in s), whose ends have clearances d_lo_m and d_hi_m: the larger of the first-order bound
// (d_lo + d_hi - travel length) / 2 and, where it holds, the second-order one, the smaller end
// less K length^2 / 8, K = turn travel + travel^2 / D with D a lower bound of the centre's distance
// from a sphere obstacle's centre or (outside it) a box's surface; K = turn travel for a plane.
// Preconditions as body_travel_bound's: prismatic joints within their limits.
double step_clearance_lower_bound(const Obstacle& obstacle, double body_radius_m, const StepMotionBounds& bounds,
                                  double d_lo_m, double d_hi_m, double length);

// Clearance of one configuration: the smallest over bodies and obstacles (for the start check).
std::optional<Clearance> configuration_clearance(const Problem& problem, const std::vector<double>& q);

// Self-collision. The pairs of the arm's collision spheres checked against each other: with
// CollisionSettings::self_collision and CollisionModel::arm, spheres on links at least two apart
// (link_of_frame; links without spheres between two links make them adjacent) whose links are not in
// Arm::self_collision_ignore. The guarantee between samples is the one above seen from a's frame:
// there a is a still sphere obstacle of radius r_a and b a body moved only by the transforms
// between the two frames (joints before a's frame move both rigidly), so b's speed and turn rate
// count those joints alone (self_pair_speed_bound) and both bounds apply unchanged.
struct SelfPair {
  int a = 0, b = 0;  // sphere indices; a's frame <= b's
};
std::vector<SelfPair> self_collision_pairs(const Problem& problem);
double self_pair_speed_bound(const Arm& arm, const CollisionBody& a, const CollisionBody& b);
// How far (m) the body's centre can be from one point of frame `from_transform` (the frame after
// that many of the chain's transforms) at any configuration, where every joint-driven transform
// between is a rotation about an axis through the centre (1e-9 m counts as through: it is kept in
// the spread); infinity where a joint moves it. A self pair whose b is such a point has a constant
// distance: its padding is 2 spreads, not the speed bound's (self_pair_padding, self_pair_closest).
double fixed_point_spread(const Arm& arm, const CollisionBody& body, int from_transform);
// Clearance beyond the margin a sample of the pair keeps, samples tau_s apart (sample_padding's).
double self_pair_padding(const Arm& arm, const CollisionBody& a, const CollisionBody& b, double tau_s);
// The first sample after a start whose pair clearance is d0_m (first_sample_clearance's).
double self_pair_first_sample_clearance(const Arm& arm, const CollisionBody& a, const CollisionBody& b,
                                        double tau_s, double margin_m, double d0_m);
// A lower bound (m) of the pair's clearance at every configuration (b stays within reach of the
// frame before the first joint between them, which is rigid with a), for pruning.
double self_pair_closest(const Arm& arm, const CollisionBody& a, const CollisionBody& b);

struct SelfClearance {
  double value_m = 0.0;
  SelfClearanceLocation at;
};
// The smallest pair clearance of the executed motion, like motion_clearance (at the states 1..K,
// or along the motion when continuous, exact to 0.1 mm: at most kSelfClearanceSlackM above the
// true minimum, which its search may stop short of); nullopt when no pair is checked.
inline constexpr double kSelfClearanceSlackM = 1e-5;
std::optional<SelfClearance> motion_self_clearance(const Problem& problem, const std::vector<std::vector<double>>& joints);
std::optional<SelfClearance> motion_self_clearance(const Problem& problem, const std::vector<std::vector<double>>& joints,
                                                   bool continuous);
std::optional<SelfClearance> configuration_self_clearance(const Problem& problem, const std::vector<double>& q);

}  // namespace armplan
