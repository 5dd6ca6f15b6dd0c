#include "clearance_rows.hpp"

#include <algorithm>

namespace armplan::detail {

ClearanceRows make_clearance_rows(const Problem& problem, double margin_m) {
  ClearanceRows rows;
  rows.bodies = collision_bodies(problem.arm, problem.collision.model);
  rows.continuous = problem.collision.continuous;
  rows.substeps = substeps_for(problem);
  rows.samples_per_step = rows.continuous ? rows.substeps : 1;
  rows.margin_m = margin_m;
  rows.dt_s = problem.dt_s;
  for (const CollisionBody& b : rows.bodies) {
    const double speed = body_speed_bound(problem.arm, b);
    rows.speed_m_s.push_back(speed);
    rows.padding_m.push_back(rows.continuous ? speed * problem.dt_s / (2.0 * rows.substeps) : 0.0);
  }
  for (size_t b = 0; b < rows.bodies.size(); ++b) {
    const BodyReach reach = body_reach(problem.arm, rows.bodies[b]);
    for (size_t o = 0; o < problem.obstacles.size(); ++o) {
      // Nothing within reach of the anchor comes closer than this (a signed distance is 1-Lipschitz).
      const double closest = signed_distance(problem.obstacles[o], reach.anchor_m) - reach.reach_m - rows.bodies[b].radius_m;
      if (closest > margin_m + rows.padding_m[b] + 1e-9) continue;
      rows.pairs.push_back({static_cast<int>(b), static_cast<int>(o)});
    }
  }
  return rows;
}

std::vector<double> pair_clearances(const Problem& problem, const ClearanceRows& rows, const std::vector<double>& q) {
  ChainPoses poses;
  walk_chain_poses(problem.arm.chain, Eigen::Map<const Eigen::VectorXd>(q.data(), static_cast<Eigen::Index>(q.size())),
                   poses);
  std::vector<double> out;
  out.reserve(rows.pairs.size());
  for (const ClearancePair& p : rows.pairs) {
    const CollisionBody& b = rows.bodies[static_cast<size_t>(p.body)];
    out.push_back(signed_distance(problem.obstacles[static_cast<size_t>(p.obstacle)],
                                  point_position(poses, b.frame, b.center_m)) -
                  b.radius_m);
  }
  return out;
}

double required_clearance(const ClearanceRows& rows, int pair, int step, int sample,
                          const std::vector<double>& start_clearance) {
  const int body = rows.pairs[static_cast<size_t>(pair)].body;
  const double regular = rows.margin_m + rows.padding_m[static_cast<size_t>(body)];
  if (!rows.continuous || step != 0 || sample != 0) return regular;
  const double tau = rows.dt_s / rows.substeps;
  return std::max(regular, rows.speed_m_s[static_cast<size_t>(body)] * tau + 2.0 * rows.margin_m -
                               start_clearance[static_cast<size_t>(pair)]);
}

}  // namespace armplan::detail
