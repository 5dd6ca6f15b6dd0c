#include "common/plan_checks.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <sstream>

#include "armplan/solver/collision.hpp"

namespace armplan::testing {
namespace {

constexpr double kTol = 1e-6;

Eigen::Vector3d axis_vector(Axis a) {
  return a == Axis::x ? Eigen::Vector3d::UnitX() : a == Axis::y ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ();
}

template <typename... Args>
std::string say(Args&&... args) {
  std::ostringstream s;
  (s << ... << args);
  return s.str();
}

// Signed distance to an obstacle, written apart from the solver's (quaternion rotation, no
// smoothing).
double reference_distance(const Obstacle& o, const Eigen::Vector3d& p) {
  switch (o.kind) {
    case Obstacle::Kind::sphere: return (p - o.center_m).norm() - o.radius_m;
    case Obstacle::Kind::plane: return o.normal.normalized().dot(p - o.center_m);
    case Obstacle::Kind::box: {
      const Eigen::Vector3d u = o.orientation.conjugate() * (p - o.center_m);
      double outside = 0.0, inside = -INFINITY;
      for (int a = 0; a < 3; ++a) {
        const double d = std::abs(u[a]) - 0.5 * o.size_m[a];
        outside += d > 0 ? d * d : 0.0;
        inside = std::max(inside, d);
      }
      return std::sqrt(outside) + std::min(inside, 0.0);
    }
  }
  return 0.0;
}

}  // namespace

Eigen::Vector3d reference_point(const KinematicChain& chain, int frame, const Eigen::Vector3d& local,
                                const std::vector<double>& q) {
  KinematicChain prefix;
  prefix.joint_count = chain.joint_count;
  prefix.transforms.assign(chain.transforms.begin(), chain.transforms.begin() + frame);
  for (Axis a : {Axis::x, Axis::y, Axis::z}) {
    ElementaryTransform t;
    t.axis = a;
    t.value_m = local[a == Axis::x ? 0 : a == Axis::y ? 1 : 2];
    prefix.transforms.push_back(t);
  }
  return reference_position(prefix, q);
}

namespace {

// Calls f(q) at every sample of the motion under the collision setting: the states 1..K, or
// samples_per_step + 1 points of every step (joints linear in t) when continuous.
template <class F>
void for_each_motion_sample(const Problem& p, const std::vector<std::vector<double>>& joints, int samples_per_step, F&& f) {
  const int samples = p.collision.continuous ? samples_per_step : 1;
  for (size_t k = 0; k + 1 < joints.size(); ++k) {
    for (int i = p.collision.continuous ? 0 : 1; i <= samples; ++i) {
      const double s = static_cast<double>(i) / samples;
      std::vector<double> q(joints[k].size());
      for (size_t j = 0; j < q.size(); ++j) q[j] = joints[k][j] + s * (joints[k + 1][j] - joints[k][j]);
      f(q);
    }
  }
}

}  // namespace

std::optional<double> reference_clearance(const Problem& p, const std::vector<std::vector<double>>& joints,
                                          int samples_per_step) {
  if (p.obstacles.empty() || joints.size() < 2) return std::nullopt;
  struct Body {
    int frame;
    Eigen::Vector3d local;
    double radius;
  };
  std::vector<Body> bodies;
  if (p.collision.model == CollisionModel::end_effector) {
    bodies.push_back({static_cast<int>(p.arm.chain.transforms.size()), Eigen::Vector3d::Zero(), 0.0});
  } else {
    for (const CollisionSphere& s : p.arm.collision_spheres) bodies.push_back({s.frame, s.center_m, s.radius_m});
  }
  double best = INFINITY;
  for_each_motion_sample(p, joints, samples_per_step, [&](const std::vector<double>& q) {
    for (const Body& b : bodies) {
      const Eigen::Vector3d c = reference_point(p.arm.chain, b.frame, b.local, q);
      for (const Obstacle& o : p.obstacles) best = std::min(best, reference_distance(o, c) - b.radius);
    }
  });
  return best;
}

std::optional<double> reference_self_clearance(const Problem& p, const std::vector<std::vector<double>>& joints,
                                               int samples_per_step) {
  if (!p.collision.self_collision || p.collision.model != CollisionModel::arm || joints.size() < 2) return std::nullopt;
  const std::vector<CollisionSphere>& spheres = p.arm.collision_spheres;
  // The link of a frame: the joint-driven transforms before it.
  const auto link_of = [&](int frame) {
    int link = 0;
    for (int i = 0; i < frame; ++i) link += p.arm.chain.transforms[static_cast<size_t>(i)].joint >= 0 ? 1 : 0;
    return link;
  };
  std::vector<int> link(spheres.size());
  std::vector<int> carrying;  // links with spheres, ascending
  for (size_t i = 0; i < spheres.size(); ++i) {
    link[i] = link_of(spheres[i].frame);
    carrying.push_back(link[i]);
  }
  std::sort(carrying.begin(), carrying.end());
  carrying.erase(std::unique(carrying.begin(), carrying.end()), carrying.end());
  const auto rank = [&](int l) { return std::lower_bound(carrying.begin(), carrying.end(), l) - carrying.begin(); };
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t a = 0; a < spheres.size(); ++a) {
    for (size_t b = a + 1; b < spheres.size(); ++b) {
      if (std::abs(rank(link[a]) - rank(link[b])) < 2) continue;
      bool ignored = false;
      for (const std::array<int, 2>& g : p.arm.self_collision_ignore)
        ignored = ignored || (g[0] == link[a] && g[1] == link[b]) || (g[0] == link[b] && g[1] == link[a]);
      if (!ignored) pairs.emplace_back(a, b);
    }
  }
  if (pairs.empty()) return std::nullopt;
  double best = INFINITY;
  std::vector<Eigen::Vector3d> centre(spheres.size());
  for_each_motion_sample(p, joints, samples_per_step, [&](const std::vector<double>& q) {
    for (size_t a = 0; a < spheres.size(); ++a) centre[a] = reference_point(p.arm.chain, spheres[a].frame, spheres[a].center_m, q);
    for (const auto& [a, b] : pairs)
      best = std::min(best, (centre[a] - centre[b]).norm() - spheres[a].radius_m - spheres[b].radius_m);
  });
  return best;
}

Eigen::Vector3d reference_position(const KinematicChain& chain, const std::vector<double>& q) {
  return reference_pose(chain, q).block<3, 1>(0, 3);
}

Eigen::Matrix4d reference_pose(const KinematicChain& chain, const std::vector<double>& q) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (const ElementaryTransform& t : chain.transforms) {
    Eigen::Matrix4d f = Eigen::Matrix4d::Identity();
    if (t.kind == ElementaryTransform::Kind::translation) {
      const double length = t.value_m + (t.joint >= 0 ? t.sign * q[static_cast<size_t>(t.joint)] : 0.0);
      f.block<3, 1>(0, 3) = axis_vector(t.axis) * length;
    } else {
      const double angle = t.offset_rad + (t.joint >= 0 ? t.sign * q[static_cast<size_t>(t.joint)] : 0.0);
      f.block<3, 3>(0, 0) = Eigen::AngleAxisd(angle, axis_vector(t.axis)).toRotationMatrix();
    }
    m = m * f;
  }
  return m;
}

double reference_orientation_error(const KinematicChain& chain, const std::vector<double>& q,
                                   const Eigen::Quaterniond& target) {
  const Eigen::Quaterniond now(Eigen::Matrix3d(reference_pose(chain, q).block<3, 3>(0, 0)));
  return 2.0 * std::acos(std::min(1.0, std::abs(now.normalized().dot(target.normalized()))));
}

std::vector<std::string> plan_violations(const PlanRequest& request, const PlanResult& r) {
  std::vector<std::string> bad;
  const Problem& p = request.problem;
  const size_t n = p.start_rad.size();
  const size_t steps = r.controls_rad_s.size();
  if (!is_plan(r.status)) bad.push_back(say("status ", to_string(r.status), " is not a plan"));
  if (r.steps != static_cast<int>(steps)) bad.push_back(say("steps ", r.steps, " but ", steps, " controls"));
  if (r.joints_rad.size() != steps + 1 || r.end_effector_m.size() != steps + 1 ||
      r.distance_to_target_m.size() != steps + 1)
    return bad.push_back("trajectory arrays have the wrong length"), bad;
  if (request.method == Method::direct &&
      static_cast<int>(steps) != direct_horizon_steps(request.direct.terminal_time_s, p.dt_s))
    bad.push_back(say("direct plan has ", steps, " controls"));
  if (request.method == Method::mpc && static_cast<int>(steps) > request.mpc.max_steps)
    bad.push_back("mpc applied more than max_steps controls");
  for (size_t j = 0; j < n; ++j)
    if (r.joints_rad[0][j] != p.start_rad[j]) bad.push_back("joints[0] is not the start");
  double cost = 0.0;
  const auto& Q = p.weights.Q;
  for (size_t k = 0; k <= steps; ++k) {
    const std::vector<double>& x = r.joints_rad[k];
    if (x.size() != n) return bad.push_back("joint row of the wrong size"), bad;
    for (size_t j = 0; j < n; ++j) {
      if (x[j] > p.arm.joint_max_rad[j] + kTol || x[j] < p.arm.joint_min_rad[j] - kTol)
        bad.push_back(say("joint ", j, " leaves its limits at state ", k, ": ", x[j]));
    }
    const Eigen::Vector3d t = reference_position(p.arm.chain, x);
    if ((t - r.end_effector_m[k]).norm() > kTol) bad.push_back(say("end_effector[", k, "] is not FK(joints)"));
    const Eigen::Vector3d e = t - p.target_m;
    if (std::abs(e.norm() - r.distance_to_target_m[k]) > kTol) bad.push_back(say("distance_to_target[", k, "] wrong"));
    // With a pose target: the angle to the target orientation, and its cost 2 (1 - cos theta).
    double orientation = 0.0;
    if (p.target_orientation) {
      const double theta = reference_orientation_error(p.arm.chain, x, *p.target_orientation);
      orientation = 2.0 * (1.0 - std::cos(theta));
      if (r.orientation_error_rad.size() != steps + 1 || std::abs(r.orientation_error_rad[k] - theta) > 1e-7)
        bad.push_back(say("orientation_error[", k, "] does not recompute (", theta, ")"));
    }
    if (k < steps) {
      const std::vector<double>& a = r.controls_rad_s[k];
      double stage = 0.0;
      for (int m = 0; m < 3; ++m) stage += Q[static_cast<size_t>(m)] * e[m] * e[m];
      for (size_t j = 0; j < n; ++j) {
        if (a[j] > p.arm.velocity_max_rad_s[j] + kTol || a[j] < p.arm.velocity_min_rad_s[j] - kTol)
          bad.push_back(say("velocity of joint ", j, " out of limits at step ", k));
        if (std::abs(r.joints_rad[k + 1][j] - x[j] - p.dt_s * a[j]) > 1e-12)
          bad.push_back(say("dynamics broken at step ", k));
        // Acceleration limits: from rest before the first control.
        if (!p.arm.acceleration_max_rad_s2.empty()) {
          const double before = k > 0 ? r.controls_rad_s[k - 1][j] : 0.0;
          if (std::abs(a[j] - before) > p.arm.acceleration_max_rad_s2[j] * p.dt_s + kTol)
            bad.push_back(say("acceleration of joint ", j, " out of limits at step ", k, ": ", (a[j] - before) / p.dt_s));
        }
        stage += (p.weights.R.empty() ? 1.0 : p.weights.R[j]) * a[j] * a[j];
      }
      cost += p.dt_s * (stage + p.weights.orientation * orientation);
    } else if (request.method == Method::direct) {
      for (int m = 0; m < 3; ++m) cost += p.weights.Q_terminal[static_cast<size_t>(m)] * e[m] * e[m];
      cost += p.weights.orientation_terminal * orientation;
    }
  }
  if (std::abs(r.final_distance_m - r.distance_to_target_m.back()) > 0) bad.push_back("final_distance is not the last distance");
  // (The orientation cost is recomputed through an arccos: 1e-7 relative, not 1e-9.)
  const double cost_room = p.target_orientation ? 1e-7 : 1e-9;
  if (std::abs(cost - r.cost) > cost_room * std::max(1.0, std::abs(cost))) bad.push_back(say("cost ", r.cost, " recomputes to ", cost));
  if (p.target_orientation.has_value() != r.final_orientation_error_rad.has_value() ||
      (r.final_orientation_error_rad && *r.final_orientation_error_rad != r.orientation_error_rad.back()))
    bad.push_back("final_orientation_error is not the last orientation error");
  // Clearance along the motion as the request defines it, densely sampled: never inside, and the
  // reported figure is the motion's minimum (which the samples can only overestimate, slightly).
  const std::optional<double> clearance = reference_clearance(p, r.joints_rad, 128);
  if (!clearance) {
    if (r.min_clearance_m) bad.push_back("min_clearance reported without obstacles");
  } else {
    if (*clearance < -1e-7) bad.push_back(say("the motion enters an obstacle by ", -*clearance, " m"));
    const double room = p.collision.continuous ? 1e-4 : kTol;
    if (!r.min_clearance_m || *r.min_clearance_m > *clearance + 1e-9 || *r.min_clearance_m < *clearance - room)
      bad.push_back(say("min_clearance ", r.min_clearance_m.value_or(NAN), " does not recompute (", *clearance, ")"));
  }
  // The same for the arm's own spheres.
  const std::optional<double> self_clearance = reference_self_clearance(p, r.joints_rad, 128);
  if (!self_clearance) {
    if (r.min_self_clearance_m) bad.push_back("min_self_clearance reported without sphere pairs to check");
  } else {
    if (*self_clearance < -1e-7) bad.push_back(say("the arm runs into itself by ", -*self_clearance, " m"));
    const double room = p.collision.continuous ? 1e-4 : kTol;
    if (!r.min_self_clearance_m || *r.min_self_clearance_m > *self_clearance + kSelfClearanceSlackM + 1e-9 ||
        *r.min_self_clearance_m < *self_clearance - room)
      bad.push_back(say("min_self_clearance ", r.min_self_clearance_m.value_or(NAN), " does not recompute (",
                        *self_clearance, ")"));
  }
  if (request.method == Method::mpc) {
    const bool reached = r.final_distance_m < request.mpc.stop_distance_m &&
                         (!p.target_orientation || *r.final_orientation_error_rad < request.mpc.stop_angle_rad);
    if (reached != r.reached) bad.push_back("reached disagrees with the final distance");
    if (r.status != (reached ? PlanStatus::reached : PlanStatus::step_limit)) bad.push_back("mpc status disagrees with reached");
    if (!reached && static_cast<int>(steps) != request.mpc.max_steps) bad.push_back("mpc stopped early without reaching");
    if (r.step_iterations.size() != steps || r.step_solve_ms.size() != steps) bad.push_back("per-step statistics missing");
  }
  return bad;
}

bool bitwise_equal(const std::vector<std::vector<double>>& a, const std::vector<std::vector<double>>& b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i].size() != b[i].size() || std::memcmp(a[i].data(), b[i].data(), a[i].size() * sizeof(double)) != 0)
      return false;
  return true;
}

}  // namespace armplan::testing
