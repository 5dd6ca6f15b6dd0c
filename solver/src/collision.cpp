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
template <typename Rate>
double lever_weighted_sum(const Arm& arm, const CollisionBody& body, Rate&& rate) {
  Eigen::Vector3d local = body.center_m;  // the centre in frame i + 1, while the chain is rigid
  bool rigid = true;
  double lever = 0.0, sum = 0.0;
  for (int i = body.frame - 1; i >= 0; --i) {
    const ElementaryTransform& t = arm.chain.transforms[static_cast<size_t>(i)];
    const int a = t.axis == Axis::x ? 0 : t.axis == Axis::y ? 1 : 2;
    if (t.kind == ElementaryTransform::Kind::translation) {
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

// How far the body's centre can move while the joints move linearly by dq (any dq, within the
// limits or not).
double body_travel_bound(const Arm& arm, const CollisionBody& body, const JointVector& dq) {
  return lever_weighted_sum(arm, body, [&](int joint) { return std::abs(dq[joint]); });
}

}  // namespace

double body_speed_bound(const Arm& arm, const CollisionBody& body) {
  return lever_weighted_sum(arm, body, [&](int joint) { return max_speed(arm, joint); });
}

BodyReach body_reach(const Arm& arm, const CollisionBody& body) {
  ChainPoses poses;
  walk_chain_poses(arm.chain, JointVector::Zero(arm.joint_count()), poses);
  int first_moving = -1;
  for (int i = 0; i < body.frame; ++i) {
    if (arm.chain.transforms[static_cast<size_t>(i)].joint >= 0) {
      first_moving = i;
      break;
    }
  }
  if (first_moving < 0) return {point_position(poses, body.frame, body.center_m), 0.0};
  double reach = body.center_m.norm();
  for (int i = first_moving + 1; i < body.frame; ++i) {
    const ElementaryTransform& t = arm.chain.transforms[static_cast<size_t>(i)];
    if (t.kind == ElementaryTransform::Kind::translation) reach += std::abs(t.value_m);
  }
  // Everything before the first moving rotation is constant, so its origin is the same at every q.
  return {poses.origin[static_cast<size_t>(first_moving)], reach};
}

double body_turn_rate_bound(const Arm& arm, const CollisionBody& body) {
  double rate = 0.0;
  for (int i = 0; i < body.frame; ++i) {
    const ElementaryTransform& t = arm.chain.transforms[static_cast<size_t>(i)];
    if (t.kind == ElementaryTransform::Kind::rotation && t.joint >= 0) rate += max_speed(arm, t.joint);
  }
  return rate;
}

namespace {

// A body's speed and turn-rate bounds, which depend on the arm only: computed once per body where
// many obstacles or spacings are tried.
struct BodyBounds {
  double speed, turn_rate;
};

BodyBounds bounds_of(const Arm& arm, const CollisionBody& body) {
  return {body_speed_bound(arm, body), body_turn_rate_bound(arm, body)};
}

// K of the second-order bound (collision.hpp), or infinity where the first-order bound must do.
double curvature_bound(const BodyBounds& b, const CollisionBody& body, const Obstacle& obstacle, double tau_s) {
  const double v = b.speed;
  const double acceleration = b.turn_rate * v;
  if (obstacle.kind == Obstacle::Kind::plane) return acceleration;
  const double nearest = (obstacle.kind == Obstacle::Kind::sphere ? obstacle.radius_m : 0.0) + body.radius_m - v * tau_s / 2.0;
  if (!(nearest > 0.0)) return std::numeric_limits<double>::infinity();
  return acceleration + v * v / nearest;
}

double padding_with(const BodyBounds& b, const CollisionBody& body, const Obstacle& obstacle, double tau_s) {
  const double first_order = b.speed * tau_s / 2.0;
  const double second_order = curvature_bound(b, body, obstacle, tau_s) * tau_s * tau_s / 8.0;
  return std::min(first_order, second_order);
}

}  // namespace

double sample_padding(const Arm& arm, const CollisionBody& body, const Obstacle& obstacle, double tau_s) {
  return padding_with(bounds_of(arm, body), body, obstacle, tau_s);
}

double first_sample_clearance(const Arm& arm, const CollisionBody& body, const Obstacle& obstacle, double tau_s,
                              double margin_m, double d0_m) {
  const BodyBounds b = bounds_of(arm, body);
  const double regular = margin_m + padding_with(b, body, obstacle, tau_s);
  const double first_order = b.speed * tau_s + 2.0 * margin_m - d0_m;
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
  return m;
}

namespace {

// Distances of every body to every obstacle at one configuration; calls visit(body, obstacle, d).
template <typename Visit>
void for_each_distance(const Problem& problem, const std::vector<CollisionBody>& bodies, ChainPoses& poses,
                       const JointVector& q, Visit&& visit) {
  walk_chain_poses(problem.arm.chain, q, poses);
  for (size_t b = 0; b < bodies.size(); ++b) {
    const Eigen::Vector3d p = point_position(poses, bodies[b].frame, bodies[b].center_m);
    for (size_t o = 0; o < problem.obstacles.size(); ++o)
      visit(b, o, signed_distance(problem.obstacles[o], p) - bodies[b].radius_m);
  }
}

// Clearance of one body and obstacle at fraction s of the step from a to b.
double pair_clearance_at(const Problem& problem, const CollisionBody& body, const Obstacle& obstacle,
                         const JointVector& a, const JointVector& b, double s, ChainPoses& poses) {
  walk_chain_poses(problem.arm.chain, a + s * (b - a), poses);
  return signed_distance(obstacle, point_position(poses, body.frame, body.center_m)) - body.radius_m;
}

// Samples per step of the dense pass; minima are then refined by golden-section search.
constexpr int kDenseSamples = 64;

}  // namespace

std::optional<Clearance> configuration_clearance(const Problem& problem, const std::vector<double>& q) {
  if (problem.obstacles.empty()) return std::nullopt;
  const std::vector<CollisionBody> bodies = collision_bodies(problem.arm, problem.collision.model);
  if (bodies.empty()) return std::nullopt;
  ChainPoses poses;
  Clearance best;
  best.value_m = std::numeric_limits<double>::infinity();
  for_each_distance(problem, bodies, poses, as_joint_vector(q), [&](size_t b, size_t o, double d) {
    if (d < best.value_m) best = {d, {0, 0.0, bodies[b].sphere, static_cast<int>(o)}};
  });
  return best;
}

std::optional<Clearance> motion_clearance(const Problem& problem, const std::vector<std::vector<double>>& joints) {
  if (problem.obstacles.empty() || joints.size() < 2) return std::nullopt;
  const std::vector<CollisionBody> bodies = collision_bodies(problem.arm, problem.collision.model);
  if (bodies.empty()) return std::nullopt;
  ChainPoses poses;
  Clearance best;
  best.value_m = std::numeric_limits<double>::infinity();
  const int steps = static_cast<int>(joints.size()) - 1;
  if (!problem.collision.continuous) {
    for (int k = 0; k < steps; ++k) {
      for_each_distance(problem, bodies, poses, as_joint_vector(joints[static_cast<size_t>(k + 1)]),
                        [&](size_t b, size_t o, double d) {
                          if (d < best.value_m) best = {d, {k, 1.0, bodies[b].sphere, static_cast<int>(o)}};
                        });
    }
    return best;
  }
  // Samples of a step on a grid of kDenseSamples, then a golden-section refinement around each grid
  // cell that could still undercut the best value. A body's centre moves at most `travel` over a
  // step (the joints' changes times their lever arms; over a fraction f of it, f travel) and a
  // clearance is 1-Lipschitz in it, so between grid points s_lo < s_hi a pair stays above
  // (d_lo + d_hi - travel (s_hi - s_lo)) / 2: intervals that cannot undercut the best are skipped.
  // Exact bounds, so what is skipped never holds the minimum (a K = 1000 plan with 392 pairs: 2.1 s
  // to 0.03 s; the Panda among 10 obstacles, K = 50: most of a plan's time to a few ms;
  // tests/solver/collision_test.cpp holds it to the unskipped search).
  struct Candidate {
    double value;
    int step, sample;
    size_t body, obstacle;
  };
  std::vector<Candidate> candidates;
  const size_t obstacles = problem.obstacles.size(), pairs = bodies.size() * obstacles;
  std::vector<double> at_steps(static_cast<size_t>(steps + 1) * pairs);
  for (int k = 0; k <= steps; ++k)
    for_each_distance(problem, bodies, poses, as_joint_vector(joints[static_cast<size_t>(k)]),
                      [&](size_t body, size_t o, double d) {
                        at_steps[static_cast<size_t>(k) * pairs + body * obstacles + o] = d;
                        if (d < best.value_m)
                          best = {d, {std::max(k - 1, 0), k == 0 ? 0.0 : 1.0, bodies[body].sphere, static_cast<int>(o)}};
                      });
  // Per step, branch and bound on the dyadic grid of kDenseSamples: an interval of a pair whose
  // bound (d_lo + d_hi - travel * length) / 2 cannot undercut the best is dropped, else halved
  // (its midpoint's distance computed); a near interval of one grid cell becomes a candidate.
  // Grid points are walked once per step, on first use, for every body.
  std::vector<double> travel(bodies.size());
  std::vector<char> walked(static_cast<size_t>(kDenseSamples) + 1);
  std::vector<Eigen::Vector3d> position((static_cast<size_t>(kDenseSamples) + 1) * bodies.size());
  struct Interval {
    size_t pair;
    int lo, hi;
    double d_lo, d_hi;
  };
  std::vector<Interval> work;
  for (int k = 0; k < steps; ++k) {
    const JointVector a = as_joint_vector(joints[static_cast<size_t>(k)]);
    const JointVector b = as_joint_vector(joints[static_cast<size_t>(k + 1)]);
    for (size_t body = 0; body < bodies.size(); ++body) travel[body] = body_travel_bound(problem.arm, bodies[body], b - a);
    std::fill(walked.begin(), walked.end(), 0);
    work.clear();
    for (size_t pair = 0; pair < pairs; ++pair) {
      work.push_back({pair, 0, kDenseSamples, at_steps[static_cast<size_t>(k) * pairs + pair],
                      at_steps[static_cast<size_t>(k + 1) * pairs + pair]});
    }
    auto distance_at = [&](size_t pair, int i) {
      const size_t body = pair / obstacles, at = static_cast<size_t>(i) * bodies.size();
      if (!walked[static_cast<size_t>(i)]) {
        walk_chain_poses(problem.arm.chain, a + (static_cast<double>(i) / kDenseSamples) * (b - a), poses);
        for (size_t j = 0; j < bodies.size(); ++j)
          position[at + j] = point_position(poses, bodies[j].frame, bodies[j].center_m);
        walked[static_cast<size_t>(i)] = 1;
      }
      return signed_distance(problem.obstacles[pair % obstacles], position[at + body]) - bodies[body].radius_m;
    };
    while (!work.empty()) {
      const Interval v = work.back();
      work.pop_back();
      const size_t body = v.pair / obstacles, o = v.pair % obstacles;
      const double span = travel[body] * (v.hi - v.lo) / kDenseSamples;
      if (0.5 * (v.d_lo + v.d_hi - span) >= best.value_m) continue;
      if (v.hi - v.lo == 1) {
        const bool low_first = v.d_lo <= v.d_hi;
        candidates.push_back({low_first ? v.d_lo : v.d_hi, k, low_first ? v.lo : v.hi, body, o});
        continue;
      }
      const int mid = (v.lo + v.hi) / 2;
      const double d = distance_at(v.pair, mid);
      if (d < best.value_m) best = {d, {k, static_cast<double>(mid) / kDenseSamples, bodies[body].sphere, static_cast<int>(o)}};
      work.push_back({v.pair, mid, v.hi, d, v.d_hi});
      work.push_back({v.pair, v.lo, mid, v.d_lo, d});
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) { return x.value < y.value; });
  for (const Candidate& c : candidates) {
    const JointVector a = as_joint_vector(joints[static_cast<size_t>(c.step)]);
    const JointVector b = as_joint_vector(joints[static_cast<size_t>(c.step + 1)]);
    if (c.value - body_travel_bound(problem.arm, bodies[c.body], b - a) / kDenseSamples >= best.value_m) continue;
    const CollisionBody& body = bodies[c.body];
    const Obstacle& obstacle = problem.obstacles[c.obstacle];
    auto f = [&](double s) { return pair_clearance_at(problem, body, obstacle, a, b, s, poses); };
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
    if (d_min < best.value_m) best = {d_min, {c.step, s, body.sphere, static_cast<int>(c.obstacle)}};
  }
  return best;
}

}  // namespace armplan
