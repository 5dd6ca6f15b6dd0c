#include "armplan/api/presets.hpp"

#include "arm_json.hpp"
#include "armplan/solver/arm.hpp"

namespace armplan::api {

nlohmann::json presets_json() {
  nlohmann::json list = nlohmann::json::array();
  for (const std::string& name : arm_preset_names()) {
    const std::optional<Arm> arm = arm_preset(name);
    if (!arm) continue;
    nlohmann::json p = {{"name", name},
                        {"joints", arm->joint_count()},
                        {"chain", detail::chain_json(arm->chain)},
                        {"joint_min", arm->joint_min_rad},
                        {"joint_max", arm->joint_max_rad},
                        {"velocity_min", arm->velocity_min_rad_s},
                        {"velocity_max", arm->velocity_max_rad_s},
                        {"collision_spheres", detail::collision_spheres_json(arm->collision_spheres)},
                        {"self_collision_ignore", arm->self_collision_ignore}};
    if (name == "puma560") p["link_lengths"] = kPuma560LinkLengthsM;
    list.push_back(p);
  }
  return {{"presets", list}};
}

}  // namespace armplan::api
