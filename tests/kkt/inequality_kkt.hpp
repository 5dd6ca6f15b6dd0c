#pragma once
// A synthetic KKT matrix of the multiple-shooting NLP with many inequality rows, in Ipopt's
// augmented layout, for the leaf-row tests (leaf_rows_test.cpp) and the benchmark
// (bench/kkt_bench.cpp). Shared so that both measure the same matrix.
//
// Variables (Ipopt's order): all x, stage by stage [a_k, X_{k+1}] (3 + 3: the NLP's z), then one
// slack per inequality row, then the dynamics multipliers y_c (3 per stage), then the inequality
// multipliers y_d. Blocks:
//   x-x  W + Sigma_x: W positive semidefinite (a_k: a diagonal velocity cost; X_{k+1}: G G' with G
//        3x2, rank deficient as a Gauss-Newton Hessian is), Sigma_x > 0 on the diagonal;
//   s-s  Sigma_s > 0;
//   y_c  X_{k+1} - X_k - dt a_k (X_0 is data), diagonal -delta;
//   y_d  one row per (sphere, obstacle, sub-step): a sub-step's position depends on the states at
//        both ends of the interval, so 3 entries on X_k (k > 0) and 3 on X_{k+1}; -1 on its slack;
//        diagonal -delta.
// Sigma = z/s are Ipopt's barrier terms: Sigma_x log-uniform in [10^-spread, 10^spread]; Sigma_s
// log-uniform in [10^-spread, 1] for an inactive row (s large, z small) and in [1, 10^spread] for
// the first `active` rows of a stage (near contact: s small, z large). Active rows are the ones
// whose multiplier cannot be a 1x1 pivot once the slack is eliminated (its diagonal is then
// -delta - 1/Sigma_s) and waits, delayed, for an x to pair with: as in a real solve there are a
// few per stage, not a number growing with the rows. Every diagonal is structurally present, as Ipopt
// passes them. With W + Sigma_x positive definite and the constraint Jacobian of full row rank
// (identity on X_{k+1}, -I on the slacks) the inertia is (x + slacks, rows, 0) for any delta >= 0.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace armplan::kkt::testing {

struct InequalityKkt {
  int n = 0;                  // order of the matrix
  int x = 0, slacks = 0;      // primal variables, slacks (= inequality rows)
  int rows = 0;               // all constraint rows (dynamics and inequalities): the negative eigenvalues
  std::vector<int> irn, jcn;  // lower triangle, 1-based (Ipopt's MA27 convention)
  std::vector<double> val;

  void add(int i, int j, double v) {  // 0-based, any triangle
    irn.push_back((i > j ? i : j) + 1);
    jcn.push_back((i > j ? j : i) + 1);
    val.push_back(v);
  }
  int nz() const { return static_cast<int>(irn.size()); }
};

inline InequalityKkt inequality_kkt(int stages, int rows_per_stage, std::uint64_t seed, double spread = 4.0,
                                    int active = 2, double delta = 1e-8) {
  constexpr int kJoints = 3;
  constexpr double kDt = 0.2;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto log_uniform = [&] { return std::pow(10.0, spread * u(rng)); };
  auto sigma_s = [&](bool is_active) {
    return std::pow(10.0, 0.5 * spread * (u(rng) + (is_active ? 1.0 : -1.0)));
  };
  InequalityKkt k;
  k.x = stages * 2 * kJoints;
  k.slacks = stages * rows_per_stage;
  k.rows = stages * kJoints + k.slacks;
  k.n = k.x + k.slacks + k.rows;
  const int s0 = k.x, yc0 = k.x + k.slacks, yd0 = yc0 + stages * kJoints;
  auto a_of = [&](int stage) { return stage * 2 * kJoints; };                  // a_stage
  auto x_of = [&](int stage) { return (stage - 1) * 2 * kJoints + kJoints; };  // X_stage, stage >= 1
  for (int st = 0; st < stages; ++st) {
    const int a = a_of(st), xs = x_of(st + 1);
    for (int j = 0; j < kJoints; ++j)
      k.add(a + j, a + j, 2.0 * kDt * (0.5 + 0.5 * std::fabs(u(rng))) + log_uniform());
    double g[kJoints][2];
    for (auto& row : g)
      for (double& e : row) e = u(rng);
    for (int r = 0; r < kJoints; ++r)
      for (int c = 0; c <= r; ++c) {
        double w = g[r][0] * g[c][0] + g[r][1] * g[c][1];
        if (r == c) w += log_uniform();
        k.add(xs + r, xs + c, w);
      }
    for (int j = 0; j < kJoints; ++j) {
      const int y = yc0 + st * kJoints + j;
      k.add(y, xs + j, 1.0);
      k.add(y, a + j, -kDt);
      if (st > 0) k.add(y, x_of(st) + j, -1.0);
      k.add(y, y, -delta);
    }
    for (int i = 0; i < rows_per_stage; ++i) {
      const int row = st * rows_per_stage + i, y = yd0 + row, s = s0 + row;
      k.add(s, s, sigma_s(i < active));
      k.add(y, s, -1.0);
      for (int j = 0; j < kJoints; ++j) {
        k.add(y, xs + j, u(rng));
        if (st > 0) k.add(y, x_of(st) + j, u(rng));
      }
      k.add(y, y, -delta);
    }
  }
  return k;
}

// A x for the symmetric matrix held as one triangle.
inline std::vector<double> multiply(const InequalityKkt& k, const std::vector<double>& x) {
  std::vector<double> y(static_cast<size_t>(k.n), 0.0);
  for (size_t e = 0; e < k.irn.size(); ++e) {
    const int i = k.irn[e] - 1, j = k.jcn[e] - 1;
    y[static_cast<size_t>(i)] += k.val[e] * x[static_cast<size_t>(j)];
    if (i != j) y[static_cast<size_t>(j)] += k.val[e] * x[static_cast<size_t>(i)];
  }
  return y;
}

}  // namespace armplan::kkt::testing
