#include "armplan/api/presets.hpp"

#include "armplan/solver/arm.hpp"

namespace armplan::api {
namespace {

const char* axis_name(Axis a) { return a == Axis::x ? "x" : a == Axis::y ? "y" : "z"; }

nlohmann::json chain_json(const KinematicChain& chain) {
  nlohmann::json out = nlohmann::json::array();
  for (const ElementaryTransform& t : chain.transforms) {
    nlohmann::json e = {{"axis", axis_name(t.axis)}};
    if (t.kind == ElementaryTransform::Kind::translation) {
      e["type"] = "translation";
      e["value"] = t.value_m;
    } else {
      e["type"] = "rotation";
      e["offset"] = t.offset_rad;
      if (t.joint >= 0) {
        e["joint"] = t.joint;
        e["sign"] = t.sign;
      }
    }
    out.push_back(e);
  }
  return out;
}

}  // namespace

nlohmann::json presets_json() {
  nlohmann::json list = nlohmann::json::array();
  for (const std::string& name : arm_preset_names()) {
    const std::optional<Arm> arm = arm_preset(name);
    if (!arm) continue;
    nlohmann::json p = {{"name", name},
                        {"joints", arm->joint_count()},
                        {"chain", chain_json(arm->chain)},
                        {"joint_min", arm->joint_min_rad},
                        {"joint_max", arm->joint_max_rad},
                        {"velocity_min", arm->velocity_min_rad_s},
                        {"velocity_max", arm->velocity_max_rad_s}};
    if (name == "puma560") p["link_lengths"] = kPuma560LinkLengthsM;
    list.push_back(p);
  }
  return {{"presets", list}};
}

}  // namespace armplan::api
