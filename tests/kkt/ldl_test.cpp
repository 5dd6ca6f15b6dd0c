// armplan's LDL' fed directly (through the internal C++ routines, never the exported MA27 names):
// residuals, inertia against Eigen's eigenvalues, singularity, hostile inputs, Ipopt's MA27
// calling sequence with its workspace retries.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include "armplan/kkt/ldl.hpp"

namespace armplan::kkt {
namespace {

using Dense = Eigen::MatrixXd;

// Coordinates of the lower triangle (1-based, as Ipopt passes them), keeping every diagonal entry
// even when zero (Ipopt's KKT matrix has structurally present zero diagonals), plus some entries
// split in two to exercise the summing of duplicates.
struct Triplets {
  int n = 0;
  std::vector<int> irn, jcn;
  std::vector<double> val;
};

Triplets to_triplets(const Dense& a, std::mt19937_64& rng, bool shuffle = true) {
  Triplets t;
  t.n = static_cast<int>(a.rows());
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int j = 0; j < t.n; ++j)
    for (int i = j; i < t.n; ++i) {
      if (i != j && a(i, j) == 0.0) continue;
      const bool upper = unit(rng) < 0.3;  // either triangle is accepted
      const int r = upper ? j : i, c = upper ? i : j;
      if (unit(rng) < 0.15) {
        const double part = unit(rng);
        t.irn.push_back(r + 1), t.jcn.push_back(c + 1), t.val.push_back(part * a(i, j));
        t.irn.push_back(r + 1), t.jcn.push_back(c + 1), t.val.push_back(a(i, j) - part * a(i, j));
      } else {
        t.irn.push_back(r + 1), t.jcn.push_back(c + 1), t.val.push_back(a(i, j));
      }
    }
  if (shuffle) {
    std::vector<size_t> p(t.irn.size());
    for (size_t k = 0; k < p.size(); ++k) p[k] = k;
    std::shuffle(p.begin(), p.end(), rng);
    Triplets s = t;
    for (size_t k = 0; k < p.size(); ++k) s.irn[k] = t.irn[p[k]], s.jcn[k] = t.jcn[p[k]], s.val[k] = t.val[p[k]];
    return s;
  }
  return t;
}

struct Outcome {
  int flag = 0;   // INFO(1) of the factorisation
  int rank = 0;   // INFO(2) when flag == 3
  int negative = 0;
  int retries = 0;
  int maxfrt = 0;
  Eigen::VectorXd x;  // solution of A x = b (when solved)
};

// Ipopt 3.11's Ma27TSolverInterface sequence: defaults, pivtol into CNTL(1), analyse, LA/LIW five
// times the recommendation, factor (on -3/-4 grow and refill the values), solve.
Outcome ipopt_sequence(const Triplets& t, const Eigen::VectorXd& b, double pivtol = 1e-8, double zero_tol = -1,
                       double la_factor = 5.0) {
  int icntl[30];
  double cntl[5];
  ma27_defaults(icntl, cntl);
  cntl[0] = pivtol;
  if (zero_tol >= 0) cntl[2] = zero_tol;
  const int nz = static_cast<int>(t.irn.size());
  std::vector<int> ikeep(3 * static_cast<size_t>(t.n));
  int nsteps = 0;
  int info[20];
  double ops = 0;
  ma27_analyse(t.n, nz, t.irn.data(), t.jcn.data(), ikeep.data(), &nsteps, 0, cntl, info, &ops);
  Outcome out;
  EXPECT_EQ(info[0], 0);
  if (info[0] != 0) {
    out.flag = info[0];
    return out;
  }
  int liw = static_cast<int>(la_factor * info[5]);
  int la = std::max(nz, static_cast<int>(la_factor * info[4]));
  std::vector<double> a;
  std::vector<int> iw;
  for (;;) {
    a.assign(static_cast<size_t>(la), 0.0);
    iw.assign(static_cast<size_t>(liw), 0);
    std::copy(t.val.begin(), t.val.end(), a.begin());
    ma27_factor(t.n, nz, t.irn.data(), t.jcn.data(), a.data(), la, iw.data(), liw, ikeep.data(), &out.maxfrt, cntl,
                info);
    if (info[0] == -3) {
      liw = 2 * info[1], la = 2 * la;
    } else if (info[0] == -4) {
      la = 2 * info[1], liw = 2 * liw;
    } else {
      break;
    }
    if (++out.retries > 20) {
      ADD_FAILURE() << "no end to workspace retries";
      return out;
    }
  }
  out.flag = info[0];
  out.rank = info[1];
  out.negative = info[14];
  if (out.flag == 0 || out.flag == 3) {
    out.x = b;
    ma27_solve(t.n, a.data(), la, iw.data(), liw, out.x.data());
  }
  return out;
}

int negative_eigenvalues(const Dense& a, double* min_abs = nullptr) {
  Eigen::SelfAdjointEigenSolver<Dense> es(a, Eigen::EigenvaluesOnly);
  int neg = 0;
  double m = std::numeric_limits<double>::infinity();
  for (int i = 0; i < a.rows(); ++i) {
    if (es.eigenvalues()[i] < 0) ++neg;
    m = std::min(m, std::fabs(es.eigenvalues()[i]));
  }
  if (min_abs) *min_abs = m;
  return neg;
}

double relative_residual(const Dense& a, const Eigen::VectorXd& x, const Eigen::VectorXd& b) {
  return (a * x - b).norm() / (a.norm() * x.norm() + b.norm());
}

// A random sparse symmetric matrix: a band plus a few random entries.
Dense random_sparse(std::mt19937_64& rng, int n, double density) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), unit(0.0, 1.0);
  Dense a = Dense::Zero(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = j + 1; i < n; ++i)
      if ((i - j <= 2 && unit(rng) < 0.7) || unit(rng) < density) a(i, j) = a(j, i) = u(rng);
  return a;
}

Dense random_kkt(std::mt19937_64& rng, int nx, int m, bool definite_h, bool permute) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Dense h = random_sparse(rng, nx, 0.1);
  if (definite_h) {
    h += (h.cwiseAbs().rowwise().sum().maxCoeff() + 0.5) * Dense::Identity(nx, nx);
  } else {
    for (int i = 0; i < nx; ++i) h(i, i) = 2.0 * u(rng);
  }
  Dense a = Dense::Zero(m, nx);
  for (int i = 0; i < m; ++i) {
    a(i, (i * nx) / std::max(1, m)) = 1.0 + std::fabs(u(rng));  // full row rank
    for (int j = 0; j < nx; ++j)
      if (u(rng) > 0.7) a(i, j) = u(rng);
  }
  Dense k = Dense::Zero(nx + m, nx + m);
  k.topLeftCorner(nx, nx) = h;
  k.bottomLeftCorner(m, nx) = a;
  k.topRightCorner(nx, m) = a.transpose();
  if (!permute) return k;
  std::vector<int> p(static_cast<size_t>(nx + m));
  for (int i = 0; i < nx + m; ++i) p[static_cast<size_t>(i)] = i;
  std::shuffle(p.begin(), p.end(), rng);
  Dense kp(nx + m, nx + m);
  for (int i = 0; i < nx + m; ++i)
    for (int j = 0; j < nx + m; ++j) kp(i, j) = k(p[static_cast<size_t>(i)], p[static_cast<size_t>(j)]);
  return kp;
}

// The multiple-shooting KKT shape: per stage 2n primal variables (a_k, X_k), n dynamics rows
// coupling X_{k-1}, a_k, X_k, and `obstacles` inequality rows with a slack each.
Dense shooting_kkt(std::mt19937_64& rng, int stages, int n, int obstacles, double sigma_spread) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), e(-1.0, 1.0);
  const int per = 2 * n + obstacles;  // primal incl. slacks
  const int nx = stages * per, m = stages * (n + obstacles);
  Dense k = Dense::Zero(nx + m, nx + m);
  for (int s = 0; s < stages; ++s) {
    const int a0 = s * per, x0 = a0 + n, s0 = a0 + 2 * n;
    for (int j = 0; j < n; ++j) k(a0 + j, a0 + j) = 0.4 + std::pow(10.0, sigma_spread * e(rng));
    for (int r = 0; r < n; ++r)
      for (int c = 0; c <= r; ++c) k(x0 + r, x0 + c) = k(x0 + c, x0 + r) = (r == c ? 1.5 : 0.0) + 0.5 * u(rng);
    for (int j = 0; j < n; ++j) k(x0 + j, x0 + j) += std::pow(10.0, sigma_spread * e(rng));
    for (int i = 0; i < obstacles; ++i) k(s0 + i, s0 + i) = std::pow(10.0, sigma_spread * e(rng));
    const int y0 = nx + s * (n + obstacles);
    for (int j = 0; j < n; ++j) {
      auto set = [&](int r, int c, double v) { k(r, c) = k(c, r) = v; };
      set(y0 + j, x0 + j, 1.0);
      set(y0 + j, a0 + j, -0.2);
      if (s > 0) set(y0 + j, (s - 1) * per + n + j, -1.0);
      k(y0 + j, y0 + j) = 0.0;  // structurally present, value 0
    }
    for (int i = 0; i < obstacles; ++i) {
      const int y = y0 + n + i;
      for (int j = 0; j < n; ++j) k(y, x0 + j) = k(x0 + j, y) = u(rng);
      k(y, s0 + i) = k(s0 + i, y) = -1.0;
      k(y, y) = 0.0;
    }
  }
  return k;
}

void expect_solved(const Dense& a, std::mt19937_64& rng, const char* what, double pivtol = 1e-8,
                   double residual_bound = 1e-11) {
  const Triplets t = to_triplets(a, rng);
  const Eigen::VectorXd b = Eigen::VectorXd::Random(a.rows());
  const Outcome o = ipopt_sequence(t, b, pivtol);
  double min_abs = 0;
  const int neg = negative_eigenvalues(a, &min_abs);
  const double scale = a.cwiseAbs().maxCoeff();
  if (min_abs <= 1e-13 * scale) {
    // Singular (e.g. a zero diagonal on an isolated row): reported or not, never a failure code.
    EXPECT_TRUE(o.flag == 0 || o.flag == 3) << what;
    return;
  }
  ASSERT_EQ(o.flag, 0) << what;
  ASSERT_EQ(o.x.size(), a.rows());
  EXPECT_LT(relative_residual(a, o.x, b), residual_bound) << what << " n=" << a.rows();
  // Compare inertia only where the eigenvalues' signs are numerically determined.
  if (min_abs > 1e-10 * scale) {
    EXPECT_EQ(o.negative, neg) << what << " n=" << a.rows();
  }
}

TEST(Ldl, RandomPositiveDefinite) {
  std::mt19937_64 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 60);
    Dense a = random_sparse(rng, n, 0.05);
    a += (a.cwiseAbs().rowwise().sum().maxCoeff() + 0.1) * Dense::Identity(n, n);
    expect_solved(a, rng, "spd");
    const Triplets t = to_triplets(a, rng);
    EXPECT_EQ(ipopt_sequence(t, Eigen::VectorXd::Ones(n)).negative, 0);
  }
}

// A factorisation stopped at its deadline partway (a dense front of 400: tens of milliseconds,
// stopped after 2) leaves the thread's workspace between two pivots: every later factorisation on
// the thread, of another matrix and of the same one, is what it was before, bit for bit.
TEST(Ldl, AFactorisationStoppedAtItsDeadlineLeavesTheNextOnesAsTheyWere) {
  std::mt19937_64 rng(41);
  const int n = 400;
  Dense big = random_sparse(rng, n, 1.0);
  for (int i = 0; i < n; ++i) big(i, i) = (i % 2 ? 1.0 : -1.0) * (2.0 + i % 7);  // indefinite
  const Triplets tb = to_triplets(big, rng);
  const Dense small_kkt = random_kkt(rng, 30, 12, false, true);
  const Triplets ts = to_triplets(small_kkt, rng);
  const Eigen::VectorXd bb = Eigen::VectorXd::LinSpaced(n, 1.0, 2.0);
  const Eigen::VectorXd bs = Eigen::VectorXd::LinSpaced(42, -1.0, 1.0);
  const Outcome big_before = ipopt_sequence(tb, bb), small_before = ipopt_sequence(ts, bs);
  ASSERT_EQ(big_before.flag, 0);
  ASSERT_EQ(small_before.flag, 0);

  // Analysed first, so that only the factorisation runs against the deadline.
  int icntl[30];
  double cntl[5];
  ma27_defaults(icntl, cntl);
  const int nz = static_cast<int>(tb.irn.size());
  std::vector<int> ikeep(3 * static_cast<size_t>(n));
  int nsteps = 0, info[20], maxfrt = 0;
  double ops = 0.0;
  ma27_analyse(n, nz, tb.irn.data(), tb.jcn.data(), ikeep.data(), &nsteps, 0, cntl, info, &ops);
  ASSERT_EQ(info[0], 0);
  const int la = std::max(nz, 5 * info[4]), liw = 5 * info[5];
  std::vector<double> a(static_cast<size_t>(la), 0.0);
  std::vector<int> iw(static_cast<size_t>(liw), 0);
  const auto factor = [&] {
    std::fill(a.begin(), a.end(), 0.0);
    std::copy(tb.val.begin(), tb.val.end(), a.begin());
    const auto t0 = std::chrono::steady_clock::now();
    ma27_factor(n, nz, tb.irn.data(), tb.jcn.data(), a.data(), la, iw.data(), liw, ikeep.data(), &maxfrt, cntl, info);
    return std::chrono::steady_clock::now() - t0;
  };
  const auto whole = factor();
  ASSERT_EQ(info[0], 0);
  const auto deadline = std::chrono::steady_clock::now() + whole / 10;
  set_factor_deadline(std::chrono::duration_cast<std::chrono::nanoseconds>(deadline.time_since_epoch()).count());
  const auto stopped_after = factor();
  set_factor_deadline(0);
  ASSERT_EQ(info[0], -11);
  EXPECT_LT(stopped_after, whole * 3 / 4) << "given a tenth of the time, it should stop well before the end";
  std::vector<double> x(bb.data(), bb.data() + n);
  ma27_solve(n, a.data(), la, iw.data(), liw, x.data());
  EXPECT_TRUE(std::isnan(x[0])) << "no factor may be read from the arrays of a stopped factorisation";

  const Outcome small_after = ipopt_sequence(ts, bs), big_after = ipopt_sequence(tb, bb);
  ASSERT_EQ(small_after.flag, 0);
  ASSERT_EQ(big_after.flag, 0);
  EXPECT_EQ(small_after.x, small_before.x);
  EXPECT_EQ(big_after.x, big_before.x);
  EXPECT_EQ(big_after.negative, big_before.negative);
}

TEST(Ldl, RandomIndefinite) {
  std::mt19937_64 rng(2);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 60);
    Dense a = random_sparse(rng, n, 0.1);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int i = 0; i < n; ++i) a(i, i) = trial % 3 == 0 ? 0.0 : u(rng);  // also an all-zero diagonal
    expect_solved(a, rng, "indefinite", 1e-8, 1e-10);
  }
}

TEST(Ldl, RandomKktWithZeroConstraintDiagonal) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 300; ++trial) {
    const int nx = 2 + static_cast<int>(rng() % 40);
    const int m = 1 + static_cast<int>(rng() % static_cast<unsigned>(nx - 1));
    const bool definite = trial % 2 == 0;
    const Dense k = random_kkt(rng, nx, m, definite, trial % 4 < 2);
    expect_solved(k, rng, definite ? "kkt, definite H" : "kkt, indefinite H", 1e-8, 1e-10);
    if (definite) {
      std::mt19937_64 r2(trial);
      const Outcome o = ipopt_sequence(to_triplets(k, r2), Eigen::VectorXd::Ones(nx + m));
      EXPECT_EQ(o.negative, m);  // H positive definite and A of full rank: exactly m negative
    }
  }
}

TEST(Ldl, ShootingKktIsBandedAndLinear) {
  std::mt19937_64 rng(4);
  for (int stages : {1, 5, 40, 200}) {
    for (double spread : {0.0, 4.0, 10.0}) {
      const Dense k = shooting_kkt(rng, stages, 3, 2, spread);
      const Triplets t = to_triplets(k, rng);
      const Eigen::VectorXd b = Eigen::VectorXd::Random(k.rows());
      const Outcome o = ipopt_sequence(t, b);
      ASSERT_EQ(o.flag, 0);
      // Backward error of one solve; Ipopt refines iteratively on top of this.
      EXPECT_LT(relative_residual(k, o.x, b), spread > 5 ? 1e-9 : 1e-12) << stages << " " << spread;
      if (stages <= 40) {
        double min_abs = 0;
        const int neg = negative_eigenvalues(k, &min_abs);
        if (min_abs > 1e-12 * k.cwiseAbs().maxCoeff()) {
          EXPECT_EQ(o.negative, neg) << stages << " " << spread;
        }
      }
      // The front does not grow with the horizon.
      EXPECT_LE(o.maxfrt, 60) << stages;
    }
  }
}

TEST(Ldl, IllConditioned) {
  std::mt19937_64 rng(5);
  // Hilbert matrices (positive definite, condition up to ~1e13) and scaled KKT systems.
  for (int n = 2; n <= 10; ++n) {
    Dense h(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) h(i, j) = 1.0 / (i + j + 1);
    const Triplets t = to_triplets(h, rng);
    const Eigen::VectorXd b = Eigen::VectorXd::Ones(n);
    const Outcome o = ipopt_sequence(t, b);
    ASSERT_EQ(o.flag, 0);
    EXPECT_EQ(o.negative, 0) << n;
    EXPECT_LT(relative_residual(h, o.x, b), 1e-12) << n;
  }
  for (int trial = 0; trial < 50; ++trial) {
    Dense k = random_kkt(rng, 20, 8, true, true);
    Eigen::VectorXd d = Eigen::VectorXd::Zero(28);
    std::uniform_real_distribution<double> e(-8.0, 8.0);
    for (int i = 0; i < 28; ++i) d[i] = std::pow(10.0, e(rng));
    k = d.asDiagonal() * k * d.asDiagonal();
    const Triplets t = to_triplets(k, rng);
    const Eigen::VectorXd b = Eigen::VectorXd::Random(28);
    const Outcome o = ipopt_sequence(t, b);
    ASSERT_EQ(o.flag, 0);
    EXPECT_TRUE(o.x.allFinite());
    EXPECT_LT(relative_residual(k, o.x, b), 1e-9);
    EXPECT_EQ(o.negative, 8);  // inertia is invariant under the congruence
  }
}

TEST(Ldl, SingularIsReported) {
  std::mt19937_64 rng(6);
  // An exactly zero row and column (a constraint row with no entries but its zero diagonal).
  {
    Dense k = random_kkt(rng, 6, 3, true, false);
    k.row(7).setZero();
    k.col(7).setZero();
    const Outcome o = ipopt_sequence(to_triplets(k, rng), Eigen::VectorXd::Ones(9));
    EXPECT_EQ(o.flag, 3);
    EXPECT_EQ(o.rank, 8);
  }
  // [[1 1] [1 1]]: exact cancellation.
  {
    Dense a(2, 2);
    a << 1, 1, 1, 1;
    const Outcome o = ipopt_sequence(to_triplets(a, rng, false), Eigen::VectorXd::Ones(2));
    EXPECT_EQ(o.flag, 3);
    EXPECT_EQ(o.rank, 1);
  }
  // The all-zero matrix (every diagonal present, value 0).
  {
    const Dense z = Dense::Zero(5, 5);
    const Outcome o = ipopt_sequence(to_triplets(z, rng), Eigen::VectorXd::Ones(5));
    EXPECT_EQ(o.flag, 3);
    EXPECT_EQ(o.rank, 0);
  }
  // Random low rank, with a zero tolerance: rank found, consistent systems solved.
  for (int trial = 0; trial < 100; ++trial) {
    const int n = 3 + static_cast<int>(rng() % 30);
    const int r = 1 + static_cast<int>(rng() % static_cast<unsigned>(n - 1));
    const Dense u = Dense::Random(n, r);
    Eigen::VectorXd s = Eigen::VectorXd::Random(r);
    for (int i = 0; i < r; ++i) s[i] += s[i] < 0 ? -0.5 : 0.5;
    const Dense a = u * s.asDiagonal() * u.transpose();
    const Eigen::VectorXd b = a * Eigen::VectorXd::Random(n);
    const Outcome o = ipopt_sequence(to_triplets(a, rng), b, 1e-8, 1e-9 * a.cwiseAbs().maxCoeff());
    EXPECT_EQ(o.flag, 3) << n << " " << r;
    EXPECT_EQ(o.rank, r) << n << " " << r;
    ASSERT_EQ(o.x.size(), n);
    EXPECT_LT(relative_residual(a, o.x, b), 1e-8) << n << " " << r;
  }
  // Dependent equality rows in a KKT matrix (no tolerance: whatever happens, no crash and a
  // sane answer: either singular, or the inertia is off by the near-zero eigenvalues only).
  for (int trial = 0; trial < 50; ++trial) {
    Dense k = random_kkt(rng, 8, 3, true, false);
    k.row(10) = k.row(9);
    k.col(10) = k.col(9);
    k(10, 10) = k(9, 9) = k(9, 10) = k(10, 9) = 0.0;
    const Outcome o = ipopt_sequence(to_triplets(k, rng), Eigen::VectorXd::Ones(11));
    EXPECT_TRUE(o.flag == 0 || o.flag == 3);
    const Outcome t = ipopt_sequence(to_triplets(k, rng), Eigen::VectorXd::Ones(11), 1e-8, 1e-10);
    EXPECT_EQ(t.flag, 3);
    EXPECT_EQ(t.rank, 10);
  }
}

TEST(Ldl, HostileInputsNeverCrash) {
  std::mt19937_64 rng(7);
  // NaN and infinities: completes (garbage in, garbage out), no hang.
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    Dense k = random_kkt(rng, 10, 4, false, true);
    Triplets t = to_triplets(k, rng);
    t.val[t.val.size() / 2] = bad;
    const Outcome o = ipopt_sequence(t, Eigen::VectorXd::Ones(14));
    EXPECT_TRUE(o.flag == 0 || o.flag == 3);
  }
  // n = 1, and a 1x1 zero.
  {
    Dense a(1, 1);
    a << -2.0;
    Outcome o = ipopt_sequence(to_triplets(a, rng), Eigen::VectorXd::Ones(1));
    EXPECT_EQ(o.flag, 0);
    EXPECT_EQ(o.negative, 1);
    EXPECT_DOUBLE_EQ(o.x[0], -0.5);
  }
  // Workspace far too small: -3/-4 with the size needed, then success.
  {
    const Dense k = shooting_kkt(rng, 20, 3, 2, 2.0);
    const Eigen::VectorXd b = Eigen::VectorXd::Random(k.rows());
    const Outcome o = ipopt_sequence(to_triplets(k, rng), b, 1e-8, -1, 0.05);
    EXPECT_EQ(o.flag, 0);
    EXPECT_GT(o.retries, 0);
    EXPECT_LT(relative_residual(k, o.x, b), 1e-12);
  }
  // Bad arguments.
  int icntl[30], info[20], nsteps = 0, maxfrt = 0;
  double cntl[5], ops = 0;
  ma27_defaults(icntl, cntl);
  std::vector<int> ikeep(3);
  const int irn[] = {1, 2}, jcn[] = {1, 5};
  ma27_analyse(0, 0, irn, jcn, ikeep.data(), &nsteps, 0, cntl, info, &ops);
  EXPECT_EQ(info[0], -1);
  ma27_analyse(1, -1, irn, jcn, ikeep.data(), &nsteps, 0, cntl, info, &ops);
  EXPECT_EQ(info[0], -2);
  ma27_analyse(1, 2, irn, jcn, ikeep.data(), &nsteps, 0, cntl, info, &ops);
  EXPECT_EQ(info[0], 1);  // an out-of-range entry: MA27's warning
  std::vector<int> garbage_keep = {7, 7, 7};
  double a[2] = {1.0, 2.0};
  int iw[64];
  ma27_factor(1, 1, irn, jcn, a, 2, iw, 64, garbage_keep.data(), &maxfrt, cntl, info);
  EXPECT_NE(info[0], 0);
  // A solve on arrays that hold no factorisation gives NaN, not a crash.
  int empty_iw[8] = {0};
  double rhs[1] = {1.0};
  ma27_solve(1, a, 2, empty_iw, 8, rhs);
  EXPECT_TRUE(std::isnan(rhs[0]));
}

TEST(Ldl, ReorderingIsBandwidthReducing) {
  std::mt19937_64 rng(8);
  const Dense k = shooting_kkt(rng, 30, 3, 2, 0.0);
  // Ipopt's layout (all primal, then all multipliers) has bandwidth ~ the whole matrix; RCM
  // brings the profile down to a few stages.
  const Triplets t = to_triplets(k, rng, false);
  const Coordinates c{t.n, static_cast<int>(t.irn.size()), t.irn.data(), t.jcn.data(), 1};
  std::vector<int> natural(static_cast<size_t>(t.n));
  for (int i = 0; i < t.n; ++i) natural[static_cast<size_t>(i)] = i;
  const SymbolicEstimate in_order = estimate(c, natural), rcm = estimate(c, rcm_order(c));
  EXPECT_LT(rcm.max_front, 40);
  EXPECT_LT(rcm.reals * 4, in_order.reals);
}

// With a deadline already past, the order and the estimate throw at once; with one ahead they are
// what they are without.
TEST(Ldl, TheAnalysisStopsAtItsDeadline) {
  std::mt19937_64 rng(9);
  const Triplets t = to_triplets(shooting_kkt(rng, 30, 3, 2, 0.0), rng, false);
  const Coordinates c{t.n, static_cast<int>(t.irn.size()), t.irn.data(), t.jcn.data(), 1};
  EXPECT_THROW(elimination_order(c, 1), AnalysisDeadlinePassed);
  const std::vector<int> order = elimination_order(c);
  EXPECT_THROW(estimate(c, order, 1), AnalysisDeadlinePassed);
  const std::int64_t in_an_hour = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                      (std::chrono::steady_clock::now() + std::chrono::hours(1)).time_since_epoch())
                                      .count();
  EXPECT_EQ(elimination_order(c, in_an_hour), order);
  EXPECT_EQ(estimate(c, order, in_an_hour).flops, estimate(c, order).flops);
}

TEST(Ldl, ConcurrentFactorisationsMatchSerial) {
  std::mt19937_64 rng(9);
  std::vector<Triplets> ts;
  std::vector<Eigen::VectorXd> bs;
  for (int i = 0; i < 4; ++i) {
    ts.push_back(to_triplets(shooting_kkt(rng, 50, 3, 2, 3.0), rng));
    bs.push_back(Eigen::VectorXd::Random(ts.back().n));
  }
  std::vector<Eigen::VectorXd> serial, parallel(4);
  for (int i = 0; i < 4; ++i) serial.push_back(ipopt_sequence(ts[static_cast<size_t>(i)], bs[static_cast<size_t>(i)]).x);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i)
    threads.emplace_back([&, i] {
      for (int rep = 0; rep < 5; ++rep)
        parallel[static_cast<size_t>(i)] = ipopt_sequence(ts[static_cast<size_t>(i)], bs[static_cast<size_t>(i)]).x;
    });
  for (auto& th : threads) th.join();
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(serial[static_cast<size_t>(i)] == parallel[static_cast<size_t>(i)]);
}

// Each thread keeps the last pattern it analysed and factorised (ma27.cpp): whatever came before,
// a result must be the one a thread with empty caches computes, bit for bit.
template <class F>
auto in_a_fresh_thread(F f) {
  decltype(f()) out;
  std::thread([&] { out = f(); }).join();
  return out;
}

TEST(Ldl, PatternCachesNeverChangeAResult) {
  std::mt19937_64 rng(12);
  const Dense k1 = shooting_kkt(rng, 20, 3, 2, 2.0);
  const Triplets t1 = to_triplets(k1, rng);
  Triplets t2 = t1;  // the same pattern, other values
  for (double& v : t2.val) v *= 1.0 + 0.5 * std::uniform_real_distribution<double>(-1.0, 1.0)(rng);
  const Triplets other = to_triplets(random_kkt(rng, 30, 12, false, true), rng);
  Triplets moved = t1;  // the same sizes, one entry moved (a new pattern in an equal-sized array)
  for (size_t e = 0; e < moved.irn.size(); ++e)
    if (moved.irn[e] != moved.jcn[e] && moved.irn[e] > 2 && moved.jcn[e] > 2) {
      moved.irn[e] = 1;
      break;
    }
  ASSERT_FALSE(moved.irn == t1.irn);
  const Eigen::VectorXd b1 = Eigen::VectorXd::Random(t1.n), b2 = Eigen::VectorXd::Random(other.n);
  const std::vector<std::pair<const Triplets*, const Eigen::VectorXd*>> sequence = {
      {&t1, &b1}, {&other, &b2}, {&t2, &b1}, {&t1, &b1}, {&t2, &b1}, {&moved, &b1}, {&t1, &b1}};
  for (size_t k = 0; k < sequence.size(); ++k) {
    const Outcome cached = ipopt_sequence(*sequence[k].first, *sequence[k].second);
    const Outcome fresh = in_a_fresh_thread([&] { return ipopt_sequence(*sequence[k].first, *sequence[k].second); });
    EXPECT_EQ(cached.flag, fresh.flag) << "call " << k;
    EXPECT_EQ(cached.negative, fresh.negative) << "call " << k;
    EXPECT_EQ(cached.maxfrt, fresh.maxfrt) << "call " << k;
    EXPECT_TRUE(cached.x == fresh.x) << "call " << k;
  }

  // The same pattern factorised in another (given) order: the assembly must follow the order.
  auto factor_in_order = [&](const std::vector<int>& ikeep) {
    int icntl[30], info[20], maxfrt = 0;
    double cntl[5];
    ma27_defaults(icntl, cntl);
    const int nz = static_cast<int>(t1.irn.size()), n = t1.n;
    std::vector<double> a(static_cast<size_t>(50 * nz), 0.0);
    std::vector<int> iw(static_cast<size_t>(50 * nz), 0);
    std::copy(t1.val.begin(), t1.val.end(), a.begin());
    ma27_factor(n, nz, t1.irn.data(), t1.jcn.data(), a.data(), static_cast<int>(a.size()), iw.data(),
                static_cast<int>(iw.size()), ikeep.data(), &maxfrt, cntl, info);
    EXPECT_EQ(info[0], 0);
    Eigen::VectorXd x = b1;
    ma27_solve(n, a.data(), static_cast<int>(a.size()), iw.data(), static_cast<int>(iw.size()), x.data());
    return x;
  };
  std::vector<int> natural(3 * static_cast<size_t>(t1.n), 0), reversed = natural;
  for (int i = 0; i < t1.n; ++i) {
    natural[static_cast<size_t>(i)] = i + 1, natural[static_cast<size_t>(t1.n + i)] = i + 1;
    reversed[static_cast<size_t>(t1.n - 1 - i)] = i + 1, reversed[static_cast<size_t>(t1.n + i)] = t1.n - i;
  }
  const Eigen::VectorXd x_natural = factor_in_order(natural), x_reversed = factor_in_order(reversed);
  EXPECT_TRUE(x_natural == in_a_fresh_thread([&] { return factor_in_order(natural); }));
  EXPECT_TRUE(x_reversed == in_a_fresh_thread([&] { return factor_in_order(reversed); }));
  EXPECT_LT(relative_residual(k1, x_natural, b1), 1e-10);
  EXPECT_LT(relative_residual(k1, x_reversed, b1), 1e-10);
  EXPECT_FALSE(x_natural == x_reversed);  // two orders, two factorisations (equal only by chance)
}

}  // namespace
}  // namespace armplan::kkt
