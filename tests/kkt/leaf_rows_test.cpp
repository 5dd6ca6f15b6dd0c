// Inequality rows as leaf chains (ordering.cpp, elimination_order): with R rows per stage, each
// with its slack and multiplier in Ipopt's augmented system, the front and the cost per row must
// not grow with R. Through MA27's calling sequence, as Ipopt analyses and factorises.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <numeric>
#include <random>

#include "armplan/kkt/ldl.hpp"
#include "inequality_kkt.hpp"

namespace armplan::kkt {
namespace {

using testing::inequality_kkt;
using testing::InequalityKkt;

constexpr int kStages = 26;  // the seed's direct horizon

struct Analysis {
  std::vector<int> ikeep;
  int max_front = 0;  // INFO(7): the symbolic front of the order
  double ops = 0.0;   // the estimate's flops
  int la = 0, liw = 0;
};

Analysis analyse(const InequalityKkt& k) {
  int icntl[30], info[20], nsteps = 0;
  double cntl[5];
  ma27_defaults(icntl, cntl);
  Analysis a;
  a.ikeep.resize(3 * static_cast<size_t>(k.n));
  ma27_analyse(k.n, k.nz(), k.irn.data(), k.jcn.data(), a.ikeep.data(), &nsteps, 0, cntl, info, &a.ops);
  EXPECT_EQ(info[0], 0);
  a.max_front = info[6];
  a.la = std::max(k.nz(), 5 * info[4]);  // Ipopt's factor 5
  a.liw = 5 * info[5];
  return a;
}

struct Factorisation {
  int flag = 0, negative = 0, maxfrt = 0, delayed = 0;
  double residual = 0.0;  // backward error of one solve
};

// Ipopt's sequence after the analysis: factorise (growing A/IW on -4/-3), solve a random system.
Factorisation factor_and_solve(const InequalityKkt& k, const Analysis& an, std::mt19937_64& rng) {
  int icntl[30], info[20];
  double cntl[5];
  ma27_defaults(icntl, cntl);
  cntl[0] = 1e-8;  // Ipopt's ma27_pivtol (our floor 0.01 applies)
  int la = an.la, liw = an.liw;
  std::vector<double> a;
  std::vector<int> iw;
  Factorisation f;
  for (int retry = 0;; ++retry) {
    a.assign(static_cast<size_t>(la), 0.0);
    iw.assign(static_cast<size_t>(liw), 0);
    std::copy(k.val.begin(), k.val.end(), a.begin());
    ma27_factor(k.n, k.nz(), k.irn.data(), k.jcn.data(), a.data(), la, iw.data(), liw, an.ikeep.data(),
                &f.maxfrt, cntl, info);
    if (info[0] == -4) {
      la = 2 * info[1];
    } else if (info[0] == -3) {
      liw = 2 * info[1];
    } else {
      break;
    }
    if (retry > 10) {
      ADD_FAILURE() << "no end to workspace retries";
      break;
    }
  }
  f.flag = info[0];
  f.negative = info[14];
  f.delayed = info[10];
  if (f.flag != 0) return f;
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<double> b(static_cast<size_t>(k.n));
  for (double& v : b) v = u(rng);
  std::vector<double> x = b;
  ma27_solve(k.n, a.data(), la, iw.data(), liw, x.data());
  // Componentwise backward error max |A x - b|_i / (|A| |x| + |b|)_i: the barrier terms span 16
  // orders of magnitude, and a normwise residual would see only the largest.
  std::vector<double> ax(b.size(), 0.0), scale(b.size(), 0.0);
  for (size_t e = 0; e < k.val.size(); ++e) {
    const size_t i = static_cast<size_t>(k.irn[e] - 1), j = static_cast<size_t>(k.jcn[e] - 1);
    ax[i] += k.val[e] * x[j], scale[i] += std::fabs(k.val[e] * x[j]);
    if (i != j) ax[j] += k.val[e] * x[i], scale[j] += std::fabs(k.val[e] * x[i]);
  }
  for (size_t i = 0; i < b.size(); ++i)
    f.residual = std::max(f.residual, std::fabs(ax[i] - b[i]) / (scale[i] + std::fabs(b[i])));
  return f;
}

// The requirement: the front (symbolic, and as factorised with delayed pivots) is the same for 1,
// 10, 100 and 1000 rows per stage within a couple of variables, and the estimated flops per row do
// not grow. Reverse Cuthill-McKee alone puts every row of a stage in one level: a front of 24 at
// R = 10 and 204 at R = 100, 26x the flops per row.
TEST(LeafRows, FrontAndCostPerRowDoNotGrowWithTheRows) {
  std::mt19937_64 rng(41);
  std::map<int, Analysis> analysed;
  std::map<int, Factorisation> factorised;
  for (int rows : {1, 10, 100, 1000}) {
    const InequalityKkt k = inequality_kkt(kStages, rows, 100 + static_cast<std::uint64_t>(rows));
    analysed[rows] = analyse(k);
    std::cout << "[ leaf     ] R = " << rows << ": N = " << k.n << ", analysis front "
              << analysed[rows].max_front << ", flops " << analysed[rows].ops;
    if (rows <= 100) {  // the factorisation too (at R = 1000 without leaf chains it would take minutes)
      factorised[rows] = factor_and_solve(k, analysed[rows], rng);
      ASSERT_EQ(factorised[rows].flag, 0) << rows;
      std::cout << ", factorised front " << factorised[rows].maxfrt << " (" << factorised[rows].delayed
                << " delayed)";
    }
    std::cout << "\n";
  }
  for (int rows : {10, 100, 1000}) {
    EXPECT_LE(analysed[rows].max_front, analysed[1].max_front + 2) << rows;
    EXPECT_LE(analysed[rows].ops / rows, 1.2 * analysed[10].ops / 10) << rows;
  }
  EXPECT_LE(analysed[1].max_front, 12);  // no wider than RCM gave the seed (10-12)
  EXPECT_LE(factorised[100].maxfrt, factorised[10].maxfrt + 3);
  EXPECT_LE(factorised[100].maxfrt, analysed[100].max_front + 8);  // a few pivots of active rows delayed
}

// Correctness on the realistic value ranges: barrier terms from inactive (1e-8) to strongly active
// (1e8), a few active rows per stage (their multipliers are delayed to pair with an x), delta 0 (as
// Ipopt has it unless the Jacobian is rank deficient) or 1e-8. Inertia: exactly one negative
// eigenvalue per row.
TEST(LeafRows, SolvesWithTheRightInertia) {
  std::mt19937_64 rng(42);
  for (int rows : {1, 10, 100})
    for (double spread : {0.0, 4.0, 8.0})
      for (int active : {0, 2, 6})
        for (double delta : {0.0, 1e-8}) {
          const InequalityKkt k = inequality_kkt(kStages, rows, rng(), spread, active, delta);
          const Analysis an = analyse(k);
          const Factorisation f = factor_and_solve(k, an, rng);
          SCOPED_TRACE("R " + std::to_string(rows) + " spread " + std::to_string(spread) + " active " +
                       std::to_string(active) + " delta " + std::to_string(delta));
          ASSERT_EQ(f.flag, 0);
          EXPECT_EQ(f.negative, k.rows);
          EXPECT_LT(f.residual, spread > 5 ? 1e-10 : 1e-12);  // one solve; Ipopt refines on top
          // Delayed multipliers of active rows widen the front by about their number, never by R.
          EXPECT_LE(f.maxfrt, an.max_front + 3 * std::min(rows, active) + 4);
        }
}

// Ipopt numbers the variables as the NLP does; the order must not depend on that numbering (a core
// ordered by index would fall back to RCM's wide front).
TEST(LeafRows, FrontDoesNotDependOnTheNumbering) {
  InequalityKkt k = inequality_kkt(kStages, 100, 43);
  const int natural = analyse(k).max_front;
  std::vector<int> p(static_cast<size_t>(k.n));
  std::iota(p.begin(), p.end(), 0);
  std::mt19937_64 rng(44);
  std::shuffle(p.begin(), p.end(), rng);
  for (size_t e = 0; e < k.irn.size(); ++e) {
    k.irn[e] = p[static_cast<size_t>(k.irn[e] - 1)] + 1;
    k.jcn[e] = p[static_cast<size_t>(k.jcn[e] - 1)] + 1;
  }
  EXPECT_LE(analyse(k).max_front, natural + 2);
}

// Without leaves the order is reverse Cuthill-McKee's, unchanged: the plans of such problems stay
// bit for bit what they were. And any pattern (stars, paths, isolated pairs and vertices,
// duplicates, entries out of range) gets a permutation.
TEST(LeafRows, OrderIsRcmWithoutLeavesAndAlwaysAPermutation) {
  std::mt19937_64 rng(45);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 80);
    const bool leafless = trial % 2 == 0;
    std::vector<int> irn, jcn;
    for (int i = 0; i < n; ++i) irn.push_back(i + 1), jcn.push_back(i + 1);
    if (leafless) {
      for (int i = 0; i + 1 < n; ++i)  // a cycle (every degree >= 2) plus random chords
        irn.push_back(i + 2), jcn.push_back(i + 1);
      if (n > 2) irn.push_back(n), jcn.push_back(1);
    } else {
      for (int i = 1; i < n; ++i)  // a random tree: many leaves, chains and stars
        irn.push_back(i + 1), jcn.push_back(1 + static_cast<int>(rng() % static_cast<unsigned>(i)));
      irn.push_back(n + 3), jcn.push_back(1);  // out of range: ignored
    }
    for (int e = 0; e < n / 4; ++e) {
      const int i = 1 + static_cast<int>(rng() % static_cast<unsigned>(n));
      const int j = 1 + static_cast<int>(rng() % static_cast<unsigned>(n));
      if (leafless || unit(rng) < 0.5) irn.push_back(i), jcn.push_back(j), irn.push_back(j), jcn.push_back(i);
    }
    const Coordinates c{n, static_cast<int>(irn.size()), irn.data(), jcn.data(), 1};
    const std::vector<int> order = elimination_order(c);
    ASSERT_EQ(static_cast<int>(order.size()), n);
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    for (int v = 0; v < n; ++v) ASSERT_EQ(sorted[static_cast<size_t>(v)], v) << "trial " << trial;
    if (leafless) {
      EXPECT_TRUE(order == rcm_order(c)) << "trial " << trial;
    }
    EXPECT_LE(estimate(c, order).flops, estimate(c, rcm_order(c)).flops) << "trial " << trial;
  }
}

}  // namespace
}  // namespace armplan::kkt
