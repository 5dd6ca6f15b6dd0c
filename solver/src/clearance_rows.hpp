#pragma once
// The clearance constraints of the NLP, shared by the NLP itself and the post-solve check: which
// (body, obstacle) pairs get rows, where along each step they are sampled, and the clearance each
// sample must keep (collision.hpp states why that makes clearance between samples a guarantee).

#include <vector>

#include "armplan/solver/collision.hpp"

namespace armplan::detail {

// Largest grid of sample points per step that the automatic per-pair sample counts may use.
inline constexpr int kMaxSampleGrid = 120;

// A body and an obstacle, or (self-collision) two bodies: obstacle -1 and `other` the second body,
// on the higher link. Self pairs follow every obstacle pair in ClearanceRows::pairs.
struct ClearancePair {
  int body = 0;      // index into ClearanceRows::bodies
  int obstacle = 0;  // index into Problem::obstacles, or -1
  int other = -1;    // self pairs: the second body
  bool is_self() const { return other >= 0; }
};

struct ClearanceRows {
  std::vector<CollisionBody> bodies;
  // Pairs that some configuration could bring within their required clearance; the others can
  // never be active (the body stays within reach of its anchor) and get no rows.
  std::vector<ClearancePair> pairs;
  std::vector<double> padding_m;  // per pair: sample_padding at its own spacing (0 at the steps only)
  // Per pair: its samples per step, a divisor of M. With the automatic choice each pair takes the
  // fewest that keep its padding within automatic_padding_limit (kAutoSubstepPaddingM but near
  // the start; slow spheres near the base need fewer than the wrist's); a pair with M_p samples
  // is sampled at every (M / M_p)-th point.
  std::vector<int> pair_samples;
  bool continuous = false;
  // continuous: M grid points per step at s = 1/M .. 1 (collision.substeps when given, else the
  // grid that needs the fewest rows, see make_clearance_rows).
  int substeps = 0;
  int samples_per_step = 1;    // 1 at the steps (s = 1), else M
  double margin_m = 0.0;
  double dt_s = 0.0;
  // Rows of one step, grid point by grid point: the pairs sampled at grid point g are
  // pairs_at[g] (in pair order), their rows start at row_offset[g] within the step.
  std::vector<std::vector<int>> pairs_at;
  std::vector<int> row_offset;
  int rows_in_step = 0;

  int rows_per_step() const { return rows_in_step; }
  double fraction(int sample) const { return continuous ? (sample + 1.0) / substeps : 1.0; }
  // True when grid point g is pair p's first sample of a step (next to the start, in step 0).
  bool first_sample(int pair, int g) const {
    return !continuous || g + 1 == substeps / pair_samples[static_cast<size_t>(pair)];
  }
};

ClearanceRows make_clearance_rows(const Problem& problem, double margin_m);

// Clearance (m, surface to surface) of one pair from its bodies' centres.
double pair_clearance(const Problem& problem, const ClearanceRows& rows, const ClearancePair& pair,
                      const Eigen::Vector3d& body_m, const Eigen::Vector3d& other_m);

// Clearance (m, surface to surface) of every pair at a configuration.
std::vector<double> pair_clearances(const Problem& problem, const ClearanceRows& rows, const std::vector<double>& q);

// Clearance pair p must keep at grid point g of step `step`: margin + padding, and next to the
// start (step 0, the pair's first sample, continuous) first_sample_clearance with
// d_0 = start_clearance[p].
double required_clearance(const Problem& problem, const ClearanceRows& rows, int pair, int step, int g,
                          const std::vector<double>& start_clearance);

// Screening. Most clearance rows never bind: a sphere far from an obstacle throughout a step
// cannot touch it there. The planner poses a row of pair p in step k (all of the pair's samples in
// the step) only where the guess brings the pair within kScreenSlackM of its required clearance
// (slack = clearance - required, pair_slacks in trajectory.hpp); after the solve it evaluates
// every row left out at the solution, and while one is broken, poses those within kKeepSlackM and
// solves again from there. (A first solve is also checked at its barrier updates once mu is low,
// and stopped as soon as its iterate breaks a row left out: planner.cpp, kWatchRowsBelowMu.) A plan is thus feasible for every row, posed or not, which is the
// guarantee of collision.hpp; screening changes the work, not the answer's safety. A screened
// solve along the motion poses each posed pair's samples in a step as one soft-minimum row
// (shooting_nlp.hpp), which asks a little more than the rows it stands for where samples tie, so
// its optimum can be a little dearer than that of posing every row. Masks are steps x pairs,
// index k * pairs + p.
//
// Chosen on the seed (docs/performance.md, "Screened rows"): rows broken by the first solve are
// few when the guess's near rows are posed; wider thresholds pose more rows than the second
// solve costs.
inline constexpr double kScreenSlackM = 0.02;
inline constexpr double kKeepSlackM = 0.02;

// The rows to pose for a guess with these slacks. `uniform_in_time`: a pair near in any step is
// posed in every step (an MPC horizon keeps one layout as it shifts).
std::vector<char> screened_rows(const ClearanceRows& rows, const std::vector<double>& slack, bool uniform_in_time);

// Given the slacks of a solution posed with `posed`: false when no row left out is broken (beyond
// 1e-6 m); else true, with every row left out within kKeepSlackM posed.
bool pose_broken(const ClearanceRows& rows, const std::vector<double>& slack, bool uniform_in_time,
                 std::vector<char>& posed);

}  // namespace armplan::detail
