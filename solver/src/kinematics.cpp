#include "armplan/solver/kinematics.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "sentence.hpp"

namespace armplan {
namespace {

// A joint-driven rotation or translation as seen in the world frame: every derivative of the
// end-effector position is built from these.
struct JointAxis {
  Eigen::Vector3d axis_world;
  Eigen::Vector3d origin_world;
  int joint;
  double sign;
  bool prismatic;
};

// What a joint's transform does to a point p per unit of q (sign aside): a rotation moves it by
// w x (p - o), a translation by w. Both the Jacobian column and, turned by an earlier rotation, the
// second derivatives are made of it.
template <class Axis_>
Eigen::Vector3d lever_of(const Axis_& ax, const Eigen::Vector3d& p) {
  return ax.prismatic ? Eigen::Vector3d(ax.axis_world) : Eigen::Vector3d(ax.axis_world.cross(p - ax.origin_world));
}

struct ChainPose {
  Eigen::Vector3d position;
  std::array<JointAxis, 4 * kMaxJoints> axes;  // a joint may drive several rotations
  int axis_count = 0;
};

constexpr double kHalfPi = 1.5707963267948966;

int axis_index(Axis axis) {
  switch (axis) {
    case Axis::x: return 0;
    case Axis::y: return 1;
    case Axis::z: break;
  }
  return 2;
}

// rotation <- rotation * R_axis(angle). Every elementary rotation is about a coordinate axis, so
// only the two other columns change (a third of a general 3x3 product, and no axis-angle setup).
void rotate_about(Eigen::Matrix3d& rotation, int axis, double angle) {
  // DH chains turn by constant quarter turns (alpha = +-pi/2) several times per walk: those take
  // std::cos / std::sin's own values once, so the result is bit for bit the same.
  static const double kCosQuarter = std::cos(kHalfPi), kSinQuarter = std::sin(kHalfPi);
  double c, s;
  if (angle == kHalfPi) {
    c = kCosQuarter, s = kSinQuarter;
  } else if (angle == -kHalfPi) {
    c = kCosQuarter, s = -kSinQuarter;  // cos is even and sin odd, exactly, in IEEE rounding too
  } else {
    c = std::cos(angle), s = std::sin(angle);
  }
  const int i = (axis + 1) % 3, j = (axis + 2) % 3;  // R_axis maps e_i -> c e_i + s e_j
  const Eigen::Vector3d ci = rotation.col(i), cj = rotation.col(j);
  rotation.col(i) = c * ci + s * cj;
  rotation.col(j) = c * cj - s * ci;
}

ChainPose walk_chain(const KinematicChain& chain, const JointVector& q, bool record_axes) {
  ChainPose pose;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  for (const ElementaryTransform& t : chain.transforms) {
    const int a = axis_index(t.axis);
    const bool translation = t.kind == ElementaryTransform::Kind::translation;
    if (t.joint >= 0 && record_axes && pose.axis_count < static_cast<int>(pose.axes.size())) {
      pose.axes[static_cast<size_t>(pose.axis_count++)] = {rotation.col(a), origin, t.joint, t.sign, translation};
    }
    if (translation) {
      origin += rotation.col(a) * (t.joint >= 0 ? t.value_m + t.sign * q[t.joint] : t.value_m);
      continue;
    }
    rotate_about(rotation, a, t.joint >= 0 ? t.offset_rad + t.sign * q[t.joint] : t.offset_rad);
  }
  pose.position = origin;
  return pose;
}

}  // namespace

std::string validate_chain(const KinematicChain& chain) {
  if (chain.joint_count < 1 || chain.joint_count > kMaxJoints) {
    return detail::sentence("joint count ", chain.joint_count, " is outside 1..", kMaxJoints);
  }
  std::array<int, kMaxJoints> uses{}, translations{};
  int driven = 0;
  for (size_t i = 0; i < chain.transforms.size(); ++i) {
    const ElementaryTransform& t = chain.transforms[i];
    if (!std::isfinite(t.value_m) || !std::isfinite(t.offset_rad)) {
      return detail::sentence("transform ", i, " has a non-finite value");
    }
    if (t.joint < -1 || t.joint >= chain.joint_count) {
      return detail::sentence("transform ", i, " names joint ", t.joint, " of a ", chain.joint_count, "-joint chain");
    }
    if (t.joint >= 0) {
      if (t.sign != 1.0 && t.sign != -1.0) {
        return detail::sentence("transform ", i, " has sign ", t.sign, "; it must be +1 or -1");
      }
      ++uses[static_cast<size_t>(t.joint)];
      translations[static_cast<size_t>(t.joint)] += t.kind == ElementaryTransform::Kind::translation ? 1 : 0;
      ++driven;
    }
  }
  if (driven > 4 * kMaxJoints) return "more than 4 joint-driven transforms per joint on average";
  for (int j = 0; j < chain.joint_count; ++j) {
    const size_t u = static_cast<size_t>(j);
    if (uses[u] == 0) return detail::sentence("joint ", j, " drives no transform");
    // q is an angle or a length, not both.
    if (translations[u] != 0 && translations[u] != uses[u]) {
      return detail::sentence("joint ", j, " drives both rotations and translations");
    }
  }
  return {};
}

bool is_prismatic(const KinematicChain& chain, int joint) {
  for (const ElementaryTransform& t : chain.transforms)
    if (t.joint == joint) return t.kind == ElementaryTransform::Kind::translation;
  return false;
}

Eigen::Vector3d end_effector_position(const KinematicChain& chain, const JointVector& q) {
  return walk_chain(chain, q, false).position;
}

KinematicsWithDerivatives end_effector_derivatives(const KinematicChain& chain, const JointVector& q) {
  const ChainPose pose = walk_chain(chain, q, true);
  KinematicsWithDerivatives out;
  out.position = pose.position;
  out.jacobian = Jacobian::Zero(3, chain.joint_count);
  for (int a = 0; a < pose.axis_count; ++a) {
    const JointAxis& ax = pose.axes[static_cast<size_t>(a)];
    out.jacobian.col(ax.joint) += ax.sign * lever_of(ax, pose.position);
  }
  return out;
}

// For rotations t before u in the chain, d2p / dphi_t dphi_u = w_t x (w_u x (p - o_u)):
// turning t rotates w_u, p and o_u together, and the Jacobi identity folds the two terms into one.
// For a translation u after rotation t, w_t x w_u (t turns the axis); a translation t moves p and
// every later o_u alike, and turns nothing, so its terms vanish.
std::array<JointMatrix, 3> end_effector_hessians(const KinematicChain& chain, const JointVector& q) {
  const ChainPose pose = walk_chain(chain, q, true);
  const int n = chain.joint_count;
  std::array<JointMatrix, 3> h;
  for (auto& m : h) m = JointMatrix::Zero(n, n);
  for (int u = 0; u < pose.axis_count; ++u) {
    const JointAxis& later = pose.axes[static_cast<size_t>(u)];
    const Eigen::Vector3d lever = lever_of(later, pose.position);
    for (int t = 0; t <= u; ++t) {
      const JointAxis& earlier = pose.axes[static_cast<size_t>(t)];
      if (earlier.prismatic) continue;
      const Eigen::Vector3d d2 = earlier.sign * later.sign * earlier.axis_world.cross(lever);
      for (int m = 0; m < 3; ++m) {
        h[static_cast<size_t>(m)](earlier.joint, later.joint) += d2[m];
        if (t != u) h[static_cast<size_t>(m)](later.joint, earlier.joint) += d2[m];
      }
    }
  }
  return h;
}

JointMatrix end_effector_hessian_contracted(const KinematicChain& chain, const JointVector& q,
                                            const Eigen::Vector3d& w) {
  const ChainPose pose = walk_chain(chain, q, true);
  const int n = chain.joint_count;
  JointMatrix h = JointMatrix::Zero(n, n);
  for (int u = 0; u < pose.axis_count; ++u) {
    const JointAxis& later = pose.axes[static_cast<size_t>(u)];
    const Eigen::Vector3d lever = lever_of(later, pose.position);
    for (int t = 0; t <= u; ++t) {
      const JointAxis& earlier = pose.axes[static_cast<size_t>(t)];
      if (earlier.prismatic) continue;
      const double v = earlier.sign * later.sign * w.dot(earlier.axis_world.cross(lever));
      h(earlier.joint, later.joint) += v;
      if (t != u) h(later.joint, earlier.joint) += v;
    }
  }
  return h;
}

void walk_chain_poses(const KinematicChain& chain, const JointVector& q, ChainPoses& out) {
  const size_t frames = chain.transforms.size() + 1;
  out.rotation.resize(frames);
  out.origin.resize(frames);
  out.axes_before.resize(frames);
  out.axes.clear();
  out.joint_count = chain.joint_count;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  out.rotation[0] = rotation;
  out.origin[0] = origin;
  out.axes_before[0] = 0;
  for (size_t i = 0; i < chain.transforms.size(); ++i) {
    const ElementaryTransform& t = chain.transforms[i];
    const int a = axis_index(t.axis);
    const bool translation = t.kind == ElementaryTransform::Kind::translation;
    if (t.joint >= 0) out.axes.push_back({rotation.col(a), origin, t.joint, t.sign, translation});
    if (translation) {
      origin += rotation.col(a) * (t.joint >= 0 ? t.value_m + t.sign * q[t.joint] : t.value_m);
    } else {
      rotate_about(rotation, a, t.joint >= 0 ? t.offset_rad + t.sign * q[t.joint] : t.offset_rad);
    }
    out.rotation[i + 1] = rotation;
    out.origin[i + 1] = origin;
    out.axes_before[i + 1] = static_cast<int>(out.axes.size());
  }
}

Eigen::Vector3d point_position(const ChainPoses& poses, int frame, const Eigen::Vector3d& local_m) {
  const size_t f = static_cast<size_t>(frame);
  return poses.origin[f] + poses.rotation[f] * local_m;
}

Jacobian point_jacobian(const ChainPoses& poses, int frame, const Eigen::Vector3d& p_world) {
  Jacobian jac = Jacobian::Zero(3, poses.joint_count);
  const int count = poses.axes_before[static_cast<size_t>(frame)];
  for (int a = 0; a < count; ++a) {
    const JointAxisPose& ax = poses.axes[static_cast<size_t>(a)];
    jac.col(ax.joint) += ax.sign * lever_of(ax, p_world);
  }
  return jac;
}

// The same identity as end_effector_hessians(), restricted to the axes that move the frame.
JointMatrix point_hessian_contracted(const ChainPoses& poses, int frame, const Eigen::Vector3d& p_world,
                                     const Eigen::Vector3d& w) {
  JointMatrix h = JointMatrix::Zero(poses.joint_count, poses.joint_count);
  const int count = poses.axes_before[static_cast<size_t>(frame)];
  for (int u = 0; u < count; ++u) {
    const JointAxisPose& later = poses.axes[static_cast<size_t>(u)];
    const Eigen::Vector3d lever = lever_of(later, p_world);
    // w . (w_t x lever) = lever . (w x w_t): one cross product per pair less.
    const Eigen::Vector3d w_cross_lever = lever.cross(w);
    for (int t = 0; t <= u; ++t) {
      const JointAxisPose& earlier = poses.axes[static_cast<size_t>(t)];
      if (earlier.prismatic) continue;
      const double v = earlier.sign * later.sign * earlier.axis_world.dot(w_cross_lever);
      h(earlier.joint, later.joint) += v;
      if (t != u) h(later.joint, earlier.joint) += v;
    }
  }
  return h;
}

namespace {

Eigen::Vector3d skew_part(const Eigen::Matrix3d& m) {
  return {m(1, 2) - m(2, 1), m(2, 0) - m(0, 2), m(0, 1) - m(1, 0)};
}

}  // namespace

OrientationCost orientation_cost(const ChainPoses& poses, const Eigen::Matrix3d& target, bool with_hessian) {
  const int n = poses.joint_count;
  const Eigen::Matrix3d m = poses.rotation.back() * target.transpose();
  const double trace = m.trace();
  OrientationCost out;
  out.value = 3.0 - trace;
  out.gradient = JointVector::Zero(n);
  const Eigen::Vector3d v = skew_part(m);
  const int count = poses.axes_before.back();
  for (int a = 0; a < count; ++a) {
    const JointAxisPose& ax = poses.axes[static_cast<size_t>(a)];
    if (ax.prismatic) continue;  // a translation turns nothing
    out.gradient[ax.joint] -= ax.sign * ax.axis_world.dot(v);
  }
  if (!with_hessian) return out;
  out.hessian = JointMatrix::Zero(n, n);
  for (int b = 0; b < count; ++b) {
    const JointAxisPose& later = poses.axes[static_cast<size_t>(b)];
    if (later.prismatic) continue;
    const Eigen::Vector3d m_wb = m * later.axis_world;
    for (int a = 0; a <= b; ++a) {
      const JointAxisPose& earlier = poses.axes[static_cast<size_t>(a)];
      if (earlier.prismatic) continue;
      const double h = -earlier.sign * later.sign *
                       (earlier.axis_world.dot(m_wb) - earlier.axis_world.dot(later.axis_world) * trace);
      out.hessian(earlier.joint, later.joint) += h;
      if (a != b) out.hessian(later.joint, earlier.joint) += h;
    }
  }
  return out;
}

double orientation_error_rad(const ChainPoses& poses, const Eigen::Matrix3d& target) {
  // tr(R_t' R) = 1 + 2 cos theta; atan2 of |v|/2 = sin theta keeps it accurate near 0 and pi.
  const Eigen::Matrix3d m = target.transpose() * poses.rotation.back();
  const double c = 0.5 * (m.trace() - 1.0);
  const double s = 0.5 * skew_part(m).norm();
  return std::atan2(s, c);
}

}  // namespace armplan
