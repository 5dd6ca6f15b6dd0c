#pragma once
// Forward kinematics of a serial chain of elementary transforms, with analytic first and second
// derivatives. Pure functions: no allocation beyond the fixed-size Eigen objects they return.
//
// Units: metres and radians throughout.

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace armplan {

inline constexpr int kMaxJoints = 7;

enum class Axis { x, y, z };

// One factor of the chain. A translation moves along `axis` by `value_m + sign * q[joint]` (a
// prismatic joint, q in metres) or by `value_m` alone when `joint` is -1; a rotation turns about
// `axis` by `offset_rad + sign * q[joint]` (a revolute joint, q in radians) or by `offset_rad` alone.
// A joint drives transforms of one kind only.
struct ElementaryTransform {
  enum class Kind { translation, rotation };
  Kind kind = Kind::translation;
  Axis axis = Axis::z;
  double value_m = 0.0;     // constant part of a translation; unused for rotations
  double offset_rad = 0.0;  // constant part of a rotation angle
  int joint = -1;           // index into q, or -1 for a constant factor
  double sign = 1.0;        // +1 or -1; multiplies q[joint]
};

struct KinematicChain {
  std::vector<ElementaryTransform> transforms;
  int joint_count = 0;
};

using JointVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxJoints, 1>;
using Jacobian = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kMaxJoints>;
using JointMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxJoints, kMaxJoints>;

// Empty string when `chain` is usable: 1..kMaxJoints joints, every joint drives at least one
// transform and all of one kind (rotations: revolute; translations: prismatic), joint indices in
// range, signs +-1, finite values. Otherwise a sentence naming what is wrong.
std::string validate_chain(const KinematicChain& chain);
// Whether joint j drives translations (a prismatic joint, q in metres). Precondition: a valid chain.
bool is_prismatic(const KinematicChain& chain, int joint);

// End-effector position T(q). Precondition: validate_chain(chain) is empty and q.size() == joint_count.
Eigen::Vector3d end_effector_position(const KinematicChain& chain, const JointVector& q);

// Position, Jacobian dT/dq (3 x n) and, on request, the weighted second derivative.
struct KinematicsWithDerivatives {
  Eigen::Vector3d position;
  Jacobian jacobian;
};
KinematicsWithDerivatives end_effector_derivatives(const KinematicChain& chain, const JointVector& q);

// The n x n matrix sum_m w[m] * d^2 T_m / dq dq' (symmetric). This is the contraction an exact
// Hessian of the Lagrangian needs: for f = g(T(q)), d^2 f = J' g'' J + sum_m g'_m d^2 T_m.
JointMatrix end_effector_hessian_contracted(const KinematicChain& chain, const JointVector& q,
                                            const Eigen::Vector3d& w);

// The three Hessians d^2 T_m / dq dq', m = x, y, z (for tests and tools).
std::array<JointMatrix, 3> end_effector_hessians(const KinematicChain& chain, const JointVector& q);

// ---------------------------------------------------------------------------------------------
// Building chains from rigid transforms and joint axes (URDF joints, DH tables) with elementary
// transforms only, so that every chain stays in the one form the derivatives above (and any
// independent checker of an echoed chain) understand. Each appends to `chain` in its current frame.

// T(v_m): a translation along x, y and z, in that order (zero components leave no transform).
void append_translation(KinematicChain& chain, const Eigen::Vector3d& v_m);
// A constant rotation `r` (orthonormal, det +1) as Rz(yaw) Ry(pitch) Rx(roll), angles of magnitude
// below 1e-14 rad left out.
void append_rotation(KinematicChain& chain, const Eigen::Matrix3d& r);
// A rotation by q[joint] about `axis` (any non-zero vector; its direction is used): about +-x, +-y
// or +-z (within 1e-12) one elementary rotation with sign +-1; otherwise that rotation about z
// between the constant rotation taking z to the axis and its inverse, so that the frame after it is
// the frame before it turned by q about the axis. Precondition: 0 <= joint < kMaxJoints;
// chain.joint_count is raised to joint + 1 when smaller.
void append_joint_rotation(KinematicChain& chain, const Eigen::Vector3d& axis, int joint);
// A translation by q[joint] (metres) along `axis`, built the same way (one signed elementary
// translation along +-x, +-y or +-z, else conjugated by the constant rotation taking z to the axis).
void append_joint_translation(KinematicChain& chain, const Eigen::Vector3d& axis, int joint);

// The pose of frame `frame` (0 the base ... transforms.size()) at q: rotation and origin.
struct FramePose {
  Eigen::Matrix3d rotation;
  Eigen::Vector3d origin_m;
};
FramePose frame_pose(const KinematicChain& chain, const JointVector& q, int frame);

// ---------------------------------------------------------------------------------------------
// Points attached to frames. Frame f is the product of the chain's first f transforms (0 the base,
// transforms.size() the end-effector frame). One walk of the chain at q serves every point.

struct JointAxisPose {
  Eigen::Vector3d axis_world;    // unit axis of a joint-driven rotation or translation
  Eigen::Vector3d origin_world;  // a point on it
  int joint = 0;
  double sign = 1.0;
  bool prismatic = false;        // a translation: moves what follows along the axis, turns nothing
};

struct ChainPoses {
  std::vector<Eigen::Matrix3d> rotation;  // per frame 0..transforms.size()
  std::vector<Eigen::Vector3d> origin;
  std::vector<int> axes_before;           // frame f moves with axes[0 .. axes_before[f])
  std::vector<JointAxisPose> axes;        // in chain order
  int joint_count = 0;
};

// Fills `out` (reusing its storage). Precondition: validate_chain(chain) is empty, q.size() == joint_count.
void walk_chain_poses(const KinematicChain& chain, const JointVector& q, ChainPoses& out);

// World position of `local_m` given in frame `frame`. Precondition: 0 <= frame <= transforms.size().
Eigen::Vector3d point_position(const ChainPoses& poses, int frame, const Eigen::Vector3d& local_m);
// d p / dq (3 x n) of the point of frame `frame` now at `p_world`.
Jacobian point_jacobian(const ChainPoses& poses, int frame, const Eigen::Vector3d& p_world);
// sum_m w[m] d^2 p_m / dq dq' (n x n, symmetric) of that point.
JointMatrix point_hessian_contracted(const ChainPoses& poses, int frame, const Eigen::Vector3d& p_world,
                                     const Eigen::Vector3d& w);

// ---------------------------------------------------------------------------------------------
// Orientation of the end-effector frame (the chain's last frame) against a target rotation R_t.
// The cost c(q) = 3 - tr(R_t' R(q)) = 2 (1 - cos theta), theta the angle of the rotation between
// them: smooth everywhere (no singularity at theta = pi), theta^2 near the target. Derivatives come
// from dR/dphi = [w]x R for a rotation of world axis w, so with M = R R_t': dc/dphi_a = -w_a . v(M),
// v(M) = (M_23 - M_32, M_31 - M_13, M_12 - M_21), and for a before (or equal to) b in the chain
// d2c/dphi_a dphi_b = -(w_a' M w_b - (w_a . w_b) tr M).
struct OrientationCost {
  double value = 0.0;
  JointVector gradient;  // n
  JointMatrix hessian;   // n x n, symmetric; only when asked for
};
// Precondition: `poses` walked at q by walk_chain_poses; target orthonormal.
OrientationCost orientation_cost(const ChainPoses& poses, const Eigen::Matrix3d& target, bool with_hessian);
// theta (rad, in [0, pi]) of the end-effector frame at `poses` against the target.
double orientation_error_rad(const ChainPoses& poses, const Eigen::Matrix3d& target);

}  // namespace armplan
