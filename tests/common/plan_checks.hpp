#pragma once
// What a user checks of a plan, recomputed from its trajectory with a forward kinematics written
// separately from the solver's (homogeneous 4x4 products, no derivative machinery).

#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <vector>

#include "armplan/solver/planner.hpp"

namespace armplan::testing {

// Position of the end effector by multiplying the chain's homogeneous transforms.
Eigen::Vector3d reference_position(const KinematicChain& chain, const std::vector<double>& q);
// The end-effector frame (4 x 4) by the same product, and its angle (rad) to a target orientation by
// the quaternion distance 2 acos |<q, q_t>|.
Eigen::Matrix4d reference_pose(const KinematicChain& chain, const std::vector<double>& q);
double reference_orientation_error(const KinematicChain& chain, const std::vector<double>& q,
                                   const Eigen::Quaterniond& target);

// Position of `local` given in frame `frame` (the chain's first `frame` transforms), the same way.
Eigen::Vector3d reference_point(const KinematicChain& chain, int frame, const Eigen::Vector3d& local,
                                const std::vector<double>& q);

// The smallest clearance of the motion under the problem's collision setting (every body, every
// obstacle), from reference_point and distances written apart from the solver's: at the states
// 1..K, or at samples_per_step + 1 points of every step when continuous.
std::optional<double> reference_clearance(const Problem& problem, const std::vector<std::vector<double>>& joints,
                                          int samples_per_step);

// The smallest distance between the surfaces of two of the arm's collision spheres that must keep
// apart (CollisionSettings::self_collision with the arm model: spheres on links two or more apart,
// counting only links that carry spheres, whose pair of links is not ignored), sampled the same way;
// nullopt when no pair is checked. The pair rule and the distances are written here, apart from the
// solver's.
std::optional<double> reference_self_clearance(const Problem& problem, const std::vector<std::vector<double>>& joints,
                                               int samples_per_step);

// Two trajectories equal bit for bit (determinism checks).
bool bitwise_equal(const std::vector<std::vector<double>>& a, const std::vector<std::vector<double>>& b);

// Every way in which `result` (which must carry a plan) breaks `request`; empty when it holds.
std::vector<std::string> plan_violations(const PlanRequest& request, const PlanResult& result);

}  // namespace armplan::testing
