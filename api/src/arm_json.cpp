#include "arm_json.hpp"

#include <algorithm>

#include "armplan/api/limits.hpp"
#include "json_read.hpp"

namespace armplan::api::detail {

namespace lim = limits;

json vector3(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

const char* axis_name(Axis axis) {
  switch (axis) {
    case Axis::x: return "x";
    case Axis::y: return "y";
    case Axis::z: return "z";
  }
  return "z";
}

json chain_json(const KinematicChain& chain) {
  json out = json::array();
  for (const ElementaryTransform& t : chain.transforms) {
    if (t.kind == ElementaryTransform::Kind::translation) {
      json r = {{"type", "translation"}, {"axis", axis_name(t.axis)}, {"value", t.value_m}};
      if (t.joint >= 0) r["joint"] = t.joint, r["sign"] = t.sign;  // a prismatic joint
      out.push_back(std::move(r));
    } else {
      json r = {{"type", "rotation"}, {"axis", axis_name(t.axis)}, {"offset", t.offset_rad}};
      if (t.joint >= 0) r["joint"] = t.joint;  // absent = a constant rotation
      r["sign"] = t.sign;
      out.push_back(std::move(r));
    }
  }
  return out;
}

json collision_spheres_json(const std::vector<CollisionSphere>& spheres) {
  json out = json::array();
  for (const CollisionSphere& s : spheres) {
    out.push_back({{"frame", s.frame}, {"center", vector3(s.center_m)}, {"radius", s.radius_m}});
  }
  return out;
}

json obstacle_json(const Obstacle& o) {
  switch (o.kind) {
    case Obstacle::Kind::box: {
      const Eigen::Quaterniond& q = o.orientation;
      return {{"type", "box"}, {"center", vector3(o.center_m)}, {"size", vector3(o.size_m)},
              {"orientation", {q.w(), q.x(), q.y(), q.z()}}};
    }
    case Obstacle::Kind::plane:
      return {{"type", "plane"}, {"point", vector3(o.center_m)}, {"normal", vector3(o.normal)}};
    case Obstacle::Kind::sphere: break;
  }
  return {{"type", "sphere"}, {"center", vector3(o.center_m)}, {"radius", o.radius_m}};
}

KinematicChain read_chain(const json& value, const std::string& ptr) {
  const Range length = closed(-lim::kMaxLengthM, lim::kMaxLengthM);
  const Range angle = closed(-lim::kMaxAngleRad, lim::kMaxAngleRad);
  require_items(value, ptr, 1, lim::kMaxChainTransforms);
  KinematicChain chain;
  chain.transforms.reserve(value.size());
  int max_joint = -1;
  for (std::size_t i = 0; i < value.size(); ++i) {
    const std::string p = child(ptr, i);
    const json& item = value[i];
    require_object(item, p);
    ElementaryTransform t;
    const bool rotation = read_enum(required_member(item, p, "type"), child(p, "type"), {"translation", "rotation"}) == 1;
    // Members depend on the kind (the schema's oneOf): a rotation has an offset, a translation a
    // value; either may be driven by a joint (revolute, prismatic) with a sign.
    if (rotation) {
      require_members(item, p, {"type", "axis", "offset", "joint", "sign"});
    } else {
      require_members(item, p, {"type", "axis", "value", "joint", "sign"});
    }
    t.kind = rotation ? ElementaryTransform::Kind::rotation : ElementaryTransform::Kind::translation;
    t.axis = static_cast<Axis>(read_enum(required_member(item, p, "axis"), child(p, "axis"), {"x", "y", "z"}));
    if (!rotation) {
      t.value_m = read_number(required_member(item, p, "value"), child(p, "value"), length);
    } else if (const json* v = find_member(item, "offset")) {
      t.offset_rad = read_number(*v, child(p, "offset"), angle);
    }
    if (const json* v = find_member(item, "joint")) {
      t.joint = read_integer(*v, child(p, "joint"), 0, lim::kMaxJoints - 1);
      max_joint = std::max(max_joint, t.joint);
    }
    if (const json* v = find_member(item, "sign")) {
      t.sign = read_number(*v, child(p, "sign"), closed(-1.0, 1.0));
      if (t.sign != 1.0 && t.sign != -1.0) {
        fail(child(p, "sign"), "enum", "must be 1 or -1, got " + number_text(t.sign), {{"allowed", {1, -1}}});
      }
    }
    chain.transforms.push_back(t);
  }
  chain.joint_count = max_joint + 1;
  if (const std::string why = validate_chain(chain); !why.empty()) {
    fail(ptr, "chain", why);
  }
  return chain;
}

std::vector<CollisionSphere> read_collision_spheres(const json& value, const std::string& ptr, std::size_t frames) {
  require_items(value, ptr, 0, lim::kMaxCollisionSpheres);
  std::vector<CollisionSphere> out;
  out.reserve(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) {
    const std::string p = child(ptr, i);
    const json& item = value[i];
    expect_object(item, p, {"frame", "center", "radius"});
    CollisionSphere s;
    const std::string frame_ptr = child(p, "frame");
    const json& frame = required_member(item, p, "frame");
    // The schema's bound first (no chain has more frames), then the frames this chain has.
    s.frame = read_integer(frame, frame_ptr, 0, static_cast<int>(lim::kMaxChainTransforms));
    if (static_cast<std::size_t>(s.frame) > frames) {
      fail(frame_ptr, "maximum",
           "frame " + std::to_string(s.frame) + " does not exist: the chain has frames 0.." + std::to_string(frames) +
               " (0 the base, " + std::to_string(frames) + " the end-effector frame)",
           {{"limit", frames}, {"value", s.frame}});
    }
    const std::vector<double> c = read_numbers(required_member(item, p, "center"), child(p, "center"), 3,
                                               closed(-lim::kMaxLengthM, lim::kMaxLengthM));
    s.center_m = Eigen::Vector3d(c[0], c[1], c[2]);
    s.radius_m = read_number(required_member(item, p, "radius"), child(p, "radius"), closed(0.0, lim::kMaxRadiusM));
    out.push_back(s);
  }
  return out;
}

bool same_spheres(const std::vector<CollisionSphere>& a, const std::vector<CollisionSphere>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].frame != b[i].frame || a[i].center_m != b[i].center_m || a[i].radius_m != b[i].radius_m) return false;
  }
  return true;
}

}  // namespace armplan::api::detail
