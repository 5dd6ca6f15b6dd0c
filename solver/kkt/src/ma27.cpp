// MA27's calling sequence on top of our frontal LDL' (see ldl.hpp for the conventions Ipopt relies on).
#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <limits>
#include <new>

#include "armplan/kkt/ldl.hpp"

namespace armplan::kkt {
namespace {

constexpr int kOutOfMemory = -9;   // our code for std::bad_alloc; Ipopt treats it as fatal
constexpr int kBadPivotOrder = -8; // IKEEP does not hold a permutation
constexpr int kDeadlinePassed = -11;  // set_factor_deadline's time passed; Ipopt treats it as fatal

// The calling thread's deadline for its factorisations (set_factor_deadline): Ipopt's MA27
// interface has no argument that could carry it.
thread_local std::int64_t t_factor_deadline_ns = 0;

int clamp_int(std::int64_t v) { return static_cast<int>(std::min<std::int64_t>(v, INT_MAX)); }

// order[p] from IKEEP's second column (1-based); empty when it is not a permutation.
std::vector<int> order_from(const int* keep, int n) {
  std::vector<int> order(static_cast<size_t>(n));
  std::vector<char> seen(static_cast<size_t>(n), 0);
  for (int k = 0; k < n; ++k) {
    const int v = keep[k] - 1;
    if (v < 0 || v >= n || seen[v]) return {};
    seen[v] = 1;
    order[k] = v;
  }
  return order;
}

// Ipopt analyses and factorises one pattern again and again: every factorisation of a solve has
// the same pattern, and a re-optimisation (every warm MPC step) rebuilds Ipopt's linear solver and
// analyses the same pattern once more. Each thread keeps the last pattern it saw with its analysis
// and with the assembly (entry buckets) of its factorisation; another pattern replaces them. Per
// thread, so Ipopt instances in several threads share nothing. A cached result is the one
// recomputing would give: the analysis is a function of the pattern, the assembly of the pattern
// and the order.
struct Pattern {
  int n = -1, nz = -1;
  std::vector<int> irn, jcn;

  bool is(int n_, int nz_, const int* irn_, const int* jcn_) const {
    return n == n_ && nz == nz_ && std::equal(irn.begin(), irn.end(), irn_) && std::equal(jcn.begin(), jcn.end(), jcn_);
  }
  void set(int n_, int nz_, const int* irn_, const int* jcn_) {
    n = -1;  // invalid until complete (an allocation may throw)
    irn.assign(irn_, irn_ + nz_);
    jcn.assign(jcn_, jcn_ + nz_);
    nz = nz_;
    n = n_;
  }
  void clear() { n = -1; }
};

struct AnalysisCache {
  Pattern pattern;
  std::vector<int> ikeep;  // 3N
  int info[20] = {};
  double ops = 0.0;
};

// A thread keeps at most this much front memory between factorisations (a KKT system of ours needs
// ~100 KiB; a rare huge one should not pin its memory for the thread's lifetime).
constexpr std::size_t kKeptWorkspaceBytes = 16u << 20;

struct FactorCache {
  Pattern pattern;
  std::vector<int> keep_order;  // IKEEP(:, 2) the assembly was prepared for
  Assembly assembly;
  FactorWorkspace workspace;
};

AnalysisCache& analysis_cache() {
  thread_local AnalysisCache cache;
  return cache;
}

FactorCache& factor_cache() {
  thread_local FactorCache cache;
  return cache;
}

}  // namespace

void ma27_defaults(int* icntl, double* cntl) {
  std::fill(icntl, icntl + 30, 0);
  icntl[0] = 6;  // error stream (unused: we never print)
  icntl[1] = 6;  // diagnostic stream (unused)
  std::fill(cntl, cntl + 5, 0.0);
  cntl[0] = 0.1;   // pivot threshold u
  cntl[1] = 1.0;   // unused
  cntl[2] = 0.0;   // zero tolerance: only exactly zero columns are zero pivots
  cntl[3] = 0.01;  // floor on the pivot threshold (ours)
}

void ma27_analyse(int n, int nz, const int* irn, const int* jcn, int* ikeep, int* nsteps, int iflag,
                  const double*, int* info, double* ops) {
  std::fill(info, info + 20, 0);
  if (n < 1) {
    info[0] = -1;
    info[1] = n;
    return;
  }
  if (nz < 0) {
    info[0] = -2;
    info[1] = nz;
    return;
  }
  AnalysisCache& cache = analysis_cache();
  if (iflag != 1 && cache.pattern.is(n, nz, irn, jcn)) {
    std::copy(cache.ikeep.begin(), cache.ikeep.end(), ikeep);
    *nsteps = n;
    std::copy(cache.info, cache.info + 20, info);
    if (ops) *ops = cache.ops;
    return;
  }
  try {
    int out_of_range = 0;
    for (int e = 0; e < nz; ++e)
      if (irn[e] < 1 || irn[e] > n || jcn[e] < 1 || jcn[e] > n) ++out_of_range;
    const Coordinates pattern{n, nz, irn, jcn, 1};
    std::vector<int> order;
    if (iflag == 1) {
      // A given pivot order: IKEEP(i, 1) is the position of variable i.
      std::vector<int> by_position(static_cast<size_t>(n), 0);
      for (int v = 0; v < n; ++v) {
        const int p = ikeep[v] - 1;
        if (p < 0 || p >= n || by_position[p] != 0) {
          info[0] = kBadPivotOrder;
          return;
        }
        by_position[p] = v + 1;
      }
      order = order_from(by_position.data(), n);
    } else {
      order = elimination_order(pattern, t_factor_deadline_ns);
    }
    // IKEEP: position of each variable, the order, and (third column) the largest front.
    const SymbolicEstimate est = estimate(pattern, order, t_factor_deadline_ns);
    for (int p = 0; p < n; ++p) {
      ikeep[order[p]] = p + 1;
      ikeep[n + p] = order[p] + 1;
      ikeep[2 * n + p] = 0;
    }
    ikeep[2 * n] = est.max_front;
    *nsteps = n;
    // Room for a few delayed pivots beyond the estimate (Ipopt allocates five times these).
    info[4] = clamp_int(est.reals + est.reals / 4 + n + 16);
    info[5] = clamp_int(est.ints + est.ints / 4 + n + 16);
    info[6] = est.max_front;
    if (ops) *ops = est.flops;
    if (out_of_range > 0) {
      info[0] = 1;  // warning, as MA27: those entries are ignored
      info[1] = out_of_range;
    }
    if (iflag != 1) {
      cache.pattern.clear();
      cache.ikeep.assign(ikeep, ikeep + 3 * static_cast<size_t>(n));
      std::copy(info, info + 20, cache.info);
      cache.ops = est.flops;
      cache.pattern.set(n, nz, irn, jcn);
    }
  } catch (const std::bad_alloc&) {
    cache.pattern.clear();
    info[0] = kOutOfMemory;
  } catch (const AnalysisDeadlinePassed&) {
    cache.pattern.clear();
    info[0] = kDeadlinePassed;
  }
}

void ma27_factor(int n, int nz, const int* irn, const int* jcn, double* a, int la, int* iw, int liw,
                 const int* ikeep, int* maxfrt, const double* cntl, int* info) {
  std::fill(info, info + 20, 0);
  // A now holds new values, not the factor a previous call may have left in these arrays: whatever
  // this call ends with, IW marks no factor until a factorisation that fits writes one.
  invalidate(iw, liw);
  if (n < 1) {
    info[0] = -1;
    info[1] = n;
    return;
  }
  if (nz < 0) {
    info[0] = -2;
    info[1] = nz;
    return;
  }
  if (la < nz) {
    info[0] = -4;
    info[1] = nz;
    return;
  }
  if (t_factor_deadline_ns != 0 &&
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
              .count() > t_factor_deadline_ns) {
    info[0] = kDeadlinePassed;  // before the assembly map of a new pattern, which can take tens of ms
    return;
  }
  try {
    FactorCache& cache = factor_cache();
    const int* keep_order = ikeep + n;
    if (!cache.pattern.is(n, nz, irn, jcn) || !std::equal(cache.keep_order.begin(), cache.keep_order.end(), keep_order)) {
      cache.pattern.clear();
      const std::vector<int> order = order_from(keep_order, n);
      if (order.empty()) {
        info[0] = kBadPivotOrder;
        return;
      }
      prepare_assembly(Coordinates{n, nz, irn, jcn, 1}, order, cache.assembly);
      cache.keep_order.assign(keep_order, keep_order + n);
      cache.pattern.set(n, nz, irn, jcn);
    }
    LdlOptions options;
    options.pivot_threshold = std::max(cntl[0], cntl[3]);
    options.zero_tolerance = cntl[2];
    options.front_hint = ikeep[2 * n];  // the analysis' largest front
    options.deadline_ns = t_factor_deadline_ns;
    FactorStats stats;
    // The values are read (into the entry buckets) before the factor overwrites A.
    const FactorSize size = factorize_assembled(cache.assembly, a, options, a, la, iw, liw, stats, cache.workspace);
    if (cache.workspace.bytes() > kKeptWorkspaceBytes) cache.workspace.release();
    if (size.deadline_passed) {
      info[0] = kDeadlinePassed;
      return;
    }
    // -4 before -3: Ipopt grows the other array by its factor in either case.
    if (size.reals > la) {
      info[0] = -4;
      info[1] = clamp_int(size.reals);
      return;
    }
    if (size.ints > liw) {
      info[0] = -3;
      info[1] = clamp_int(size.ints);
      return;
    }
    *maxfrt = std::max(1, stats.max_front);
    if (stats.rank < n) {
      info[0] = 3;
      info[1] = stats.rank;
    }
    info[8] = clamp_int(size.reals);
    info[9] = clamp_int(size.ints);
    info[10] = stats.delayed;
    info[13] = stats.two_by_two;
    info[14] = stats.negative;
  } catch (const std::bad_alloc&) {
    factor_cache().pattern.clear();
    factor_cache().workspace.release();
    info[0] = kOutOfMemory;
  }
}

void set_factor_deadline(std::int64_t steady_clock_ns) { t_factor_deadline_ns = steady_clock_ns; }

void ma27_solve(int n, const double* a, int la, const int* iw, int liw, double* rhs) {
  if (!solve(a, la, iw, liw, n, rhs)) std::fill(rhs, rhs + n, std::numeric_limits<double>::quiet_NaN());
}

}  // namespace armplan::kkt
