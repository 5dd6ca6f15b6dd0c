#pragma once
// The clearance constraints of the NLP, shared by the NLP itself and the post-solve check: which
// (body, obstacle) pairs get rows, where along each step they are sampled, and the clearance each
// sample must keep (collision.hpp states why that makes clearance between samples a guarantee).

#include <vector>

#include "armplan/solver/collision.hpp"

namespace armplan::detail {

struct ClearancePair {
  int body = 0;      // index into ClearanceRows::bodies
  int obstacle = 0;  // index into Problem::obstacles
};

struct ClearanceRows {
  std::vector<CollisionBody> bodies;
  // Pairs that some configuration could bring within their required clearance; the others can
  // never be active (the body stays within reach of its anchor) and get no rows.
  std::vector<ClearancePair> pairs;
  std::vector<double> padding_m;  // per pair: sample_padding (0 at the steps only)
  bool continuous = false;
  int substeps = 0;            // continuous: M samples per step at s = 1/M .. 1
  int samples_per_step = 1;    // 1 at the steps (s = 1), else M
  double margin_m = 0.0;
  double dt_s = 0.0;

  int rows_per_step() const { return samples_per_step * static_cast<int>(pairs.size()); }
  double fraction(int sample) const { return continuous ? (sample + 1.0) / substeps : 1.0; }
};

ClearanceRows make_clearance_rows(const Problem& problem, double margin_m);

// Clearance (m, surface to surface) of every pair at a configuration.
std::vector<double> pair_clearances(const Problem& problem, const ClearanceRows& rows, const std::vector<double>& q);

// Clearance pair p must keep at `sample` of step `step`: margin + padding, and next to the start
// (step 0, first sample, continuous) first_sample_clearance with d_0 = start_clearance[p].
double required_clearance(const Problem& problem, const ClearanceRows& rows, int pair, int step, int sample,
                          const std::vector<double>& start_clearance);

}  // namespace armplan::detail
