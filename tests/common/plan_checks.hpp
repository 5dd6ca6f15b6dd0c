#pragma once
// What a user checks of a plan, recomputed from its trajectory with a forward kinematics written
// separately from the solver's (homogeneous 4x4 products, no derivative machinery).

#include <string>
#include <vector>

#include "armplan/solver/planner.hpp"

namespace armplan::testing {

// Position of the end effector by multiplying the chain's homogeneous transforms.
Eigen::Vector3d reference_position(const KinematicChain& chain, const std::vector<double>& q);

// Two trajectories equal bit for bit (determinism checks).
bool bitwise_equal(const std::vector<std::vector<double>>& a, const std::vector<std::vector<double>>& b);

// Every way in which `result` (which must carry a plan) breaks `request`; empty when it holds.
std::vector<std::string> plan_violations(const PlanRequest& request, const PlanResult& result);

}  // namespace armplan::testing
