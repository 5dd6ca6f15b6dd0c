#include "armplan/solver/arm.hpp"

#include <cmath>
#include <sstream>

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
  std::ostringstream why;
  if (lo.size() != n || hi.size() != n) {
    why << what << " limits must have " << n << " entries";
    return why.str();
  }
  for (size_t j = 0; j < n; ++j) {
    if (!std::isfinite(lo[j]) || !std::isfinite(hi[j])) {
      why << what << " limit of joint " << j << " is not finite";
      return why.str();
    }
    if (lo[j] > hi[j]) {
      why << what << " limits of joint " << j << ": min " << lo[j] << " > max " << hi[j];
      return why.str();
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

Arm puma560_arm(const std::array<double, 6>& link_lengths_m) {
  Arm arm;
  arm.name = "puma560";
  arm.chain = puma560_chain(link_lengths_m);
  arm.joint_min_rad = {-deg(160), -deg(135), -deg(135)};
  arm.joint_max_rad = {deg(160), deg(135), deg(135)};
  arm.velocity_min_rad_s = {-1.0, -1.0, -1.0};
  arm.velocity_max_rad_s = {1.0, 1.0, 1.0};
  return arm;
}

std::vector<std::string> arm_preset_names() { return {"puma560"}; }

std::optional<Arm> arm_preset(const std::string& name) {
  if (name == "puma560") return puma560_arm();
  return std::nullopt;
}

std::string validate_arm(const Arm& arm) {
  if (std::string why = validate_chain(arm.chain); !why.empty()) return why;
  const size_t n = static_cast<size_t>(arm.joint_count());
  if (std::string why = check_limits(arm.joint_min_rad, arm.joint_max_rad, n, "joint"); !why.empty()) return why;
  if (std::string why = check_limits(arm.velocity_min_rad_s, arm.velocity_max_rad_s, n, "velocity"); !why.empty())
    return why;
  for (size_t j = 0; j < n; ++j) {
    // Standing still must be allowed, or no plan could ever stop at the target.
    if (arm.velocity_min_rad_s[j] > 0.0 || arm.velocity_max_rad_s[j] < 0.0) {
      std::ostringstream why;
      why << "velocity limits of joint " << j << " must contain 0";
      return why.str();
    }
  }
  return {};
}

}  // namespace armplan
