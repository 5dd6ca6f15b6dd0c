#include "armplan/solver/arm.hpp"

#include <algorithm>
#include <cmath>

#include "sentence.hpp"

namespace armplan {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double deg(double d) { return d * kPi / 180.0; }

ElementaryTransform translation(Axis axis, double length_m) {
  ElementaryTransform t;
  t.kind = ElementaryTransform::Kind::translation;
  t.axis = axis;
  t.value_m = length_m;
  return t;
}

ElementaryTransform joint_rotation(Axis axis, int joint, double sign) {
  ElementaryTransform t;
  t.kind = ElementaryTransform::Kind::rotation;
  t.axis = axis;
  t.joint = joint;
  t.sign = sign;
  return t;
}

std::string check_limits(const std::vector<double>& lo, const std::vector<double>& hi, size_t n, const char* what) {
  if (lo.size() != n || hi.size() != n) {
    return detail::sentence(what, " limits must have ", n, " entries");
  }
  for (size_t j = 0; j < n; ++j) {
    if (!std::isfinite(lo[j]) || !std::isfinite(hi[j])) {
      return detail::sentence(what, " limit of joint ", j, " is not finite");
    }
    if (lo[j] > hi[j]) {
      return detail::sentence(what, " limits of joint ", j, ": min ", lo[j], " > max ", hi[j]);
    }
  }
  return {};
}

}  // namespace

KinematicChain puma560_chain(const std::array<double, 6>& L) {
  KinematicChain chain;
  chain.joint_count = 3;
  chain.transforms = {translation(Axis::z, L[0]),      joint_rotation(Axis::z, 0, 1.0),
                      translation(Axis::y, -L[1]),     joint_rotation(Axis::y, 1, -1.0),
                      translation(Axis::z, L[2]),      translation(Axis::x, L[3]),
                      translation(Axis::y, L[4]),      joint_rotation(Axis::y, 2, -1.0),
                      translation(Axis::z, L[5])};
  return chain;
}

namespace {

// Spheres along the segment from a to b in one frame, radii interpolated from r_a to r_b, centres
// close enough that neighbours overlap by at least half the smaller radius (so the centreline is
// covered whatever the length).
void spheres_along(std::vector<CollisionSphere>& out, int frame, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                   double r_a, double r_b) {
  const double length = (b - a).norm();
  const int count = std::max(2, static_cast<int>(std::ceil(length / (1.5 * std::min(r_a, r_b)))) + 1);
  for (int i = 0; i < count; ++i) {
    const double t = static_cast<double>(i) / (count - 1);
    out.push_back({frame, a + t * (b - a), r_a + t * (r_b - r_a)});
  }
}

}  // namespace

// The PUMA 560's links as spheres on the frames of puma560_chain (frame 2: after Rz(q1); 4: after
// Ry(-q2); 5: the elbow, before its offsets; 8: after Ry(-q3); 9: the wrist centre). No drawing of
// the arm's cross-sections is published with its kinematic data (Armstrong, Khatib & Burdick 1986;
// Corke's Robotics Toolbox), so the radii are measured off two independent 3D models of the arm, the
// meshes of A. Gil's ARTE (robotics-toolbox-matlab, data/meshes/UNIMATE/puma560/link0-5.stl) and the
// collision meshes of robotics-toolbox-python's puma560_description (whole-inch dimensions, measured
// off an arm); they agree within ~1.5 cm, and each radius is the larger of the two, rounded up:
// - shoulder housing around the shoulder offset (L2): ~0.15 m square, corners at 0.107 m: r 0.11 m;
// - upper arm (L3): a slab 0.10 m thick, +-0.15 m wide at the shoulder narrowing to +-0.08 m at
//   the elbow: r 0.15 -> 0.10 m (the circumscribed section);
// - elbow offsets (L4, L5): the elbow hub, r 0.10 m;
// - forearm (L6): 0.09 m thick, +-0.086 m wide at the elbow narrowing to +-0.045 m: r 0.095 -> 0.065 m,
//   the last sphere being the wrist housing (0.08-0.09 m square around the wrist centre).
// The counterweight behind the shoulder axis and the tool flange are not modelled.
std::vector<CollisionSphere> puma560_collision_spheres(const std::array<double, 6>& L) {
  std::vector<CollisionSphere> s;
  const Eigen::Vector3d o = Eigen::Vector3d::Zero();
  spheres_along(s, 2, o, Eigen::Vector3d(0.0, -L[1], 0.0), 0.11, 0.11);
  spheres_along(s, 4, o, Eigen::Vector3d(0.0, 0.0, L[2]), 0.15, 0.10);
  s.push_back({5, Eigen::Vector3d(0.5 * L[3], 0.5 * L[4], 0.0), 0.10});
  spheres_along(s, 8, o, Eigen::Vector3d(0.0, 0.0, L[5]), 0.095, 0.065);
  return s;
}

Arm puma560_arm(const std::array<double, 6>& link_lengths_m) {
  Arm arm;
  arm.name = "puma560";
  arm.chain = puma560_chain(link_lengths_m);
  arm.collision_spheres = puma560_collision_spheres(link_lengths_m);
  arm.joint_min_rad = {-deg(160), -deg(135), -deg(135)};
  arm.joint_max_rad = {deg(160), deg(135), deg(135)};
  arm.velocity_min_rad_s = {-1.0, -1.0, -1.0};
  arm.velocity_max_rad_s = {1.0, 1.0, 1.0};
  return arm;
}

std::vector<std::string> arm_preset_names() { return {"puma560", "puma560_6", "ur5e", "panda"}; }

std::optional<Arm> arm_preset(const std::string& name) {
  if (name == "puma560") return puma560_arm();
  if (name == "puma560_6") return puma560_6_arm();
  if (name == "ur5e") return ur5e_arm();
  if (name == "panda") return panda_arm();
  return std::nullopt;
}

int link_of_frame(const KinematicChain& chain, int frame) {
  int link = 0;
  for (int i = 0; i < frame && i < static_cast<int>(chain.transforms.size()); ++i)
    link += chain.transforms[static_cast<size_t>(i)].joint >= 0 ? 1 : 0;
  return link;
}

int moving_link_count(const KinematicChain& chain) {
  return link_of_frame(chain, static_cast<int>(chain.transforms.size()));
}

std::string validate_arm(const Arm& arm) {
  if (std::string why = validate_chain(arm.chain); !why.empty()) return why;
  const size_t n = static_cast<size_t>(arm.joint_count());
  if (std::string why = check_limits(arm.joint_min_rad, arm.joint_max_rad, n, "joint"); !why.empty()) return why;
  if (std::string why = check_limits(arm.velocity_min_rad_s, arm.velocity_max_rad_s, n, "velocity"); !why.empty())
    return why;
  if (!arm.acceleration_max_rad_s2.empty()) {
    if (arm.acceleration_max_rad_s2.size() != n) return detail::sentence("acceleration limits must have ", n, " entries");
    for (size_t j = 0; j < n; ++j) {
      if (!std::isfinite(arm.acceleration_max_rad_s2[j]) || !(arm.acceleration_max_rad_s2[j] > 0.0)) {
        return detail::sentence("acceleration limit of joint ", j, " must be finite and > 0");
      }
    }
  }
  const int frames = static_cast<int>(arm.chain.transforms.size());
  for (size_t i = 0; i < arm.collision_spheres.size(); ++i) {
    const CollisionSphere& c = arm.collision_spheres[i];
    if (c.frame < 0 || c.frame > frames) {
      return detail::sentence("collision sphere ", i, " is on frame ", c.frame, "; the chain has frames 0..", frames);
    }
    if (!c.center_m.allFinite() || !std::isfinite(c.radius_m) || c.radius_m < 0.0) {
      return detail::sentence("collision sphere ", i, " needs a finite centre and a radius >= 0");
    }
  }
  const int links = moving_link_count(arm.chain);
  for (size_t i = 0; i < arm.self_collision_ignore.size(); ++i) {
    for (const int link : arm.self_collision_ignore[i]) {
      if (link < 0 || link > links) {
        return detail::sentence("ignored self-collision pair ", i, " names link ", link, "; the chain has links 0..", links);
      }
    }
  }
  for (size_t j = 0; j < n; ++j) {
    // Standing still must be allowed, or no plan could ever stop at the target.
    if (arm.velocity_min_rad_s[j] > 0.0 || arm.velocity_max_rad_s[j] < 0.0) {
      return detail::sentence("velocity limits of joint ", j, " must contain 0");
    }
  }
  return {};
}

}  // namespace armplan
