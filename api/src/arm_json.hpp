#pragma once
// Private helpers of api/: the arm's geometry as JSON, written and read in the one format that the
// request (arm.chain, arm.collision_spheres), the plan (arm) and GET /v1/presets share.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "armplan/solver/arm.hpp"
#include "armplan/solver/problem.hpp"

namespace armplan::api::detail {

using nlohmann::json;

json vector3(const Eigen::Vector3d& v);
const char* axis_name(Axis axis);

// [{"type": "translation", "axis", "value"} | {"type": "rotation", "axis", "offset", "joint"?, "sign"}]:
// `joint` absent for a constant rotation.
json chain_json(const KinematicChain& chain);
// An obstacle in the request's format: {"type": "sphere", "center", "radius"}, {"type": "box",
// "center", "size", "orientation"} or {"type": "plane", "point", "normal"}.
json obstacle_json(const Obstacle& o);
// [{"frame", "center", "radius"}].
json collision_spheres_json(const std::vector<CollisionSphere>& spheres);

// Readers (throw ReadError, see json_read.hpp). The chain: 1..kMaxChainTransforms elements, the
// joint count from the highest joint index, validate_chain() (rule "chain").
KinematicChain read_chain(const json& value, const std::string& pointer);
// At most kMaxCollisionSpheres spheres on frames 0..frames (the chain's transform count).
std::vector<CollisionSphere> read_collision_spheres(const json& value, const std::string& pointer, std::size_t frames);

// The request's /obstacles (absent: none), every rule of the request's reader (request.cpp).
std::vector<Obstacle> read_obstacle_list(const json* value);

bool same_spheres(const std::vector<CollisionSphere>& a, const std::vector<CollisionSphere>& b);

}  // namespace armplan::api::detail
