#pragma once
// One catalogue of planning problems, run through both methods by every layer's tests.

#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "armplan/solver/planner.hpp"

namespace armplan::testing {

struct CatalogueEntry {
  std::string name;
  PlanRequest request;       // method is set by the test
  // Whether the MPC reaches stop_distance within max_steps without a terminal cost (the seed's
  // V = 0 stalls short of the target on some problems: that is the method) and with terminal_weight 1.
  bool mpc_reaches = true;
  bool mpc_reaches_with_terminal_weight = true;
  // The direct optimum's final distance (Eq. 9 trades it against effort), with a little room.
  double direct_final_distance_below_m = 0.05;
};

std::vector<CatalogueEntry> problem_catalogue();
inline void PrintTo(const CatalogueEntry& e, std::ostream* os) { *os << e.name; }

// The seed scenario of ../shared/examples (start (-45, -45, -60) deg, two spheres of 0.1 m).
PlanRequest seed_request(Method method);

// The Franka Panda from its ready pose to a pose target (position and orientation of a
// configuration within its limits) past a table plane and nine spheres and boxes; dt 0.1 s, K = 50.
PlanRequest panda_pose_request(Method method);

// An arm from `start` to the end-effector position of configuration `goal` (and, with_orientation, its
// orientation): dt 0.1 s, weights Q 10, R 0.1, Q_terminal 100; no obstacles.
PlanRequest reach_request(Method method, const Arm& arm, std::vector<double> start, const std::vector<double>& goal,
                          bool with_orientation);
// Motions that run the arm into itself when its spheres are not kept apart (random start and goal
// configurations, found that way): 0 the Panda, 1 the UR5e; T = 3 s, no obstacles.
inline constexpr int kSelfCrossingRequests = 2;
PlanRequest self_crossing_request(Method method, int which);
// For requests that stay in-process (never serialised: the contract caps time_limit_ms at 60 s):
// under the sanitizers (ARMPLAN_TEST_SANITIZED), where the solver is 5-30x slower and a 2-core CI
// machine runs two tests at once, an hour instead, so that a plan is judged on its merits and not
// on the machine's load. ctest's per-test timeout still catches a hang.
PlanRequest with_test_time_limit(PlanRequest request);

// The request in the seed's formulation: the end-effector point, at the steps only (Eq. 7).
PlanRequest with_seed_formulation(PlanRequest request);

// The request with this linear solver.
PlanRequest with_solver(PlanRequest request, LinearSolver solver);

// A seeded random PUMA 560 problem: a start, a reachable target (FK of a random configuration)
// and 0-3 spheres near the straight line between their end effectors (at a fraction
// along_min + along_span * u of the way, jittered by up to jitter_m / 2 per axis); redrawn until
// neither start nor target is inside a sphere.
struct RandomShape {
  double along_min = 0.2, along_span = 0.6, jitter_m = 0.2;
};
PlanRequest random_puma_request(std::mt19937_64& rng, Method method, RandomShape shape = {});

// A configuration drawn uniformly within the arm's joint limits.
JointVector random_configuration(const Arm& arm, std::mt19937_64& rng);

// A planar arm of two links in the x-z plane (joints about y), for chains other than the preset.
Arm planar_two_link_arm();
// A 7-joint chain with alternating axes, to exercise the largest joint count.
Arm seven_joint_arm();
// Four joints: base yaw, a prismatic lift (0..0.4 m), an elbow about y and a prismatic telescope
// (0..0.2 m), with 8 spheres.
Arm prismatic_arm();
// One joint about z turning a 0.5 m link at height 0.5 m: the smallest arm there is.
Arm one_joint_arm();

}  // namespace armplan::testing
