#include "clearance_rows.hpp"

#include <algorithm>
#include <functional>

namespace armplan::detail {
namespace {

double padding_of(const Problem& problem, const ClearanceRows& rows, const ClearancePair& pair, double tau_s) {
  const CollisionBody& body = rows.bodies[static_cast<size_t>(pair.body)];
  if (pair.is_self()) return self_pair_padding(problem.arm, body, rows.bodies[static_cast<size_t>(pair.other)], tau_s);
  return sample_padding(problem.arm, body, problem.obstacles[static_cast<size_t>(pair.obstacle)], tau_s);
}

}  // namespace

ClearanceRows make_clearance_rows(const Problem& problem, double margin_m) {
  ClearanceRows rows;
  rows.bodies = collision_bodies(problem.arm, problem.collision.model);
  rows.continuous = problem.collision.continuous;
  rows.substeps = substeps_for(problem);
  rows.samples_per_step = rows.continuous ? rows.substeps : 1;
  rows.margin_m = margin_m;
  rows.dt_s = problem.dt_s;
  const bool automatic = rows.continuous && problem.collision.substeps == 0;
  // Each pair's padding limit (automatic_padding_limit) from its clearance at the start.
  ChainPoses start_poses;
  const bool have_start = static_cast<int>(problem.start_rad.size()) == problem.arm.joint_count();
  if (automatic && have_start)
    walk_chain_poses(problem.arm.chain,
                     Eigen::Map<const Eigen::VectorXd>(problem.start_rad.data(),
                                                       static_cast<Eigen::Index>(problem.start_rad.size())),
                     start_poses);
  const auto padding_limit = [&](const ClearancePair& pair) {
    if (!have_start) return kAutoSubstepPaddingM;
    const CollisionBody& b = rows.bodies[static_cast<size_t>(pair.body)];
    const CollisionBody& other = rows.bodies[static_cast<size_t>(pair.is_self() ? pair.other : pair.body)];
    return automatic_padding_limit(pair_clearance(problem, rows, pair, point_position(start_poses, b.frame, b.center_m),
                                                  point_position(start_poses, other.frame, other.center_m)),
                                   margin_m);
  };
  for (size_t b = 0; b < rows.bodies.size(); ++b) {
    const BodyReach reach = body_reach(problem.arm, rows.bodies[b]);
    for (size_t o = 0; o < problem.obstacles.size(); ++o) {
      const CollisionBody& body = rows.bodies[b];
      const Obstacle& obstacle = problem.obstacles[o];
      int samples = rows.samples_per_step;
      if (automatic) {
        const double limit = padding_limit({static_cast<int>(b), static_cast<int>(o)});
        for (samples = 1; samples < rows.substeps; ++samples)
          if (sample_padding(problem.arm, body, obstacle, problem.dt_s / samples) <= limit) break;
      }
      const double padding = rows.continuous ? sample_padding(problem.arm, body, obstacle, problem.dt_s / samples) : 0.0;
      // Nothing within reach of the anchor comes closer than this (a signed distance is 1-Lipschitz).
      const double closest = signed_distance(obstacle, reach.anchor_m) - reach.reach_m - body.radius_m;
      if (closest > margin_m + padding + 1e-9) continue;
      rows.pairs.push_back({static_cast<int>(b), static_cast<int>(o)});
      rows.padding_m.push_back(padding);
      rows.pair_samples.push_back(samples);
    }
  }
  for (const SelfPair& self : self_collision_pairs(problem)) {
    const ClearancePair pair{self.a, -1, self.b};
    int samples = rows.samples_per_step;
    if (automatic) {
      const double limit = padding_limit(pair);
      for (samples = 1; samples < rows.substeps; ++samples)
        if (padding_of(problem, rows, pair, problem.dt_s / samples) <= limit) break;
    }
    const double padding = rows.continuous ? padding_of(problem, rows, pair, problem.dt_s / samples) : 0.0;
    const double closest = self_pair_closest(problem.arm, rows.bodies[static_cast<size_t>(self.a)],
                                             rows.bodies[static_cast<size_t>(self.b)]);
    if (closest > margin_m + padding + 1e-9) continue;
    rows.pairs.push_back(pair);
    rows.padding_m.push_back(padding);
    rows.pair_samples.push_back(samples);
  }
  if (automatic && !rows.pairs.empty()) {
    // Every pair's samples must be grid points, so a pair takes the smallest divisor of the grid
    // that is at least the count it needs: the grid (from the largest need up to kMaxSampleGrid)
    // is the one with the fewest rows, the smallest of equals (the least common multiple of the
    // needs when that fits, which costs nothing extra).
    std::vector<int> needing(static_cast<size_t>(rows.substeps) + 1, 0);
    for (const int m : rows.pair_samples) ++needing[static_cast<size_t>(m)];
    auto round_up = [](int need, int grid) {
      int d = need;
      while (grid % d != 0) ++d;
      return d;
    };
    int best_grid = rows.substeps;
    long best_rows = -1;
    for (int grid = rows.substeps; grid <= std::max(rows.substeps, kMaxSampleGrid); ++grid) {
      long total = 0;
      for (int m = 1; m <= rows.substeps; ++m) total += static_cast<long>(needing[static_cast<size_t>(m)]) * round_up(m, grid);
      if (best_rows < 0 || total < best_rows) best_rows = total, best_grid = grid;
    }
    for (size_t p = 0; p < rows.pairs.size(); ++p) {
      rows.pair_samples[p] = round_up(rows.pair_samples[p], best_grid);
      rows.padding_m[p] = padding_of(problem, rows, rows.pairs[p], problem.dt_s / rows.pair_samples[p]);
    }
    rows.substeps = rows.samples_per_step = best_grid;
  }
  rows.pairs_at.assign(static_cast<size_t>(rows.samples_per_step), {});
  for (int g = 0; g < rows.samples_per_step; ++g) {
    rows.row_offset.push_back(rows.rows_in_step);
    for (size_t p = 0; p < rows.pairs.size(); ++p) {
      if ((g + 1) % (rows.samples_per_step / rows.pair_samples[p]) != 0) continue;
      rows.pairs_at[static_cast<size_t>(g)].push_back(static_cast<int>(p));
      ++rows.rows_in_step;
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
    const CollisionBody& other = rows.bodies[static_cast<size_t>(p.is_self() ? p.other : p.body)];
    out.push_back(pair_clearance(problem, rows, p, point_position(poses, b.frame, b.center_m),
                                 point_position(poses, other.frame, other.center_m)));
  }
  return out;
}

double pair_clearance(const Problem& problem, const ClearanceRows& rows, const ClearancePair& pair,
                      const Eigen::Vector3d& body_m, const Eigen::Vector3d& other_m) {
  const CollisionBody& b = rows.bodies[static_cast<size_t>(pair.body)];
  if (pair.is_self()) return (body_m - other_m).norm() - b.radius_m - rows.bodies[static_cast<size_t>(pair.other)].radius_m;
  return signed_distance(problem.obstacles[static_cast<size_t>(pair.obstacle)], body_m) - b.radius_m;
}

double required_clearance(const Problem& problem, const ClearanceRows& rows, int pair, int step, int g,
                          const std::vector<double>& start_clearance) {
  const size_t p = static_cast<size_t>(pair);
  if (!rows.continuous || step != 0 || !rows.first_sample(pair, g)) return rows.margin_m + rows.padding_m[p];
  const ClearancePair& which = rows.pairs[p];
  if (which.is_self()) {
    return self_pair_first_sample_clearance(problem.arm, rows.bodies[static_cast<size_t>(which.body)],
                                            rows.bodies[static_cast<size_t>(which.other)],
                                            rows.dt_s / rows.pair_samples[p], rows.margin_m, start_clearance[p]);
  }
  return first_sample_clearance(problem.arm, rows.bodies[static_cast<size_t>(which.body)],
                                problem.obstacles[static_cast<size_t>(which.obstacle)], rows.dt_s / rows.pair_samples[p],
                                rows.margin_m, start_clearance[p]);
}

namespace {

// Poses (k, p) where `near` is true; with uniform_in_time, pair p in every step when in any.
void pose_where(const ClearanceRows& rows, size_t steps, bool uniform_in_time, std::vector<char>& posed,
                const std::function<bool(size_t)>& near) {
  const size_t pairs = rows.pairs.size();
  for (size_t p = 0; p < pairs; ++p) {
    bool any = false;
    for (size_t k = 0; k < steps; ++k) {
      if (!near(k * pairs + p)) continue;
      posed[k * pairs + p] = 1;
      any = true;
    }
    if (uniform_in_time && any)
      for (size_t k = 0; k < steps; ++k) posed[k * pairs + p] = 1;
  }
}

}  // namespace

std::vector<char> screened_rows(const ClearanceRows& rows, const std::vector<double>& slack, bool uniform_in_time) {
  std::vector<char> posed(slack.size(), 0);
  if (rows.pairs.empty()) return posed;
  pose_where(rows, slack.size() / rows.pairs.size(), uniform_in_time, posed,
             [&](size_t i) { return slack[i] < kScreenSlackM; });
  return posed;
}

bool pose_broken(const ClearanceRows& rows, const std::vector<double>& slack, bool uniform_in_time,
                 std::vector<char>& posed) {
  constexpr double kBrokenM = 1e-6;  // the planner's feasibility tolerance
  bool broken = false;
  for (size_t i = 0; i < slack.size(); ++i) broken = broken || (!posed[i] && slack[i] < -kBrokenM);
  if (!broken) return false;
  pose_where(rows, slack.size() / rows.pairs.size(), uniform_in_time, posed,
             [&](size_t i) { return !posed[i] && slack[i] < kKeepSlackM; });
  return true;
}

}  // namespace armplan::detail
