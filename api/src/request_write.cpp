// PlanRequest -> request body: the inverse of request.cpp's reader, member for member.

#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "arm_json.hpp"
#include "armplan/api/request.hpp"

namespace armplan::api {
namespace {

using nlohmann::json;
using namespace detail;

bool same_transform(const ElementaryTransform& a, const ElementaryTransform& b) {
  return a.kind == b.kind && a.axis == b.axis && a.value_m == b.value_m && a.offset_rad == b.offset_rad &&
         a.joint == b.joint && a.sign == b.sign;
}

bool same_chain(const KinematicChain& a, const KinematicChain& b) {
  if (a.joint_count != b.joint_count || a.transforms.size() != b.transforms.size()) return false;
  for (std::size_t i = 0; i < a.transforms.size(); ++i) {
    if (!same_transform(a.transforms[i], b.transforms[i])) return false;
  }
  return true;
}

// The link lengths L1..L6 when `chain` is puma560_chain(L) for some L (the parser builds exactly that
// from link_lengths), otherwise nullopt. The lengths sit at fixed places of the chain (arm.hpp, Eq. 1);
// rebuilding the chain from them and comparing every member makes the test exact.
std::optional<std::array<double, 6>> puma560_link_lengths(const KinematicChain& chain) {
  const std::vector<ElementaryTransform>& t = chain.transforms;
  if (t.size() != 9) return std::nullopt;
  // Tz(L1) Rz(q1) Ty(-L2) Ry(-q2) Tz(L3) Tx(L4) Ty(L5) Ry(-q3) Tz(L6)
  const std::array<double, 6> lengths = {t[0].value_m, -t[2].value_m, t[4].value_m,
                                         t[5].value_m, t[6].value_m,  t[8].value_m};
  if (!same_chain(chain, puma560_chain(lengths))) return std::nullopt;
  return lengths;
}

json arm_json(const Arm& arm) {
  json out = json::object();
  // The spheres the parser gives the arm written here when collision_spheres is absent: the preset's
  // own (for these link lengths), none for a chain.
  std::optional<std::vector<CollisionSphere>> implied;
  std::vector<std::array<int, 2>> implied_ignore;
  if (const std::optional<Arm> preset = arm_preset(arm.name)) {
    implied_ignore = preset->self_collision_ignore;
    if (arm.name == "puma560") {
      if (const auto lengths = puma560_link_lengths(arm.chain)) {
        out["preset"] = arm.name;
        out["link_lengths"] = *lengths;
        implied = puma560_collision_spheres(*lengths);
      }
    } else if (same_chain(arm.chain, preset->chain)) {
      out["preset"] = arm.name;  // no other preset takes link_lengths
      implied = preset->collision_spheres;
    }
  }
  // A chain, or a URDF arm: written as the chain it resolved to (the URDF itself is not kept).
  if (!implied) {
    implied_ignore.clear();
    out["preset"] = "custom";
    out["chain"] = chain_json(arm.chain);
  }
  // A chain's spheres are always written; a preset's only when they are not its own.
  if (!implied || !same_spheres(arm.collision_spheres, *implied)) {
    out["collision_spheres"] = collision_spheres_json(arm.collision_spheres);
  }
  if (arm.self_collision_ignore != implied_ignore) out["self_collision_ignore"] = arm.self_collision_ignore;
  // Limits are always written: a preset's defaults are then spelled out, a chain requires them anyway.
  out["joint_min"] = arm.joint_min_rad;
  out["joint_max"] = arm.joint_max_rad;
  out["velocity_min"] = arm.velocity_min_rad_s;
  out["velocity_max"] = arm.velocity_max_rad_s;
  if (!arm.acceleration_max_rad_s2.empty()) out["acceleration_max"] = arm.acceleration_max_rad_s2;
  return out;
}

}  // namespace

nlohmann::json serialize_plan_request(const PlanRequest& r) {
  const Problem& p = r.problem;
  json out = json::object();
  out["method"] = armplan::to_string(r.method);
  out["arm"] = arm_json(p.arm);
  out["start"] = p.start_rad;
  out["target"] = vector3(p.target_m);
  if (p.target_orientation) {
    const Eigen::Quaterniond& q = *p.target_orientation;
    out["target_orientation"] = {q.w(), q.x(), q.y(), q.z()};
  }
  json obstacles = json::array();
  for (const Obstacle& o : p.obstacles) obstacles.push_back(obstacle_json(o));
  out["obstacles"] = std::move(obstacles);
  json collision = {{"model", p.collision.model == CollisionModel::arm ? "arm" : "end_effector"},
                    {"continuous", p.collision.continuous},
                    {"self_collision", p.collision.self_collision}};
  if (p.collision.substeps > 0) collision["substeps"] = p.collision.substeps;  // absent = automatic
  out["collision"] = std::move(collision);
  out["dt"] = p.dt_s;
  // Weights::R empty means "all 1"; the parser spells that out as n ones, and so do we.
  const std::vector<double> r_weights =
      p.weights.R.empty() ? std::vector<double>(static_cast<std::size_t>(p.arm.joint_count()), 1.0) : p.weights.R;
  out["weights"] = {{"Q", p.weights.Q},
                    {"R", r_weights},
                    {"Q_terminal", p.weights.Q_terminal},
                    {"orientation", p.weights.orientation},
                    {"orientation_terminal", p.weights.orientation_terminal}};
  out["direct"] = {{"terminal_time", r.direct.terminal_time_s}};
  out["mpc"] = {{"horizon", r.mpc.horizon},
                {"stop_distance", r.mpc.stop_distance_m},
                {"stop_angle", r.mpc.stop_angle_rad},
                {"max_steps", r.mpc.max_steps},
                {"terminal_weight", r.mpc.terminal_weight},
                {"warm_start_duals", r.mpc.warm_start_duals}};
  out["solver"] = {{"tolerance", r.solver.tolerance},
                   {"max_iterations", r.solver.max_iterations},
                   {"time_limit_ms", r.solver.time_limit_ms},
                   {"starting_strategy",
                    r.solver.starting_strategy == StartingStrategy::multi_start ? "multi_start" : "zero_controls"},
                   {"max_starts", r.solver.max_starts},
                   {"obstacle_margin", r.solver.obstacle_margin_m},
                   {"linear_solver", armplan::to_string(r.solver.linear_solver)}};
  return out;
}

}  // namespace armplan::api
