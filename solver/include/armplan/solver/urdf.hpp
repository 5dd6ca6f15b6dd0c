#pragma once
// Arms from URDF: the serial chain from one link to another of a URDF robot (parsed with Debian's
// urdfdom), as a chain of elementary transforms with the robot's joint limits and a sphere model
// of its links' collision geometry.
//
// What is read, and how:
// - Joints on the path base_link -> tip_link: revolute, continuous and prismatic joints become
//   joints of the chain, in that order; fixed joints fold into the transforms; floating and planar
//   joints and mimic joints are refused. A joint's origin (xyz, then the rotation of its
//   quaternion, which is what rpy means: Rz(yaw) Ry(pitch) Rx(roll)) and axis (any direction, not
//   normalised by the parser) go through append_translation / append_rotation /
//   append_joint_rotation (append_joint_translation for a prismatic joint), so the frame after a
//   joint is its child link's frame.
// - Limits: a revolute joint's lower/upper (|bound| <= kMaxUrdfAngleRad, lower <= upper) and its
//   velocity (> 0, else kUrdfDefaultVelocityRadS); a prismatic joint's the same in metres and m/s
//   (|bound| <= kMaxUrdfLengthM); a continuous joint without limits gets
//   +-kContinuousJointRangeRad and kUrdfDefaultVelocityRadS.
// - Collision geometry of every link that moves: the path's links after the first movable joint,
//   and the links fixed to them off the path (through their fixed joints); links fixed to base_link
//   cannot move, so cannot collide along a motion, and are left out. A link hung off the path by a
//   movable joint (a finger) is not planned: it is refused unless `link_spheres` gives spheres for
//   the path link it hangs from (which must then cover it). Spheres as they are; a cylinder of radius r and
//   length L as n = ceil(L / r) spheres of radius sqrt(r^2 + (L / 2n)^2) on its axis (each
//   contains its slice of the cylinder); a box as spheres along its longest side, each the
//   circumscribed sphere of a slice no longer than the box's second side. Both coverings contain
//   the shape (conservative). A mesh is refused unless `link_spheres` gives spheres for its link,
//   which then replace that link's URDF geometry.
// - tool_offset_m: the end-effector point in tip_link's frame (a translation appended last).
//
// Units: metres, radians, seconds.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "armplan/solver/arm.hpp"

namespace armplan {

inline constexpr double kMaxUrdfAngleRad = 100.0;
inline constexpr double kContinuousJointRangeRad = 6.283185307179586;  // +-2 pi
inline constexpr double kUrdfDefaultVelocityRadS = 1.0;
// Bounds of what a URDF may describe: every length (origins, sizes, radii) within this, and at most
// this many collision spheres in all (the request contract's own bounds).
inline constexpr double kMaxUrdfLengthM = 100.0;
inline constexpr int kMaxUrdfCollisionSpheres = 64;

struct LinkSphere {
  std::string link;
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();  // in the link's frame
  double radius_m = 0.0;
};

struct UrdfChainSpec {
  std::string xml;
  std::string base_link, tip_link;
  Eigen::Vector3d tool_offset_m = Eigen::Vector3d::Zero();
  std::vector<LinkSphere> link_spheres;
};

struct UrdfArm {
  std::optional<Arm> arm;  // named "urdf"
  // Without an arm: what is wrong, and where ("xml", "base_link", "tip_link", "tool_offset",
  // "link_spheres", "collision", or the URDF element: joint "name" / link "name"). Lengths beyond
  // kMaxUrdfLengthM, non-positive shape sizes and more than kMaxUrdfCollisionSpheres spheres are refused.
  std::string element;
  std::string message;
  std::vector<std::string> joint_names;  // the chain's joints, in order
  // The chain frame of each link on the path (base_link's is 0).
  std::vector<std::pair<std::string, int>> link_frames;
};

// Thread-safe. Never throws for any input.
UrdfArm arm_from_urdf(const UrdfChainSpec& spec);

}  // namespace armplan
