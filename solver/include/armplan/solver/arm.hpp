#pragma once
// Arm models: a kinematic chain together with its joint-angle and joint-velocity limits.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "armplan/solver/kinematics.hpp"

namespace armplan {

// A sphere rigidly attached to frame `frame` of the chain: frame i is the product of the chain's
// first i elementary transforms (0 the base, transforms.size() the end-effector frame).
struct CollisionSphere {
  int frame = 0;
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  // in that frame
  double radius_m = 0.0;                               // >= 0
};

struct Arm {
  std::string name;  // preset name or "custom"
  KinematicChain chain;
  std::vector<CollisionSphere> collision_spheres;  // the arm's bodies for CollisionModel::arm
  std::vector<double> joint_min_rad, joint_max_rad;
  std::vector<double> velocity_min_rad_s, velocity_max_rad_s;
  // Optional (empty: none): |a_k - a_{k-1}| <= acceleration_max * dt per joint between consecutive
  // controls, with the arm at rest before the first (MPC: from the control applied last).
  std::vector<double> acceleration_max_rad_s2;
  // Self-collision: spheres on links at least two apart keep apart (adjacent links meet at their
  // joint by design), except on these pairs of links, which overlap by design too (a spherical
  // wrist's housings, say). Link l holds the frames after the chain's l-th joint-driven transform
  // and before the next (link_of_frame); 0 is the base. Entries 0..joint-driven transforms.
  std::vector<std::array<int, 2>> self_collision_ignore;
  int joint_count() const { return chain.joint_count; }
};

// The link frame `frame` belongs to: how many joint-driven transforms its first `frame` hold.
int link_of_frame(const KinematicChain& chain, int frame);
// Number of links beyond the base: the chain's joint-driven transforms.
int moving_link_count(const KinematicChain& chain);

// PUMA 560 reduced to its first three joints, the seed's Eq. 1:
// T(q) = Tz(L1) Rz(q1) Ty(-L2) Ry(-q2) Tz(L3) Tx(L4) Ty(L5) Ry(-q3) Tz(L6).
// q = 0 points the arm straight up.
inline constexpr std::array<double, 6> kPuma560LinkLengthsM = {0.672, 0.2337, 0.4318, 0.0203, 0.0837, 0.4318};
KinematicChain puma560_chain(const std::array<double, 6>& link_lengths_m = kPuma560LinkLengthsM);
// Limits: q1 in [-160, 160] deg, q2, q3 in [-135, 135] deg; velocities +-1 rad/s.
Arm puma560_arm(const std::array<double, 6>& link_lengths_m = kPuma560LinkLengthsM);

// The 6- and 7-joint presets (solver/src/arm_presets.cpp cites each one's parameters and limits):
// the full PUMA 560 (the seed's three joints, then a spherical wrist and the flange), Universal
// Robots' UR5e and Franka Emika's Panda, each with a sphere model of its links. Their end-effector
// frame is the flange.
Arm puma560_6_arm();
Arm ur5e_arm();
Arm panda_arm();

// Names of the presets that arm_preset() knows.
std::vector<std::string> arm_preset_names();
std::optional<Arm> arm_preset(const std::string& name);

// The puma560 preset's sphere model of its links for the given link lengths (see arm.cpp for the
// dimensions and their source): spheres follow the links when the lengths change.
std::vector<CollisionSphere> puma560_collision_spheres(const std::array<double, 6>& link_lengths_m = kPuma560LinkLengthsM);

// Empty when the arm is consistent (chain valid, limit vectors of size n, finite, min <= max,
// velocity_min <= 0 <= velocity_max so that standing still is possible, acceleration_max empty or
// n finite values > 0, collision spheres on
// existing frames with finite centres and radii >= 0, ignored self-collision pairs naming links
// 0..moving_link_count); otherwise what is wrong.
std::string validate_arm(const Arm& arm);

}  // namespace armplan
