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
  const double tau = rows.continuous ? problem.dt_s / rows.substeps : 0.0;
  for (size_t b = 0; b < rows.bodies.size(); ++b) {
    const BodyReach reach = body_reach(problem.arm, rows.bodies[b]);
    for (size_t o = 0; o < problem.obstacles.size(); ++o) {
      const double padding = rows.continuous ? sample_padding(problem.arm, rows.bodies[b], problem.obstacles[o], tau) : 0.0;
      // Nothing within reach of the anchor comes closer than this (a signed distance is 1-Lipschitz).
      const double closest = signed_distance(problem.obstacles[o], reach.anchor_m) - reach.reach_m - rows.bodies[b].radius_m;
      if (closest > margin_m + padding + 1e-9) continue;
      rows.pairs.push_back({static_cast<int>(b), static_cast<int>(o)});
      rows.padding_m.push_back(padding);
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

double required_clearance(const Problem& problem, const ClearanceRows& rows, int pair, int step, int sample,
                          const std::vector<double>& start_clearance) {
  const size_t p = static_cast<size_t>(pair);
  if (!rows.continuous || step != 0 || sample != 0) return rows.margin_m + rows.padding_m[p];
  const ClearancePair& which = rows.pairs[p];
  return first_sample_clearance(problem.arm, rows.bodies[static_cast<size_t>(which.body)],
                                problem.obstacles[static_cast<size_t>(which.obstacle)], rows.dt_s / rows.substeps,
                                rows.margin_m, start_clearance[p]);
}

}  // namespace armplan::detail
