#pragma once
// GET /v1/presets: the arm presets with their geometry (as a chain in the request's format), limits and
// collision spheres (in the request's arm.collision_spheres format).

#include <nlohmann/json.hpp>

namespace armplan::api {

nlohmann::json presets_json();

}  // namespace armplan::api
