#include "common/catalogue.hpp"

#include <cmath>
#include <cstdlib>

#include "common/plan_checks.hpp"

namespace armplan::testing {
namespace {

// The tests check plans, not speed (benchmarks do), and under the sanitizers the solver is ~30x
// slower: the catalogue's problems get the contract's largest time limit, not its default 10 s.
constexpr double kCatalogueTimeLimitMs = 60000;

ElementaryTransform tr(Axis axis, double m) {
  ElementaryTransform t;
  t.kind = ElementaryTransform::Kind::translation;
  t.axis = axis;
  t.value_m = m;
  return t;
}
ElementaryTransform rot(Axis axis, int joint, double sign = 1.0) {
  ElementaryTransform t;
  t.kind = ElementaryTransform::Kind::rotation;
  t.axis = axis;
  t.joint = joint;
  t.sign = sign;
  return t;
}

Arm limits(KinematicChain chain, double joint_limit, double velocity_limit) {
  Arm arm;
  arm.name = "custom";
  const size_t n = static_cast<size_t>(chain.joint_count);
  arm.chain = std::move(chain);
  arm.joint_min_rad.assign(n, -joint_limit);
  arm.joint_max_rad.assign(n, joint_limit);
  arm.velocity_min_rad_s.assign(n, -velocity_limit);
  arm.velocity_max_rad_s.assign(n, velocity_limit);
  return arm;
}

PlanRequest puma(std::vector<double> start, Eigen::Vector3d target, std::vector<Obstacle> obstacles = {}) {
  PlanRequest r;
  r.problem.arm = puma560_arm();
  r.problem.start_rad = std::move(start);
  r.problem.target_m = target;
  r.problem.obstacles = std::move(obstacles);
  r.mpc.max_steps = 400;
  r.solver.time_limit_ms = kCatalogueTimeLimitMs;
  return r;
}

}  // namespace

// Spheres of radius r every 1.5 r along the translation that ends at frame `frame` (in the frame
// before it), so that the link's centreline is covered.
void spheres_on_link(Arm& arm, int frame, double radius) {
  const ElementaryTransform& t = arm.chain.transforms[static_cast<size_t>(frame - 1)];
  const int count = static_cast<int>(std::ceil(std::abs(t.value_m) / (1.5 * radius))) + 1;
  const int axis = t.axis == Axis::x ? 0 : t.axis == Axis::y ? 1 : 2;
  for (int i = 0; i < count; ++i) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    c[axis] = t.value_m * i / (count - 1);
    arm.collision_spheres.push_back({frame - 1, c, radius});
  }
}

JointVector random_configuration(const Arm& arm, std::mt19937_64& rng) {
  JointVector q(arm.joint_count());
  for (int j = 0; j < q.size(); ++j) {
    std::uniform_real_distribution<double> d(arm.joint_min_rad[static_cast<size_t>(j)],
                                             arm.joint_max_rad[static_cast<size_t>(j)]);
    q[j] = d(rng);
  }
  return q;
}

Arm planar_two_link_arm() {
  KinematicChain c;
  c.joint_count = 2;
  c.transforms = {rot(Axis::y, 0), tr(Axis::z, 0.5), rot(Axis::y, 1), tr(Axis::z, 0.4)};
  Arm arm = limits(c, 2.5, 1.5);
  spheres_on_link(arm, 2, 0.04);
  spheres_on_link(arm, 4, 0.03);
  return arm;
}

Arm seven_joint_arm() {
  KinematicChain c;
  c.joint_count = 7;
  c.transforms = {tr(Axis::z, 0.3), rot(Axis::z, 0), rot(Axis::y, 1),  tr(Axis::z, 0.3), rot(Axis::z, 2),
                  rot(Axis::y, 3, -1.0), tr(Axis::z, 0.3), rot(Axis::z, 4), rot(Axis::y, 5), tr(Axis::x, 0.1),
                  rot(Axis::x, 6), tr(Axis::z, 0.15)};
  Arm arm = limits(c, 2.9, 1.0);
  for (int frame : {4, 7, 10, 12}) spheres_on_link(arm, frame, 0.05);
  // The wrist centre's sphere (link 4) and the first of the tool's (link 7, 0.1 m out along x and
  // on the last joint's axis) are 0.1 m apart in every configuration: they touch by design.
  arm.self_collision_ignore = {{4, 7}};
  return arm;
}

Arm prismatic_arm() {
  auto slide = [](Axis axis, int joint) {
    ElementaryTransform t = tr(axis, 0.0);
    t.joint = joint;
    return t;
  };
  KinematicChain c;
  c.joint_count = 4;
  c.transforms = {rot(Axis::z, 0), tr(Axis::z, 0.4), slide(Axis::z, 1), tr(Axis::x, 0.25),
                  rot(Axis::y, 2), tr(Axis::x, 0.3), slide(Axis::x, 3), tr(Axis::x, 0.1)};
  Arm arm = limits(c, 2.9, 1.0);
  arm.joint_min_rad[1] = 0.0, arm.joint_max_rad[1] = 0.4;   // the lift, m
  arm.joint_min_rad[3] = 0.0, arm.joint_max_rad[3] = 0.2;   // the telescope, m
  arm.joint_min_rad[2] = -1.5, arm.joint_max_rad[2] = 1.5;
  for (const size_t j : {size_t{1}, size_t{3}}) arm.velocity_min_rad_s[j] = -0.3, arm.velocity_max_rad_s[j] = 0.3;  // m/s
  arm.collision_spheres = {{2, Eigen::Vector3d(0, 0, -0.2), 0.06}, {2, Eigen::Vector3d::Zero(), 0.06},     // column
                           {4, Eigen::Vector3d(-0.125, 0, 0), 0.05}, {4, Eigen::Vector3d::Zero(), 0.05},  // carriage
                           {6, Eigen::Vector3d(-0.15, 0, 0), 0.04}, {6, Eigen::Vector3d::Zero(), 0.04},   // forearm
                           {8, Eigen::Vector3d(-0.1, 0, 0), 0.03}, {8, Eigen::Vector3d::Zero(), 0.03}};   // telescope
  return arm;
}

Arm one_joint_arm() {
  KinematicChain c;
  c.joint_count = 1;
  c.transforms = {tr(Axis::z, 0.5), rot(Axis::z, 0), tr(Axis::x, 0.5)};
  Arm arm = limits(c, 3.0, 1.0);
  spheres_on_link(arm, 3, 0.05);
  return arm;
}

PlanRequest with_test_time_limit(PlanRequest request) {
  if (std::getenv("ARMPLAN_TEST_SANITIZED")) request.solver.time_limit_ms = 3.6e6;
  return request;
}

PlanRequest with_seed_formulation(PlanRequest request) {
  request.problem.collision.model = CollisionModel::end_effector;
  request.problem.collision.continuous = false;
  return request;
}

PlanRequest with_solver(PlanRequest request, LinearSolver solver) {
  request.solver.linear_solver = solver;
  return request;
}

PlanRequest seed_request(Method method) {
  PlanRequest r = puma({-0.785398, -0.785398, -1.047198}, {0.6270, 0.4149, 0.8512},
                       {{{0.55, -0.29, 0.86}, 0.10}, {{0.60, 0.06, 0.86}, 0.10}});
  r.method = method;
  r.mpc.max_steps = 500;
  return r;
}

PlanRequest reach_request(Method method, const Arm& arm, std::vector<double> start, const std::vector<double>& goal,
                          bool with_orientation) {
  PlanRequest r;
  r.method = method;
  r.problem.arm = arm;
  r.problem.start_rad = std::move(start);
  const Eigen::Matrix4d pose = reference_pose(arm.chain, goal);  // plan_checks' independent product
  r.problem.target_m = pose.block<3, 1>(0, 3);
  if (with_orientation) r.problem.target_orientation = Eigen::Quaterniond(Eigen::Matrix3d(pose.block<3, 3>(0, 0)));
  r.problem.dt_s = 0.1;
  r.problem.weights.Q = {10, 10, 10};
  r.problem.weights.R.assign(r.problem.start_rad.size(), 0.1);
  r.problem.weights.Q_terminal = {100, 100, 100};
  return r;
}

PlanRequest self_crossing_request(Method method, int which) {
  PlanRequest r = which == 0 ? reach_request(method, panda_arm(), {0.574011, 0.828323, 0.214498, -2.53953, -0.657417, 3.3121, 1.09019},
                                             {-0.0471231, -0.786168, 2.01412, -2.8174, 1.31281, 1.55398, -0.305942}, false)
                             : reach_request(method, ur5e_arm(), {1.86171, -0.234367, -0.297878, 5.38598, 2.06497, -0.552296},
                                             {4.50349, 2.28799, 4.69445, 3.72932, -3.87725, -4.38795}, false);
  r.direct.terminal_time_s = 3.0;
  return r;
}

PlanRequest panda_pose_request(Method method) {
  PlanRequest r;
  r.method = method;
  r.problem.arm = panda_arm();
  r.problem.start_rad = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};  // Franka's "ready" pose
  // The pose of q = (0.6, -0.3, -0.4, -2.0, 0.3, 1.9, 0.2), a configuration within the limits.
  const std::vector<double> goal = {0.6, -0.3, -0.4, -2.0, 0.3, 1.9, 0.2};
  ChainPoses poses;
  walk_chain_poses(r.problem.arm.chain, Eigen::Map<const Eigen::VectorXd>(goal.data(), 7), poses);
  r.problem.target_m = poses.origin.back();
  r.problem.target_orientation = Eigen::Quaterniond(poses.rotation.back());
  auto box = [](Eigen::Vector3d c, Eigen::Vector3d size) {
    Obstacle o;
    o.kind = Obstacle::Kind::box;
    o.center_m = c;
    o.size_m = size;
    return o;
  };
  Obstacle table;
  table.kind = Obstacle::Kind::plane;
  table.center_m = Eigen::Vector3d::Zero();
  table.normal = Eigen::Vector3d::UnitZ();
  r.problem.obstacles = {table,
                         Obstacle{{0.55, -0.3, 0.4}, 0.08},
                         Obstacle{{0.2, 0.45, 0.5}, 0.08},
                         Obstacle{{0.6, 0.35, 0.25}, 0.07},
                         box({0.5, -0.45, 0.15}, {0.2, 0.2, 0.3}),
                         box({-0.4, 0.3, 0.3}, {0.2, 0.3, 0.6}),
                         Obstacle{{-0.3, -0.4, 0.6}, 0.1},
                         Obstacle{{0.3, 0.0, 1.1}, 0.08},
                         box({0.8, 0.0, 0.2}, {0.1, 0.6, 0.4}),
                         Obstacle{{0.4, 0.3, 0.85}, 0.06}};
  r.problem.dt_s = 0.1;
  r.problem.weights.Q = {10, 10, 10};
  r.problem.weights.R.assign(7, 0.1);
  r.problem.weights.Q_terminal = {100, 100, 100};
  r.problem.weights.orientation_terminal = 100.0;
  r.direct.terminal_time_s = 4.9;  // K = 50
  r.mpc.max_steps = 300;
  r.solver.time_limit_ms = kCatalogueTimeLimitMs;
  return r;
}

std::vector<CatalogueEntry> problem_catalogue() {
  std::vector<CatalogueEntry> c;
  c.push_back({"seed", seed_request(Method::direct), true, true, 0.0075});
  c.push_back({"seed_no_obstacles", puma({-0.785398, -0.785398, -1.047198}, {0.6270, 0.4149, 0.8512}), true, true, 0.0075});
  c.push_back({"sphere_in_the_way",
               puma({0.3, -0.6, -0.9}, {0.35, 0.55, 0.7}, {{{0.62, 0.2, 0.75}, 0.12}}), true, true, 0.03});
  c.push_back({"short_hop", puma({0.0, -0.5, -1.0}, {0.55, 0.05, 1.0}), true, true, 0.035});
  {
    // A target beyond reach (> 0.9 m from the shoulder): no plan gets there, the direct plan
    // gets as close as it can and the MPC runs into its step limit.
    CatalogueEntry e{"unreachable_target", puma({0.0, -0.5, -1.0}, {1.5, 0.0, 0.7}), false, false, 0.63};
    e.request.mpc.max_steps = 60;
    c.push_back(e);
  }
  {
    PlanRequest r;
    r.problem.arm = planar_two_link_arm();
    r.problem.start_rad = {0.2, 0.4};
    r.problem.target_m = {-0.5, 0.0, 0.55};
    r.problem.obstacles = {{{-0.05, 0.0, 0.95}, 0.1}};
    r.direct.terminal_time_s = 6.0;
    r.mpc.max_steps = 400;
    r.solver.time_limit_ms = kCatalogueTimeLimitMs;
    // With its links kept clear the MPC reaches the target; at the end effector alone it stalled.
    c.push_back({"planar_two_link", r, true, true, 0.075});
  }
  {
    PlanRequest r;
    r.problem.arm = seven_joint_arm();
    r.problem.start_rad = {0.1, 0.3, -0.2, 0.5, 0.1, -0.4, 0.2};
    r.problem.target_m = {0.35, 0.3, 0.7};
    r.mpc.max_steps = 400;
    r.solver.time_limit_ms = kCatalogueTimeLimitMs;
    c.push_back({"seven_joints", r, false, true, 0.09});
  }
  {
    // Two prismatic joints (a lift and a telescope) between revolute ones, past a sphere.
    PlanRequest r;
    r.problem.arm = prismatic_arm();
    r.problem.start_rad = {0.0, 0.05, 0.3, 0.0};
    r.problem.target_m = reference_position(r.problem.arm.chain, {0.9, 0.3, -0.2, 0.15});
    r.problem.obstacles = {{{0.5613, 0.3090, 0.5205}, 0.08}};  // below the straight line, 2 cm from the plans
    r.direct.terminal_time_s = 5.0;
    r.mpc.max_steps = 400;
    r.solver.time_limit_ms = kCatalogueTimeLimitMs;
    c.push_back({"prismatic_joints", r, true, true, 0.05});
  }
  {
    // Keeping the whole arm clear costs this 3 s horizon most of its way (0.50 m short; 0.22 m at
    // the end effector alone).
    CatalogueEntry e{"heavy_velocity_weight", seed_request(Method::direct), false, true, 0.55};
    e.request.problem.weights.R = {5.0, 5.0, 5.0};
    e.request.problem.dt_s = 0.1;
    e.request.direct.terminal_time_s = 3.0;  // K = 31: the floating-point floor of Eq. 8
    c.push_back(e);
  }
  // The 7-joint Panda to a pose target past a table and nine spheres and boxes.
  c.push_back({"panda_pose_10_obstacles", panda_pose_request(Method::direct), true, true, 0.005});
  return c;
}

PlanRequest random_puma_request(std::mt19937_64& rng, Method method, RandomShape shape) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  PlanRequest r;
  r.method = method;
  r.problem.arm = puma560_arm();
  r.solver.time_limit_ms = kCatalogueTimeLimitMs;
  auto random_q = [&] {
    std::vector<double> q(3);
    for (size_t j = 0; j < 3; ++j) {
      const double lo = r.problem.arm.joint_min_rad[j], hi = r.problem.arm.joint_max_rad[j];
      q[j] = lo + (hi - lo) * (0.1 + 0.8 * unit(rng));
    }
    return q;
  };
  for (;;) {
    r.problem.start_rad = random_q();
    r.problem.target_m = reference_position(r.problem.arm.chain, random_q());
    const Eigen::Vector3d a = reference_position(r.problem.arm.chain, r.problem.start_rad);
    r.problem.obstacles.clear();
    const int count = static_cast<int>(unit(rng) * 4);
    for (int i = 0; i < count; ++i) {
      const double t = shape.along_min + shape.along_span * unit(rng);
      const Eigen::Vector3d jitter(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
      r.problem.obstacles.push_back({a + t * (r.problem.target_m - a) + shape.jitter_m * jitter, 0.05 + 0.1 * unit(rng)});
    }
    if (!check_request(r)) return r;
  }
}

}  // namespace armplan::testing
