#pragma once
// armplan's sparse symmetric-indefinite LDL' solver (our own code; no HSL, MUMPS or Ipopt code).
//
// A frontal method over a bandwidth-reducing order:
//   * analysis: reverse Cuthill-McKee (from a pseudo-peripheral vertex of every connected component)
//     on the symmetrised pattern; the multiple-shooting KKT matrix becomes block-banded in time;
//     inequality rows (slack and multiplier, "leaf chains") are taken out and each is assembled
//     just before its first neighbour in that order, so that it does not widen the front;
//   * factorisation: variables are assembled one by one (an original entry is added when the first
//     of its two variables is assembled) into a dense front; a variable whose row is assembled is
//     "fully summed" and may be eliminated. Pivots are chosen among fully-summed variables with a
//     threshold test on their whole remaining column (which lives in the front): a 1x1 pivot if
//     |d| >= u * max off-diagonal, else a 2x2 pivot with its largest fully-summed partner
//     (Bunch-Kaufman style, the threshold test on |D^-1| times the column maxima); a candidate that
//     fails is delayed (it stays in the front until later assemblies make it acceptable). When all
//     variables are assembled and no candidate passes, Bunch-Parlett complete pivoting on the
//     front (alpha = 0.6404) always finds a stable pivot. A fully-summed column whose entries are
//     all <= zero_tolerance is a zero pivot: rank deficiency, reported, and solved as 0.
//   * inertia from the signs of the 1x1 pivots and of the 2x2 blocks (det < 0: one negative;
//     det > 0, trace < 0: two), by Sylvester's law.
// Cost: with front width f (about the bandwidth of the order, plus delayed pivots) time
// O(sum f^2) = O(N f^2) and storage O(N f); for the shooting KKT f is a couple of stages (~20-60),
// independent of the horizon K, so both are linear in K.
//
// Everything here is reentrant: no globals, all state in the arguments (the MA27 layer at the end
// keeps per-thread caches of the last pattern, see ma27.cpp; a result never depends on them).

#include <cstddef>
#include <cstdint>
#include <vector>

namespace armplan::kkt {

// A symmetric matrix in coordinate form: entries (row[e], col[e]) with index base `base`
// (0 or 1), either triangle or both, duplicates summed; entries out of range are ignored.
struct Coordinates {
  int n = 0;
  int nz = 0;
  const int* row = nullptr;
  const int* col = nullptr;
  int base = 0;
};

// Reverse Cuthill-McKee: order[p] is the variable (0-based) assembled p-th.
std::vector<int> rcm_order(const Coordinates& pattern);

// The analysis' order. Ipopt's augmented system gives every inequality row i a slack s_i, adjacent
// to its multiplier y_i only, and y_i is adjacent to the few x the row touches. RCM puts all rows
// of a stage in one level, so the front (and the cost, cubically) grows with the rows per stage.
// Here "leaves" (degree 1, like s_i) and their "heads" (like y_i; an independent set whose other
// neighbours are all in the core) are taken out, the core keeps its place in RCM's order, and each
// chain (leaves, head) is assembled just before the first of the head's core neighbours: when it
// comes, those neighbours are in the front or enter it, and the chain is eliminated at once. The
// front is then the core's plus the head's neighbours not yet in it, whatever the number of rows:
// the cost is linear in the rows. Without leaves, or when the estimate (flops) is no better, it is
// RCM's order, unchanged.
// With a deadline (steady_clock ns since its epoch; 0: none), elimination_order and estimate read
// the clock at their start and after every ~64 k vertices and entries visited, and throw
// AnalysisDeadlinePassed once it has passed.
struct AnalysisDeadlinePassed {};
std::vector<int> elimination_order(const Coordinates& pattern, std::int64_t deadline_ns = 0);

// Storage and work of the order if every variable could be eliminated as soon as it is assembled.
struct SymbolicEstimate {
  std::int64_t reals = 0;
  std::int64_t ints = 0;
  int max_front = 0;
  double flops = 0.0;
};
SymbolicEstimate estimate(const Coordinates& pattern, const std::vector<int>& order, std::int64_t deadline_ns = 0);

struct LdlOptions {
  double pivot_threshold = 0.01;  // u in [0, 0.5]
  double zero_tolerance = 0.0;    // a fully-summed column with all |entries| <= this is a zero pivot
  int front_hint = 0;             // expected largest front (saves regrowing the dense front)
  // std::chrono::steady_clock time (ns since its epoch) past which a factorisation stops, its
  // factor unwritten (FactorSize::deadline_passed); 0: none. The clock is read at the start and
  // then every ~64 k operations of wide fronts and long pivot rows (tens of microseconds): a front
  // that grows to thousands (degenerate rows) makes one factorisation take seconds, longer than a
  // plan's whole time limit, while the seed's fronts of 10-20 take microseconds.
  std::int64_t deadline_ns = 0;
};

struct FactorStats {
  int negative = 0;     // negative eigenvalues (among the non-zero pivots)
  int rank = 0;         // n minus the zero pivots
  int two_by_two = 0;   // 2x2 pivots
  int delayed = 0;      // pivots eliminated after a later variable had been assembled
  int forced = 0;       // Bunch-Parlett steps taken after the threshold test failed everywhere
  int max_front = 0;
};

// What a factorisation wrote into caller arrays of given capacities (e.g. Ipopt's MA27 A and IW).
// Entries beyond a capacity are counted, not stored: when `fits` is false the arrays hold no
// factor (solve refuses them) and `reals`/`ints` are the sizes needed.
struct FactorSize {
  std::int64_t reals = 0, ints = 0;
  bool fits = false;
  bool deadline_passed = false;  // stopped at LdlOptions::deadline_ns: no factor, sizes meaningless
};

// The pattern-only part of a factorisation in a given order: every entry bucketed by the assembly
// step of the first of its two variables. Ipopt factorises one pattern many times with new values;
// built once, it turns each factorisation's O(NZ + N) bucket sort into a gather.
struct Assembly {
  int n = 0;
  std::vector<int> order;  // order[p]: the variable assembled p-th
  std::vector<int> start;  // n + 1: the entries of step p are start[p] .. start[p + 1] - 1
  std::vector<int> other;  // per bucketed entry: the variable that is not order[p]
  std::vector<int> entry;  // per bucketed entry: its index in the coordinate list (values)
};
// Precondition: order is a permutation of 0 .. n-1 (n = matrix.n).
void prepare_assembly(const Coordinates& matrix, const std::vector<int>& order, Assembly& out);

// Memory a factorisation works in (the dense front, scratch lists), kept between factorisations so
// that they allocate nothing once warm. It carries no state that affects a result. Not shared:
// one per thread (or per concurrent caller).
class FactorWorkspace {
 public:
  FactorWorkspace();
  ~FactorWorkspace();
  FactorWorkspace(const FactorWorkspace&) = delete;
  FactorWorkspace& operator=(const FactorWorkspace&) = delete;
  struct Impl;
  Impl& impl() { return *impl_; }
  void release();             // frees everything (the next factorisation allocates again)
  std::size_t bytes() const;  // memory held

 private:
  Impl* impl_;
};

// Factorises the matrix the assembly was prepared from, with `values` (one per coordinate entry),
// straight into the caller's arrays (layout private to this library; `solve` reads them). `values`
// may alias `reals`: they are read before anything is written. Throws std::bad_alloc only.
FactorSize factorize_assembled(const Assembly& assembly, const double* values, const LdlOptions& options,
                               double* reals, std::int64_t reals_capacity, int* ints, std::int64_t ints_capacity,
                               FactorStats& stats, FactorWorkspace& workspace);

// Marks arrays of `ints_size` ints as holding no factorisation (solve refuses them until a
// factorisation that fits is written there).
void invalidate(int* ints, std::int64_t ints_size);

// Solves A x = b in place (rhs: n values, b on entry, x on return; zero pivots give x = 0 there).
// `reals_size`/`ints_size` are the arrays' lengths. Returns false, rhs untouched, unless the arrays
// hold a factorisation of order n that lies within those lengths (none was written, one did not fit,
// or they were invalidated since), so that nothing is read beyond them.
bool solve(const double* reals, std::int64_t reals_size, const int* ints, std::int64_t ints_size, int n, double* rhs);

// MA27's calling sequence (Fortran conventions: 1-based indices, INFO(1..20), ICNTL(1..30),
// CNTL(1..5)), implemented with the routines above. Ipopt 3.11's Ma27TSolverInterface uses:
//   analyse: IKEEP (3N) and NSTEPS carry the analysis forward (IW is discarded); INFO(5)/INFO(6)
//            are the recommended LA/LIW (Ipopt allocates 5x).
//   factor:  A holds the NZ values on entry and the factor on return; INFO(1) = 0, 3 (rank
//            deficient, rank in INFO(2)), -3/-4 (LIW/LA too small, the size needed in INFO(2));
//            INFO(15) = negative eigenvalues; MAXFRT sizes the solve's W.
//   solve:   RHS overwritten by the solution; all NaN when A/IW (of lengths LA/LIW) hold no factor of
//            order N, e.g. after a factorisation that ended -3/-4 (or any other error).
// Our control values: CNTL(1) pivot threshold (Ipopt sets its ma27_pivtol there), CNTL(3) zero
// tolerance, CNTL(4) a floor on the pivot threshold (ours; default 0.01, so Ipopt's 1e-8 does not
// make the factorisation unstable). ICNTL is unused.
void ma27_defaults(int* icntl, double* cntl);
void ma27_analyse(int n, int nz, const int* irn, const int* jcn, int* ikeep, int* nsteps, int iflag,
                  const double* cntl, int* info, double* ops);
void ma27_factor(int n, int nz, const int* irn, const int* jcn, double* a, int la, int* iw, int liw,
                 const int* ikeep, int* maxfrt, const double* cntl, int* info);
void ma27_solve(int n, const double* a, int la, const int* iw, int liw, double* rhs);
// The calling thread's later ma27_factor calls stop once std::chrono::steady_clock passes this
// (ns since its epoch; 0: never), with INFO(1) = -11, which Ipopt treats as a fatal error: a
// factorisation is the one part of a solve Ipopt's callbacks cannot interrupt.
void set_factor_deadline(std::int64_t steady_clock_ns);

}  // namespace armplan::kkt
