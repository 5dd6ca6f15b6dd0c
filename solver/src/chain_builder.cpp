#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "armplan/solver/kinematics.hpp"

namespace armplan {
namespace {

constexpr double kNegligibleAngleRad = 1e-14;
constexpr double kAxisTolerance = 1e-12;

ElementaryTransform constant_rotation(Axis axis, double angle_rad) {
  ElementaryTransform t;
  t.kind = ElementaryTransform::Kind::rotation;
  t.axis = axis;
  t.offset_rad = angle_rad;
  return t;
}

void append_constant_rotation(KinematicChain& chain, Axis axis, double angle_rad) {
  if (std::abs(angle_rad) >= kNegligibleAngleRad) chain.transforms.push_back(constant_rotation(axis, angle_rad));
}

}  // namespace

void append_translation(KinematicChain& chain, const Eigen::Vector3d& v_m) {
  const Axis axes[3] = {Axis::x, Axis::y, Axis::z};
  for (int a = 0; a < 3; ++a) {
    if (v_m[a] == 0.0) continue;
    ElementaryTransform t;
    t.kind = ElementaryTransform::Kind::translation;
    t.axis = axes[a];
    t.value_m = v_m[a];
    chain.transforms.push_back(t);
  }
}

void append_rotation(KinematicChain& chain, const Eigen::Matrix3d& r) {
  // r = Rz(yaw) Ry(pitch) Rx(roll): the first column is (cy cp, sy cp, -sp), the last row
  // (-sp, cp sr, cp cr). atan2 keeps every angle accurate near pitch = +-pi/2, where only
  // yaw - roll (or + roll) is defined: there roll = 0 and yaw comes from the second column.
  const double cp = std::hypot(r(0, 0), r(1, 0));
  const double pitch = std::atan2(-r(2, 0), cp);
  double yaw = 0.0, roll = 0.0;
  if (cp > 1e-12) {
    yaw = std::atan2(r(1, 0), r(0, 0));
    // Roll from yaw's own columns (Rz(yaw)' r = Ry(pitch) Rx(roll)): consistent with yaw when
    // cp is small, where atan2(r21, r22) would carry an independent error of ~eps / cp.
    const double cy = std::cos(yaw), sy = std::sin(yaw);
    roll = std::atan2(sy * r(0, 2) - cy * r(1, 2), cy * r(1, 1) - sy * r(0, 1));
  } else {
    yaw = std::atan2(-r(0, 1), r(1, 1));
  }
  append_constant_rotation(chain, Axis::z, yaw);
  append_constant_rotation(chain, Axis::y, pitch);
  append_constant_rotation(chain, Axis::x, roll);
}

namespace {

// A joint's rotation or translation about / along any axis: one signed elementary transform along
// +-x, +-y or +-z, else that transform along z between the constant rotation taking z to the axis
// and its inverse.
void append_joint_transform(KinematicChain& chain, const Eigen::Vector3d& axis, int joint, ElementaryTransform::Kind kind) {
  const Eigen::Vector3d a = axis.normalized();
  chain.joint_count = std::max(chain.joint_count, joint + 1);
  ElementaryTransform t;
  t.kind = kind;
  t.joint = joint;
  const Axis axes[3] = {Axis::x, Axis::y, Axis::z};
  for (int k = 0; k < 3; ++k) {
    for (const double sign : {1.0, -1.0}) {
      if ((a - sign * Eigen::Vector3d::Unit(k)).norm() < kAxisTolerance) {
        t.axis = axes[k];
        t.sign = sign;
        chain.transforms.push_back(t);
        return;
      }
    }
  }
  // Rz(phi) Ry(beta) takes z to a = (sin b cos p, sin b sin p, cos b).
  const double beta = std::atan2(std::hypot(a.x(), a.y()), a.z());
  const double phi = std::atan2(a.y(), a.x());
  append_constant_rotation(chain, Axis::z, phi);
  append_constant_rotation(chain, Axis::y, beta);
  t.axis = Axis::z;
  chain.transforms.push_back(t);
  append_constant_rotation(chain, Axis::y, -beta);
  append_constant_rotation(chain, Axis::z, -phi);
}

}  // namespace

void append_joint_rotation(KinematicChain& chain, const Eigen::Vector3d& axis, int joint) {
  append_joint_transform(chain, axis, joint, ElementaryTransform::Kind::rotation);
}

void append_joint_translation(KinematicChain& chain, const Eigen::Vector3d& axis, int joint) {
  append_joint_transform(chain, axis, joint, ElementaryTransform::Kind::translation);
}

FramePose frame_pose(const KinematicChain& chain, const JointVector& q, int frame) {
  FramePose pose{Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero()};
  const int last = std::clamp(frame, 0, static_cast<int>(chain.transforms.size()));
  for (int i = 0; i < last; ++i) {
    const ElementaryTransform& t = chain.transforms[static_cast<size_t>(i)];
    const int a = t.axis == Axis::x ? 0 : t.axis == Axis::y ? 1 : 2;
    if (t.kind == ElementaryTransform::Kind::translation) {
      pose.origin_m += pose.rotation.col(a) * (t.value_m + (t.joint >= 0 ? t.sign * q[t.joint] : 0.0));
    } else {
      const double angle = t.offset_rad + (t.joint >= 0 ? t.sign * q[t.joint] : 0.0);
      pose.rotation = pose.rotation * Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(a)).toRotationMatrix();
    }
  }
  return pose;
}

}  // namespace armplan
