#include "armplan/solver/collision.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace armplan {
namespace {

constexpr double kBoxBeta = 1.791759469228055 / kBoxSmoothingM;  // log(6) / smoothing

JointVector as_joint_vector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

double max_speed(const Arm& arm, int joint) {
  const size_t j = static_cast<size_t>(joint);
  return std::max(std::abs(arm.velocity_min_rad_s[j]), std::abs(arm.velocity_max_rad_s[j]));
}

// The longest a translation can be within the joint limits (a prismatic joint's: its constant part
// and the farthest the joint reaches).
double translation_extent(const Arm& arm, const ElementaryTransform& t) {
  if (t.joint < 0) return std::abs(t.value_m);
  const size_t j = static_cast<size_t>(t.joint);
  return std::abs(t.value_m) + std::max(std::abs(arm.joint_min_rad[j]), std::abs(arm.joint_max_rad[j]));
}

}  // namespace

std::vector<CollisionBody> collision_bodies(const Arm& arm, CollisionModel model) {
  std::vector<CollisionBody> bodies;
  if (model == CollisionModel::end_effector) {
    bodies.push_back({static_cast<int>(arm.chain.transforms.size()), Eigen::Vector3d::Zero(), 0.0, -1});
    return bodies;
  }
  bodies.reserve(arm.collision_spheres.size());
  for (size_t i = 0; i < arm.collision_spheres.size(); ++i) {
    const CollisionSphere& s = arm.collision_spheres[i];
    bodies.push_back({s.frame, s.center_m, s.radius_m, static_cast<int>(i)});
  }
  return bodies;
}

double signed_distance(const Obstacle& o, const Eigen::Vector3d& p) {
  switch (o.kind) {
    case Obstacle::Kind::sphere: return (p - o.center_m).norm() - o.radius_m;
    case Obstacle::Kind::plane: return o.normal.dot(p - o.center_m);
    case Obstacle::Kind::box: {
      const Eigen::Vector3d local = o.orientation.toRotationMatrix().transpose() * (p - o.center_m);
      const Eigen::Vector3d d = local.cwiseAbs() - 0.5 * o.size_m;
      return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
    }
  }
  return 0.0;
}

ConstraintFunction constraint_function(const Obstacle& o, const Eigen::Vector3d& p) {
  ConstraintFunction f;
  switch (o.kind) {
    case Obstacle::Kind::sphere: {
      const Eigen::Vector3d d = p - o.center_m;
      f.value = d.squaredNorm();
      f.gradient = 2.0 * d;
      f.hessian = 2.0 * Eigen::Matrix3d::Identity();
      break;
    }
    case Obstacle::Kind::plane:
      f.value = o.normal.dot(p - o.center_m);
      f.gradient = o.normal;
      break;
    case Obstacle::Kind::box: {
      // Six face planes a_i'u - h_i in the box frame; a stabilised log-sum-exp of them.
      const Eigen::Matrix3d rotation = o.orientation.toRotationMatrix();
      const Eigen::Vector3d u = rotation.transpose() * (p - o.center_m);
      std::array<double, 6> plane{};
      for (int a = 0; a < 3; ++a) {
        plane[static_cast<size_t>(2 * a)] = u[a] - 0.5 * o.size_m[a];
        plane[static_cast<size_t>(2 * a + 1)] = -u[a] - 0.5 * o.size_m[a];
      }
      const double top = *std::max_element(plane.begin(), plane.end());
      std::array<double, 6> w{};
      double sum = 0.0;
      for (size_t i = 0; i < 6; ++i) sum += (w[i] = std::exp(kBoxBeta * (plane[i] - top)));
      for (double& wi : w) wi /= sum;
      f.value = top + std::log(sum) / kBoxBeta - kBoxSmoothingM;
      Eigen::Vector3d g_local, diag;
      for (size_t a = 0; a < 3; ++a) {
        g_local[static_cast<Eigen::Index>(a)] = w[2 * a] - w[2 * a + 1];
        diag[static_cast<Eigen::Index>(a)] = w[2 * a] + w[2 * a + 1];
      }
      const Eigen::Matrix3d h_local = kBoxBeta * (Eigen::Matrix3d(diag.asDiagonal()) - g_local * g_local.transpose());
      f.gradient = rotation * g_local;
      f.hessian = rotation * h_local * rotation.transpose();
      break;
    }
  }
  return f;
}

double constraint_lower_bound(const Obstacle& o, double required_m) {
  if (o.kind == Obstacle::Kind::sphere) return (o.radius_m + required_m) * (o.radius_m + required_m);
  return required_m;
}

double certified_distance(const Obstacle& o, double value) {
  if (o.kind == Obstacle::Kind::sphere) return std::sqrt(std::max(value, 0.0)) - o.radius_m;
  return value;
}

namespace {

// Sum over the body's joints of rate(joint) times its lever arm. Walking back from the body's
// frame, the centre is known exactly in every frame up to the nearest joint-driven rotation (only
// constant transforms lie between), so that rotation's lever is the centre's exact distance from its
// axis (0 for a body on the axis: a column turning about itself does not move); beyond it `lever`
// bounds the distance from each rotation's origin to the centre (its distance from the nearest
// rotation's origin, plus the translations between them).
// A prismatic joint moves the centre at its own rate (lever 1), and bounds the lever of the rotations
// before it by its extent. Only the transforms from `from_transform` on count: the motion relative to
// that frame.
template <typename Rate>
double lever_weighted_sum(const Arm& arm, const CollisionBody& body, Rate&& rate, int from_transform = 0) {
  Eigen::Vector3d local = body.center_m;  // the centre in frame i + 1, while the chain is rigid
  bool rigid = true;
  double lever = 0.0, sum = 0.0;
  for (int i = body.frame - 1; i >= from_transform; --i) {
    const ElementaryTransform& t = arm.chain.transforms[static_cast<size_t>(i)];
    const int a = t.axis == Axis::x ? 0 : t.axis == Axis::y ? 1 : 2;
    if (t.kind == ElementaryTransform::Kind::translation && t.joint >= 0) {
      sum += rate(t.joint);
      lever = (rigid ? local.norm() : lever) + translation_extent(arm, t);
      rigid = false;
    } else if (t.kind == ElementaryTransform::Kind::translation) {
      if (rigid) {
        local[a] += t.value_m;
      } else {
        lever += std::abs(t.value_m);
      }
    } else if (t.joint < 0) {
      if (rigid) local = Eigen::AngleAxisd(t.offset_rad, Eigen::Vector3d::Unit(a)) * local;
    } else if (rigid) {
      Eigen::Vector3d off_axis = local;
      off_axis[a] = 0.0;
      sum += rate(t.joint) * off_axis.norm();
      lever = local.norm();
      rigid = false;
    } else {
      sum += rate(t.joint) * lever;
    }
  }
  return sum;
}

// A centre this close to a rotation's axis counts as on it (within fixed_point_spread).
constexpr double kOnAxisM = 1e-9;

}  // namespace

double fixed_point_spread(const Arm& arm, const CollisionBody& body, int from_transform) {
  Eigen::Vector3d local = body.center_m;  // where the centre is in frame i + 1, within `spread`
  double spread = 0.0;
  for (int i = body.frame - 1; i >= from_transform; --i) {
    const ElementaryTransform& t = arm.chain.transforms[static_cast<size_t>(i)];
    const int a = t.axis == Axis::x ? 0 : t.axis == Axis::y ? 1 : 2;
    if (t.kind == ElementaryTransform::Kind::translation) {
      if (t.joint >= 0) return std::numeric_limits<double>::infinity();
      local[a] += t.value_m;
    } else if (t.joint < 0) {
      local = Eigen::AngleAxisd(t.offset_rad, Eigen::Vector3d::Unit(a)) * local;
    } else {
      Eigen::Vector3d off_axis = local;
      off_axis[a] = 0.0;
      // The centre is within off + spread of the axis, so turning moves it at most twice that;
      // `local` stays where it was (any angle would do as well).
      const double off = off_axis.norm() + spread;
      if (off > kOnAxisM) return std::numeric_limits<double>::infinity();
      spread += 2.0 * off;
    }
  }
  return spread;
}

namespace {

// How far the body's centre can move while the joints move linearly by dq (any dq, within the
// limits or not, for a revolute arm; a prismatic joint's lever counts its farthest extension within
// its limits, so with prismatic joints the joints must stay within them).
double body_travel_bound(const Arm& arm, const CollisionBody& body, const JointVector& dq, int from_transform = 0) {
  return lever_weighted_sum(arm, body, [&](int joint) { return std::abs(dq[joint]); }, from_transform);
}

// The reach of the body from the frame before its first joint-driven transform at or after
// `from_transform` (see BodyReach); frame is -1 when none moves it.
struct ReachFrom {
  int frame;
  double reach_m;
};

ReachFrom reach_from(const Arm& arm, const CollisionBody& body, int from_transform) {
  int first_moving = -1;
  for (int i = from_transform; i < body.frame; ++i) {
    if (arm.chain.transforms[static_cast<size_t>(i)].joint >= 0) {
      first_moving = i;
      break;
    }
  }
  if (first_moving < 0) return {-1, 0.0};
  double reach = body.center_m.norm();
  // From the first moving transform on (a prismatic one moves the body from its frame's origin).
  for (int i = first_moving; i < body.frame; ++i) {
    const ElementaryTransform& t = arm.chain.transforms[static_cast<size_t>(i)];
    if (t.kind == ElementaryTransform::Kind::translation) reach += translation_extent(arm, t);
  }
  return {first_moving, reach};
}

}  // namespace

double body_speed_bound(const Arm& arm, const CollisionBody& body) {
  return lever_weighted_sum(arm, body, [&](int joint) { return max_speed(arm, joint); });
}

BodyReach body_reach(const Arm& arm, const CollisionBody& body) {
  ChainPoses poses;
  walk_chain_poses(arm.chain, JointVector::Zero(arm.joint_count()), poses);
  const ReachFrom r = reach_from(arm, body, 0);
  if (r.frame < 0) return {point_position(poses, body.frame, body.center_m), 0.0};
  // Everything before the first moving rotation is constant, so its origin is the same at every q.
  return {poses.origin[static_cast<size_t>(r.frame)], r.reach_m};
}

std::vector<SelfPair> self_collision_pairs(const Problem& problem) {
  std::vector<SelfPair> pairs;
  const Arm& arm = problem.arm;
  if (!problem.collision.self_collision || problem.collision.model != CollisionModel::arm) return pairs;
  auto ignored = [&](int la, int lb) {
    for (const std::array<int, 2>& i : arm.self_collision_ignore)
      if ((i[0] == la && i[1] == lb) || (i[0] == lb && i[1] == la)) return true;
    return false;
  };
  const std::vector<CollisionSphere>& s = arm.collision_spheres;
  // Links that carry spheres, by position: links with none between them meet at joints (a
  // spherical shoulder's three axes through one point) and count as adjacent.
  std::vector<int> rank(static_cast<size_t>(moving_link_count(arm.chain)) + 1, 0);
  for (const CollisionSphere& sphere : s) rank[static_cast<size_t>(link_of_frame(arm.chain, sphere.frame))] = 1;
  for (size_t l = 1; l < rank.size(); ++l) rank[l] += rank[l - 1];
  for (size_t a = 0; a < s.size(); ++a) {
    for (size_t b = a + 1; b < s.size(); ++b) {
      const bool a_lower = s[a].frame <= s[b].frame;
      const int lo = static_cast<int>(a_lower ? a : b), hi = static_cast<int>(a_lower ? b : a);
      const int l_lo = link_of_frame(arm.chain, s[static_cast<size_t>(lo)].frame);
      const int l_hi = link_of_frame(arm.chain, s[static_cast<size_t>(hi)].frame);
      if (rank[static_cast<size_t>(l_hi)] - rank[static_cast<size_t>(l_lo)] < 2 || ignored(l_lo, l_hi)) continue;
      pairs.push_back({lo, hi});
    }
  }
  return pairs;
}

double self_pair_speed_bound(const Arm& arm, const CollisionBody& a, const CollisionBody& b) {
  return lever_weighted_sum(arm, b, [&](int joint) { return max_speed(arm, joint); }, a.frame);
}


double self_pair_closest(const Arm& arm, const CollisionBody& a, const CollisionBody& b) {
  ChainPoses poses;
  walk_chain_poses(arm.chain, JointVector::Zero(arm.joint_count()), poses);
  const Eigen::Vector3d pa = point_position(poses, a.frame, a.center_m);
  const double spread = fixed_point_spread(arm, b, a.frame);
  if (std::isfinite(spread))  // the same distance at every configuration, within 2 spreads
    return (pa - point_position(poses, b.frame, b.center_m)).norm() - 2.0 * spread - a.radius_m - b.radius_m;
  const ReachFrom r = reach_from(arm, b, a.frame);
  const double gap = r.frame < 0 ? (pa - point_position(poses, b.frame, b.center_m)).norm()
                                 : (pa - poses.origin[static_cast<size_t>(r.frame)]).norm() - r.reach_m;
  return gap - a.radius_m - b.radius_m;
}

namespace {

double turn_rate_from(const Arm& arm, const CollisionBody& body, int from_transform) {
  double rate = 0.0;
  for (int i = from_transform; i < body.frame; ++i) {
    const ElementaryTransform& t = arm.chain.transforms[static_cast<size_t>(i)];
    if (t.kind == ElementaryTransform::Kind::rotation && t.joint >= 0) rate += max_speed(arm, t.joint);
  }
  return rate;
}

}  // namespace

double body_turn_rate_bound(const Arm& arm, const CollisionBody& body) { return turn_rate_from(arm, body, 0); }

namespace {

// Sum of rate(joint) over the prismatic joints among the transforms from `from_transform` to the
// body's frame: the Coriolis part of the body's acceleration (collision.hpp, second order).
template <typename Rate>
double prismatic_rate_from(const Arm& arm, const CollisionBody& body, int from_transform, Rate&& rate) {
  double sum = 0.0;
  for (int i = from_transform; i < body.frame; ++i) {
    const ElementaryTransform& t = arm.chain.transforms[static_cast<size_t>(i)];
    if (t.kind == ElementaryTransform::Kind::translation && t.joint >= 0) sum += rate(t.joint);
  }
  return sum;
}

}  // namespace

namespace {

// A body's speed and turn-rate bounds, which depend on the arm only: computed once per body where
// many obstacles or spacings are tried.
struct BodyBounds {
  double speed, turn_rate, prismatic_speed;
  // How far the centre may be from where a sample saw it whatever the joints do (2 x
  // fixed_point_spread for a centre rigid in the frame the motion is seen from, where speed and
  // turn rate are then 0): the padding's floor.
  double wobble_m = 0.0;
};

BodyBounds bounds_of(const Arm& arm, const CollisionBody& body) {
  return {body_speed_bound(arm, body), body_turn_rate_bound(arm, body),
          prismatic_rate_from(arm, body, 0, [&](int joint) { return max_speed(arm, joint); })};
}

// K of the second-order bound (collision.hpp), or infinity where the first-order bound must do.
double curvature_bound(const BodyBounds& b, const CollisionBody& body, const Obstacle& obstacle, double tau_s) {
  const double v = b.speed;
  const double acceleration = b.turn_rate * (v + b.prismatic_speed);
  if (obstacle.kind == Obstacle::Kind::plane) return acceleration;
  const double nearest = (obstacle.kind == Obstacle::Kind::sphere ? obstacle.radius_m : 0.0) + body.radius_m - v * tau_s / 2.0;
  if (!(nearest > 0.0)) return std::numeric_limits<double>::infinity();
  return acceleration + v * v / nearest;
}

double padding_with(const BodyBounds& b, const CollisionBody& body, const Obstacle& obstacle, double tau_s) {
  const double first_order = b.speed * tau_s / 2.0;
  const double second_order = curvature_bound(b, body, obstacle, tau_s) * tau_s * tau_s / 8.0;
  return b.wobble_m + std::min(first_order, second_order);
}

}  // namespace

double sample_padding(const Arm& arm, const CollisionBody& body, const Obstacle& obstacle, double tau_s) {
  return padding_with(bounds_of(arm, body), body, obstacle, tau_s);
}

namespace {

double first_sample_with(const BodyBounds& b, const CollisionBody& body, const Obstacle& obstacle, double tau_s,
                         double margin_m, double d0_m) {
  const double regular = margin_m + padding_with(b, body, obstacle, tau_s);
  const double first_order = b.wobble_m + b.speed * tau_s + 2.0 * margin_m - d0_m;
  double second_order = std::numeric_limits<double>::infinity();
  const double k = curvature_bound(b, body, obstacle, tau_s);
  if (std::isfinite(k) && k > 0.0) {
    const double t0 = std::sqrt(2.0 * std::max(0.0, d0_m - margin_m) / k);
    const double gap = std::max(0.0, tau_s - t0);
    second_order = margin_m + k * gap * gap / 2.0;
  } else if (k == 0.0) {
    second_order = margin_m;  // a body that cannot turn (or accelerate) has d linear in t
  }
  return std::max(regular, std::min(first_order, second_order));
}

// Self pairs. In a's frame, a is a still sphere obstacle and b a body moved by the transforms
// between them only: its speed and turn rate count those joints alone, and the bounds above apply.
// A b that does not move in a's frame (every joint between them turns about an axis through its
// centre: the ur5e's wrist-2 sphere seen from the forearm) has a constant distance to a, so its
// bounds are 0 but for the spread: the lever bound would count the rotations' distance from their
// origins (0.42 m/s for that pair, whose 7.6 mm gap a padding of ~2 cm then closed at most time steps).
BodyBounds relative_bounds(const Arm& arm, const CollisionBody& a, const CollisionBody& b) {
  const double spread = fixed_point_spread(arm, b, a.frame);
  if (std::isfinite(spread)) return {0.0, 0.0, 0.0, 2.0 * spread};
  return {self_pair_speed_bound(arm, a, b), turn_rate_from(arm, b, a.frame),
          prismatic_rate_from(arm, b, a.frame, [&](int joint) { return max_speed(arm, joint); })};
}

Obstacle as_obstacle(const CollisionBody& a) {
  Obstacle o;
  o.radius_m = a.radius_m;
  return o;
}

}  // namespace

double first_sample_clearance(const Arm& arm, const CollisionBody& body, const Obstacle& obstacle, double tau_s,
                              double margin_m, double d0_m) {
  return first_sample_with(bounds_of(arm, body), body, obstacle, tau_s, margin_m, d0_m);
}

double self_pair_padding(const Arm& arm, const CollisionBody& a, const CollisionBody& b, double tau_s) {
  return padding_with(relative_bounds(arm, a, b), b, as_obstacle(a), tau_s);
}

double self_pair_first_sample_clearance(const Arm& arm, const CollisionBody& a, const CollisionBody& b,
                                        double tau_s, double margin_m, double d0_m) {
  return first_sample_with(relative_bounds(arm, a, b), b, as_obstacle(a), tau_s, margin_m, d0_m);
}

double automatic_padding_limit(double start_clearance_m, double margin_m) {
  return std::min(kAutoSubstepPaddingM, std::max(0.0, (start_clearance_m - margin_m) / 2.0));
}

int substeps_for(const Problem& problem) {
  const CollisionSettings& c = problem.collision;
  if (!c.continuous) return 0;
  if (c.substeps > 0) return c.substeps;
  // The fewest samples that are enough for every pair: a pair's padding shrinks as its samples
  // get closer (both bounds grow with the spacing), so each pair only needs trying from the count
  // the pairs before it needed (pairs + samples evaluations, not pairs x samples: a fifth of
  // parsing a request went here).
  int m = 1;
  for (const CollisionBody& body : collision_bodies(problem.arm, c.model)) {
    const BodyBounds b = bounds_of(problem.arm, body);
    for (const Obstacle& o : problem.obstacles)
      while (m < kMaxSubsteps && padding_with(b, body, o, problem.dt_s / m) > kAutoSubstepPaddingM) ++m;
  }
  const std::vector<CollisionBody> bodies = collision_bodies(problem.arm, c.model);
  for (const SelfPair& pair : self_collision_pairs(problem)) {
    const CollisionBody& a = bodies[static_cast<size_t>(pair.a)];
    const CollisionBody& b = bodies[static_cast<size_t>(pair.b)];
    // A pair that can never come within its padding needs no samples (nor rows).
    const BodyBounds relative = relative_bounds(problem.arm, a, b);
    const Obstacle sphere_a = as_obstacle(a);
    if (self_pair_closest(problem.arm, a, b) > padding_with(relative, b, sphere_a, problem.dt_s / m)) continue;
    while (m < kMaxSubsteps && padding_with(relative, b, sphere_a, problem.dt_s / m) > kAutoSubstepPaddingM) ++m;
  }
  return m;
}

StepMotionBounds step_motion_bounds(const Arm& arm, const CollisionBody& body, const JointVector& dq,
                                    int from_transform) {
  const auto rate = [&](int joint) { return std::abs(dq[joint]); };
  const double travel = body_travel_bound(arm, body, dq, from_transform);
  double turning = 0.0;
  for (int i = from_transform; i < body.frame; ++i) {
    const ElementaryTransform& t = arm.chain.transforms[static_cast<size_t>(i)];
    if (t.kind == ElementaryTransform::Kind::rotation && t.joint >= 0) turning += rate(t.joint);
  }
  const double sliding = prismatic_rate_from(arm, body, from_transform, rate);
  return {travel, travel > 0.0 ? turning * (travel + sliding) / travel : 0.0};
}

// The clearance is the obstacle's signed distance of the centre less the body's radius; along the
// step its second derivative is at most |p''| + |p'|^2 / D (the Hessian of the distance from a
// point, or from a convex set outside it, is at most 1/D; a plane's is 0), so it lies above its
// chord less K length^2 / 8. Inside a box (D <= 0 possible) the signed distance has convex kinks:
// the first-order bound alone.
double step_clearance_lower_bound(const Obstacle& obstacle, double body_radius_m, const StepMotionBounds& bounds,
                                  double d_lo_m, double d_hi_m, double length) {
  const double travel = bounds.travel_m;
  const double first_order = 0.5 * (d_lo_m + d_hi_m - travel * length);
  double curvature = bounds.turn * travel;
  if (obstacle.kind != Obstacle::Kind::plane) {
    const double nearest = (obstacle.kind == Obstacle::Kind::sphere ? obstacle.radius_m : 0.0) + body_radius_m +
                           std::min(d_lo_m, d_hi_m) - 0.5 * travel * length;
    if (!(nearest > 0.0)) return first_order;
    curvature += travel * travel / nearest;
  }
  return std::max(first_order, std::min(d_lo_m, d_hi_m) - curvature * length * length / 8.0);
}

namespace {

// Samples per step of the dense pass; minima are then refined by golden-section search.
constexpr int kDenseSamples = 64;

// Pairs of things whose clearance a motion keeps: a body and an obstacle, or two of the arm's spheres.
// distance(pair, positions) takes the bodies' centres at one configuration; travels(dq, out) bounds how far
// each pair's clearance can change over a step whose joints change by dq (a clearance is
// 1-Lipschitz in the centres, so this is at most how far a centre moves relative to the other).
// lower_bound(pair, d_lo, d_hi, length, travel, turn) bounds the pair's clearance from below over
// a fraction `length` of a step whose ends have clearances d_lo and d_hi (travel, turn: the step's
// bounds for the pair). slack_m: how far the reported minimum may lie above the true one.
struct ObstaclePairs {
  static constexpr double slack_m = 0.0;
  const Problem& problem;
  const std::vector<CollisionBody>& bodies;
  size_t count() const { return bodies.size() * problem.obstacles.size(); }
  double distance(size_t pair, const Eigen::Vector3d* positions) const {
    const size_t body = pair / problem.obstacles.size();
    return signed_distance(problem.obstacles[pair % problem.obstacles.size()], positions[body]) - bodies[body].radius_m;
  }
  void travels(const JointVector& dq, std::vector<double>& out, std::vector<double>& turn) const {
    out.resize(count());
    turn.resize(count());
    for (size_t body = 0; body < bodies.size(); ++body) {
      const StepMotionBounds b = step_motion_bounds(problem.arm, bodies[body], dq);
      for (size_t o = 0; o < problem.obstacles.size(); ++o) {
        out[body * problem.obstacles.size() + o] = b.travel_m;
        turn[body * problem.obstacles.size() + o] = b.turn;
      }
    }
  }
  double lower_bound(size_t pair, double d_lo, double d_hi, double length, double travel, double turn) const {
    return step_clearance_lower_bound(problem.obstacles[pair % problem.obstacles.size()],
                                      bodies[pair / problem.obstacles.size()].radius_m, {travel, turn}, d_lo, d_hi,
                                      length);
  }
};

// Some pairs keep one distance whatever the joints between them do (both centres on those joints'
// axes: the Panda's shoulder top and elbow): the first-order bound never rules an interval of such a
// pair out, and each of its grid cells would be refined. The second-order bound, within slack_m
// (0.01 mm, inside the 0.1 mm the minimum is reported to), does.
struct SpherePairs {
  static constexpr double slack_m = kSelfClearanceSlackM;
  const Problem& problem;
  const std::vector<CollisionBody>& bodies;
  const std::vector<SelfPair>& pairs;
  size_t count() const { return pairs.size(); }
  double distance(size_t pair, const Eigen::Vector3d* positions) const {
    const size_t a = static_cast<size_t>(pairs[pair].a), b = static_cast<size_t>(pairs[pair].b);
    return (positions[a] - positions[b]).norm() - bodies[a].radius_m - bodies[b].radius_m;
  }
  // turn: the rotations' |dq| between the two frames, times (travel + the prismatic joints' |dq|
  // there) over travel, so that turn * travel is collision.hpp's acceleration bound w (v + p).
  void travels(const JointVector& dq, std::vector<double>& out, std::vector<double>& turn) const {
    out.resize(count());
    turn.resize(count());
    for (size_t p = 0; p < pairs.size(); ++p) {
      const CollisionBody& a = bodies[static_cast<size_t>(pairs[p].a)];
      const StepMotionBounds m = step_motion_bounds(problem.arm, bodies[static_cast<size_t>(pairs[p].b)], dq, a.frame);
      out[p] = m.travel_m;
      turn[p] = m.turn;
    }
  }
  // In a's frame b's centre moves at most travel per step and accelerates at most turn * travel, so
  // the distance between the centres, D >= D_min > 0 over the interval, has
  // |D''| <= turn travel + travel^2 / D_min (the curvature bound of collision.hpp's second-order
  // padding) and lies above the chord less K length^2 / 8.
  double lower_bound(size_t pair, double d_lo, double d_hi, double length, double travel, double turn) const {
    const double first_order = 0.5 * (d_lo + d_hi - travel * length);
    const double radii = bodies[static_cast<size_t>(pairs[pair].a)].radius_m + bodies[static_cast<size_t>(pairs[pair].b)].radius_m;
    const double nearest = radii + std::min(d_lo, d_hi) - 0.5 * travel * length;
    if (!(nearest > 0.0)) return first_order;
    const double curvature = turn * travel + travel * travel / nearest;
    return std::max(first_order, std::min(d_lo, d_hi) - curvature * length * length / 8.0);
  }
};

void body_positions(const Problem& problem, const std::vector<CollisionBody>& bodies, const JointVector& q,
                    ChainPoses& poses, Eigen::Vector3d* out) {
  walk_chain_poses(problem.arm.chain, q, poses);
  for (size_t j = 0; j < bodies.size(); ++j) out[j] = point_position(poses, bodies[j].frame, bodies[j].center_m);
}

struct MotionMinimum {
  double value_m = std::numeric_limits<double>::infinity();
  int step = 0;
  double s = 1.0;
  size_t pair = 0;
};

// The smallest clearance of any pair at the states 1..K (continuous false), or along the whole
// motion: samples of a step on a grid of kDenseSamples, then a golden-section refinement around each
// grid cell that could still undercut the best value. A pair's clearance changes by at most
// `travel` over a step (over a fraction f of it, f travel), so between grid points s_lo < s_hi it
// stays above (d_lo + d_hi - travel (s_hi - s_lo)) / 2, and where its curvature is bounded above
// the smaller end less K (s_hi - s_lo)^2 / 8 (step_clearance_lower_bound; the pairs' lower_bound):
// intervals that cannot undercut the best are skipped. Exact bounds, so what is skipped never
// holds the minimum (a K = 1000 plan with 392 pairs: 2.1 s to 0.03 s with the first-order bound;
// the second-order one took the seed's plan from 14.4 M instructions to 1.5 M;
// tests/solver/collision_test.cpp holds it to dense sampling and the bound to tightness).
template <class Pairs>
MotionMinimum minimum_along_motion(const Problem& problem, const std::vector<CollisionBody>& bodies,
                                   const std::vector<std::vector<double>>& joints, bool continuous, const Pairs& pairs) {
  MotionMinimum best;
  ChainPoses poses;
  const int steps = static_cast<int>(joints.size()) - 1;
  const size_t count = pairs.count();
  std::vector<Eigen::Vector3d> position((static_cast<size_t>(kDenseSamples) + 1) * bodies.size());
  if (!continuous) {
    for (int k = 0; k < steps; ++k) {
      body_positions(problem, bodies, as_joint_vector(joints[static_cast<size_t>(k + 1)]), poses, position.data());
      for (size_t p = 0; p < count; ++p)
        if (const double d = pairs.distance(p, position.data()); d < best.value_m) best = {d, k, 1.0, p};
    }
    return best;
  }
  struct Candidate {
    double value;
    int step, sample;
    size_t pair;
  };
  std::vector<Candidate> candidates;
  std::vector<double> at_steps(static_cast<size_t>(steps + 1) * count);
  for (int k = 0; k <= steps; ++k) {
    body_positions(problem, bodies, as_joint_vector(joints[static_cast<size_t>(k)]), poses, position.data());
    for (size_t p = 0; p < count; ++p) {
      const double d = at_steps[static_cast<size_t>(k) * count + p] = pairs.distance(p, position.data());
      if (d < best.value_m) best = {d, std::max(k - 1, 0), k == 0 ? 0.0 : 1.0, p};
    }
  }
  // Per step, branch and bound on the dyadic grid of kDenseSamples: an interval of a pair whose
  // lower bound (the pairs' lower_bound: first or second order) cannot undercut the best is dropped, else halved
  // (its midpoint's distance computed); a near interval of one grid cell becomes a candidate.
  // Grid points are walked once per step, on first use, for every body.
  std::vector<double> travel, turn;
  std::vector<char> walked(static_cast<size_t>(kDenseSamples) + 1);
  struct Interval {
    size_t pair;
    int lo, hi;
    double d_lo, d_hi;
  };
  std::vector<Interval> work;
  for (int k = 0; k < steps; ++k) {
    const JointVector a = as_joint_vector(joints[static_cast<size_t>(k)]);
    const JointVector b = as_joint_vector(joints[static_cast<size_t>(k + 1)]);
    pairs.travels(b - a, travel, turn);
    std::fill(walked.begin(), walked.end(), 0);
    work.clear();
    for (size_t p = 0; p < count; ++p)
      work.push_back({p, 0, kDenseSamples, at_steps[static_cast<size_t>(k) * count + p], at_steps[static_cast<size_t>(k + 1) * count + p]});
    auto distance_at = [&](size_t pair, int i) {
      Eigen::Vector3d* at = position.data() + static_cast<size_t>(i) * bodies.size();
      if (!walked[static_cast<size_t>(i)]) {
        body_positions(problem, bodies, a + (static_cast<double>(i) / kDenseSamples) * (b - a), poses, at);
        walked[static_cast<size_t>(i)] = 1;
      }
      return pairs.distance(pair, at);
    };
    while (!work.empty()) {
      const Interval v = work.back();
      work.pop_back();
      const double length = static_cast<double>(v.hi - v.lo) / kDenseSamples;
      if (pairs.lower_bound(v.pair, v.d_lo, v.d_hi, length, travel[v.pair], turn[v.pair]) >= best.value_m - Pairs::slack_m)
        continue;
      if (v.hi - v.lo == 1) {
        const bool low_first = v.d_lo <= v.d_hi;
        candidates.push_back({low_first ? v.d_lo : v.d_hi, k, low_first ? v.lo : v.hi, v.pair});
        continue;
      }
      const int mid = (v.lo + v.hi) / 2;
      const double d = distance_at(v.pair, mid);
      if (d < best.value_m) best = {d, k, static_cast<double>(mid) / kDenseSamples, v.pair};
      work.push_back({v.pair, mid, v.hi, d, v.d_hi});
      work.push_back({v.pair, v.lo, mid, v.d_lo, d});
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) { return x.value < y.value; });
  std::vector<Eigen::Vector3d> refined(bodies.size());
  for (const Candidate& c : candidates) {
    const JointVector a = as_joint_vector(joints[static_cast<size_t>(c.step)]);
    const JointVector b = as_joint_vector(joints[static_cast<size_t>(c.step + 1)]);
    pairs.travels(b - a, travel, turn);
    if (c.value - travel[c.pair] / kDenseSamples >= best.value_m - Pairs::slack_m) continue;
    auto f = [&](double s) {
      body_positions(problem, bodies, a + s * (b - a), poses, refined.data());
      return pairs.distance(c.pair, refined.data());
    };
    double lo = std::max(0.0, (c.sample - 1.0) / kDenseSamples), hi = std::min(1.0, (c.sample + 1.0) / kDenseSamples);
    constexpr double kGolden = 0.6180339887498949;
    double x1 = hi - kGolden * (hi - lo), x2 = lo + kGolden * (hi - lo);
    double f1 = f(x1), f2 = f(x2);
    while (hi - lo > 1e-7) {
      if (f1 < f2) {
        hi = x2, x2 = x1, f2 = f1;
        x1 = hi - kGolden * (hi - lo);
        f1 = f(x1);
      } else {
        lo = x1, x1 = x2, f1 = f2;
        x2 = lo + kGolden * (hi - lo);
        f2 = f(x2);
      }
    }
    const double s = f1 < f2 ? x1 : x2, d_min = std::min(f1, f2);
    if (d_min < best.value_m) best = {d_min, c.step, s, c.pair};
  }
  return best;
}

}  // namespace

std::optional<Clearance> configuration_clearance(const Problem& problem, const std::vector<double>& q) {
  if (problem.obstacles.empty()) return std::nullopt;
  const std::vector<CollisionBody> bodies = collision_bodies(problem.arm, problem.collision.model);
  if (bodies.empty()) return std::nullopt;
  const std::vector<std::vector<double>> still = {q, q};
  const MotionMinimum m = minimum_along_motion(problem, bodies, still, false, ObstaclePairs{problem, bodies});
  const size_t obstacles = problem.obstacles.size();
  return Clearance{m.value_m, {0, 0.0, bodies[m.pair / obstacles].sphere, static_cast<int>(m.pair % obstacles)}};
}

std::optional<Clearance> motion_clearance(const Problem& problem, const std::vector<std::vector<double>>& joints) {
  if (problem.obstacles.empty() || joints.size() < 2) return std::nullopt;
  const std::vector<CollisionBody> bodies = collision_bodies(problem.arm, problem.collision.model);
  if (bodies.empty()) return std::nullopt;
  const MotionMinimum m =
      minimum_along_motion(problem, bodies, joints, problem.collision.continuous, ObstaclePairs{problem, bodies});
  const size_t obstacles = problem.obstacles.size();
  return Clearance{m.value_m, {m.step, m.s, bodies[m.pair / obstacles].sphere, static_cast<int>(m.pair % obstacles)}};
}

std::optional<SelfClearance> configuration_self_clearance(const Problem& problem, const std::vector<double>& q) {
  return motion_self_clearance(problem, {q, q}, false);
}

std::optional<SelfClearance> motion_self_clearance(const Problem& problem, const std::vector<std::vector<double>>& joints) {
  return motion_self_clearance(problem, joints, problem.collision.continuous);
}

std::optional<SelfClearance> motion_self_clearance(const Problem& problem, const std::vector<std::vector<double>>& joints,
                                                   bool continuous) {
  const std::vector<SelfPair> pairs = self_collision_pairs(problem);
  if (pairs.empty() || joints.size() < 2) return std::nullopt;
  const std::vector<CollisionBody> bodies = collision_bodies(problem.arm, problem.collision.model);
  const MotionMinimum m = minimum_along_motion(problem, bodies, joints, continuous, SpherePairs{problem, bodies, pairs});
  return SelfClearance{m.value_m, {m.step, m.s, pairs[m.pair].a, pairs[m.pair].b}};
}

}  // namespace armplan
