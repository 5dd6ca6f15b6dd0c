// The frontal LDL' factorisation with threshold 1x1/2x2 pivoting and delayed pivots (see ldl.hpp).
#include <algorithm>
#include <chrono>
#include <climits>
#include <cmath>
#include <limits>
#include <new>

#include "armplan/kkt/ldl.hpp"

namespace armplan::kkt {
namespace {

constexpr int kMagic = 0x4c444c54;
// ints: [0] magic, [1] n, [2] steps, [3] offset of the step table, [4] reals used, [5] ints used.
constexpr int kHeader = 6;
constexpr double kBunchParlettAlpha = 0.6404;  // (1 + sqrt(17)) / 8
constexpr double kDetRelative = 1e-14;  // a 2x2 block whose determinant cancels to this is refused
constexpr int kNotAssembled = INT_MAX;
// Operations (entries updated or scanned) between two readings of the clock for the deadline.
constexpr std::int64_t kOperationsPerClockReading = 1 << 16;
// Work counted for the deadline: fronts this wide (the candidates' scans, where the tests that
// fail are most of the work) and pivots with more rows than this (their Schur updates).
constexpr int kWideFront = 64;
constexpr int kNarrowPivot = 16;
struct DeadlinePassed {};

}  // namespace

// The dense frontal matrix (full symmetric storage, column-major with leading dimension cap) and
// the scratch lists of one factorisation, kept between factorisations.
struct FactorWorkspace::Impl {
  int cap = 0;
  std::vector<double> f;
  std::vector<int> var, when, slot_of, pending, rows, table;
  std::vector<char> dirty;
  std::vector<double> value, l1, l2;
};

FactorWorkspace::FactorWorkspace() : impl_(new Impl) {}
FactorWorkspace::~FactorWorkspace() { delete impl_; }
void FactorWorkspace::release() { *impl_ = Impl{}; }
std::size_t FactorWorkspace::bytes() const {
  const Impl& w = *impl_;
  return w.f.capacity() * sizeof(double) + w.value.capacity() * sizeof(double) +
         (w.var.capacity() + w.when.capacity() + w.slot_of.capacity() + w.pending.capacity() + w.rows.capacity() +
          w.table.capacity()) * sizeof(int) +
         (w.l1.capacity() + w.l2.capacity()) * sizeof(double) + w.dirty.capacity();
}

namespace {

// Where the factor goes: caller-provided arrays (Ipopt's A and IW). Past their capacity entries
// are only counted, so that one run tells the size needed.
class Sink {
 public:
  Sink(double* r, std::int64_t rcap, int* i, std::int64_t icap) : r_(r), i_(i), rcap_(rcap), icap_(icap) {}
  void real(double v) {
    if (rn_ < rcap_) r_[rn_] = v;
    ++rn_;
  }
  void integer(int v) {
    if (in_ < icap_) i_[in_] = v;
    ++in_;
  }
  // Room for m values at once, or nullptr (then they are only counted).
  double* reals(int m) {
    double* at = rn_ + m <= rcap_ ? r_ + rn_ : nullptr;
    rn_ += m;
    return at;
  }
  int* ints(int m) {
    int* at = in_ + m <= icap_ ? i_ + in_ : nullptr;
    in_ += m;
    return at;
  }
  void set_integer(std::int64_t at, int v) {
    if (at < icap_) i_[at] = v;
  }
  std::int64_t reals() const { return rn_; }
  std::int64_t ints() const { return in_; }
  bool fits() const { return rn_ <= rcap_ && in_ <= icap_; }

 private:
  double* r_;
  int* i_;
  std::int64_t rcap_, icap_, rn_ = 0, in_ = 0;
};

class Factoriser {
 public:
  Factoriser(int n, const LdlOptions& o, Sink& out, FactorStats& stats, FactorWorkspace::Impl& w)
      : n_(n), u_(std::clamp(o.pivot_threshold, 0.0, 0.5)), ztol_(std::max(0.0, o.zero_tolerance)),
        deadline_ns_(o.deadline_ns), next_reading_(o.deadline_ns != 0 ? 0 : std::numeric_limits<std::int64_t>::max()),
        out_(out), stats_(stats), w_(w) {
    stats_ = FactorStats{};
    stats_.rank = n;
    for (int k = 0; k < kHeader; ++k) out_.integer(0);
    w_.slot_of.assign(static_cast<size_t>(n), -1);
    w_.pending.clear();
    w_.table.clear();
    w_.table.reserve(2 * static_cast<size_t>(n));
    reserve(std::max(16, o.front_hint));
  }

  // Assembly step p: variable v's entries (with the variables `other`) are added to the front, v
  // becomes fully summed, and every variable coupled to it in the front may now pair with it.
  void assemble(int p, int v, const int* other, const double* value, int count) {
    const int s = w_.slot_of[v] >= 0 ? w_.slot_of[v] : add(v);
    w_.when[s] = p;
    for (int e = 0; e < count; ++e) {
      const int w = other[e];
      const int sw = w_.slot_of[w] >= 0 ? w_.slot_of[w] : add(w);
      at(s, sw) += value[e];
      if (sw != s) at(sw, s) += value[e];
      w_.dirty[sw] = 1;
    }
    // Only candidates (fully-summed variables not yet eliminated) are ever tested, and a variable
    // joins them dirty: mark the delayed ones coupled to v, which may now pass as a 2x2 with it.
    const double* col = column(s);
    for (int c : w_.pending) {
      const int sc = w_.slot_of[c];
      if (col[sc] != 0.0) w_.dirty[sc] = 1;
    }
    w_.pending.push_back(v);
    w_.dirty[s] = 1;
  }

  // Eliminates every acceptable fully-summed variable after assembly step p; with `all_assembled`
  // it eliminates everything that is left. Candidates are tried oldest first (delayed pivots
  // leave the front as soon as they can); a candidate is re-tested only once its column changed
  // (or a variable coupled to it was assembled). A 2x2 partner's column may change without
  // marking the candidate: the pair is then found from the partner's side, or later; that affects
  // which stable pivot is taken, never stability, and the final Bunch-Parlett step always
  // completes the factorisation.
  // Throws DeadlinePassed once LdlOptions::deadline_ns has passed (see count()).
  void eliminate(int p, bool all_assembled) {
    stats_.max_front = std::max(stats_.max_front, size_);
    if (size_ > kWideFront) count(static_cast<std::int64_t>(size_) * static_cast<std::int64_t>(w_.pending.size()));
    while (size_ > 0) {
      bool done = false;
      for (size_t k = 0; k < w_.pending.size() && !done; ++k) {
        const int c = w_.slot_of[w_.pending[k]];
        if (!w_.dirty[c]) continue;
        if (try_pivot(c, p)) {
          done = true;
        } else {
          w_.dirty[c] = 0;
        }
      }
      if (done) continue;
      if (!all_assembled) return;
      forced_pivot(p);
    }
  }

  // The header is what solve() trusts: written only when the whole factor fit. Otherwise its first
  // entry stays the 0 the constructor wrote (or the arrays have no room even for that), the sizes
  // needed go back to the caller (MA27's -3/-4), and a solve on these arrays refuses instead of
  // reading steps that were never stored.
  void finish() {
    check_int_range(out_.ints() + static_cast<std::int64_t>(w_.table.size()));
    const int table_at = static_cast<int>(out_.ints());
    for (int v : w_.table) out_.integer(v);
    check_int_range(out_.reals());
    if (!out_.fits()) return;
    out_.set_integer(0, kMagic);
    out_.set_integer(1, n_);
    out_.set_integer(2, static_cast<int>(w_.table.size() / 2));
    out_.set_integer(3, table_at);
    out_.set_integer(4, static_cast<int>(out_.reals()));
    out_.set_integer(5, static_cast<int>(out_.ints()));
  }

 private:
  static void check_int_range(std::int64_t s) {
    if (s > static_cast<std::int64_t>(INT_MAX)) throw std::bad_alloc();
  }

  double& at(int i, int j) { return w_.f[static_cast<size_t>(i) + static_cast<size_t>(j) * cap_]; }
  double* column(int j) { return w_.f.data() + static_cast<size_t>(j) * cap_; }

  // Exception-safe: the workspace's capacity changes only once its front and lists have it (here
  // and in grow), so the lists always hold w_.cap entries and a std::bad_alloc leaves the workspace
  // consistent for the next factorisation.
  void reserve(int cap) {
    if (w_.cap < cap) {
      // Nothing outside the live front is ever read: the old contents need not survive.
      resize_lists(static_cast<size_t>(cap));
      std::vector<double> f(static_cast<size_t>(cap) * cap, 0.0);
      w_.f.swap(f);
      w_.cap = cap;
    }
    cap_ = w_.cap;
  }

  void grow() {
    const int cap = std::max(16, 2 * cap_);
    resize_lists(static_cast<size_t>(cap));
    std::vector<double> f(static_cast<size_t>(cap) * cap, 0.0);
    for (int j = 0; j < size_; ++j) std::copy(column(j), column(j) + size_, f.data() + static_cast<size_t>(j) * cap);
    w_.f.swap(f);
    cap_ = w_.cap = cap;
  }

  void resize_lists(size_t cap) {
    auto at_least = [cap](auto& v) {
      if (v.size() < cap) v.resize(cap);
    };
    at_least(w_.var), at_least(w_.when), at_least(w_.dirty), at_least(w_.rows), at_least(w_.l1), at_least(w_.l2);
  }

  int add(int v) {
    if (size_ == cap_) grow();
    const int s = size_++;
    double* cs = column(s);
    for (int j = 0; j < size_; ++j) cs[j] = 0.0;
    for (int j = 0; j < s; ++j) at(s, j) = 0.0;
    w_.var[s] = v;
    w_.when[s] = kNotAssembled;
    w_.dirty[s] = 1;
    w_.slot_of[v] = s;
    return s;
  }

  // Removes slot s, moving the last slot into its place.
  void remove(int s) {
    const int last = size_ - 1;
    w_.slot_of[w_.var[s]] = -1;
    if (s != last) {
      double* cs = column(s);
      const double* cl = column(last);
      for (int j = 0; j < last; ++j) {
        if (j == s) continue;
        cs[j] = cl[j];
        at(s, j) = at(last, j);
      }
      cs[s] = cl[last];
      w_.var[s] = w_.var[last];
      w_.when[s] = w_.when[last];
      w_.dirty[s] = w_.dirty[last];
      w_.slot_of[w_.var[s]] = s;
    }
    size_ = last;
  }

  void retire(int s) {
    const int v = w_.var[s];
    w_.pending.erase(std::find(w_.pending.begin(), w_.pending.end(), v));
    remove(s);
  }

  // The off-diagonal rows where column c is non-zero, into w_.rows, and the largest |F(k, c)|
  // among them (one pass serves the threshold test and the pivot); their count.
  int nonzero_rows(int c, double& max_abs) {
    const double* col = column(c);
    int* rows = w_.rows.data();
    int m = 0;
    max_abs = 0.0;
    for (int k = 0; k < size_; ++k)
      if (col[k] != 0.0 && k != c) rows[m++] = k, max_abs = std::max(max_abs, std::fabs(col[k]));
    return m;
  }

  // The largest |F(k, c)| over k != c, k != skip.
  double column_max(int c, int skip) {
    double g = 0.0;
    const double* col = column(c);
    for (int k = 0; k < size_; ++k)
      if (k != c && k != skip) g = std::max(g, std::fabs(col[k]));
    return g;
  }

  bool try_pivot(int c, int p) {
    const double* cc = column(c);
    double g = 0.0;
    const int m = nonzero_rows(c, g);
    const int* rows = w_.rows.data();
    const double a = cc[c];
    if (std::max(std::fabs(a), g) <= ztol_) {
      zero_pivot(c, p);
      return true;
    }
    if (std::fabs(a) > ztol_ && std::fabs(a) >= u_ * g) {
      pivot1(c, p, m);
      return true;
    }
    // The fully-summed partner of largest |F(k, c)|.
    int j = -1;
    double best = -1.0;
    for (int r = 0; r < m; ++r) {
      const int k = rows[r];
      const double v = std::fabs(cc[k]);
      if (w_.when[k] <= p && v > best) best = v, j = k;
    }
    if (j < 0) return false;
    const double b = cc[j], d = at(j, j);
    if (std::fabs(b) <= ztol_) return false;
    const double det = a * d - b * b;
    if (!(std::fabs(det) > kDetRelative * std::max(std::fabs(a * d), b * b))) return false;
    // gc = max |F(k, c)| over k != c, j: g unless b is that maximum (exactly the full scan's value).
    double gc = g;
    if (!(std::fabs(b) < g)) {
      gc = 0.0;
      for (int r = 0; r < m; ++r)
        if (rows[r] != j) gc = std::max(gc, std::fabs(cc[rows[r]]));
    }
    const double lim = std::fabs(det);
    // The test below with gj = 0: rounding is monotonic, so failing this fails the test, and the
    // partner's column need not be scanned (a delayed pivot is re-tested after every change to
    // its column: in a wide front most of the work is these failing tests).
    if (!(u_ * (std::fabs(d) * gc) <= lim && u_ * (std::fabs(b) * gc) <= lim)) return false;
    const double gj = column_max(j, c);
    if (u_ * (std::fabs(d) * gc + std::fabs(b) * gj) <= lim && u_ * (std::fabs(b) * gc + std::fabs(a) * gj) <= lim) {
      pivot2(c, j, p);
      return true;
    }
    return false;
  }

  // Bunch-Parlett on a front of fully-summed variables: always succeeds.
  void forced_pivot(int p) {
    ++stats_.forced;
    const int f = size_;
    count(static_cast<std::int64_t>(f) * f);
    int i0 = 0, r0 = -1, t0 = -1;
    double a0 = -1.0, b0 = 0.0;
    for (int j = 0; j < f; ++j) {
      const double* col = column(j);
      if (std::fabs(col[j]) > a0) a0 = std::fabs(col[j]), i0 = j;
      for (int i = j + 1; i < f; ++i)
        if (std::fabs(col[i]) > b0) b0 = std::fabs(col[i]), r0 = i, t0 = j;
    }
    if (std::max(a0, b0) <= ztol_) {
      zero_pivot(i0, p);
    } else if (a0 >= kBunchParlettAlpha * b0) {
      double g = 0.0;
      pivot1(i0, p, nonzero_rows(i0, g));
    } else {
      pivot2(t0, r0, p);
    }
  }

  void begin_step(int kind, int v1, int v2, int p, int slot1, int slot2) {
    check_int_range(out_.ints() + 8);
    check_int_range(out_.reals() + 8);
    w_.table.push_back(static_cast<int>(out_.ints()));
    w_.table.push_back(static_cast<int>(out_.reals()));
    if (int* h = out_.ints(4)) h[0] = kind, h[1] = v1, h[2] = v2, h[3] = 0;  // h[3]: the row count, set later
    if (w_.when[slot1] < p) ++stats_.delayed;
    if (slot2 >= 0 && w_.when[slot2] < p) ++stats_.delayed;
  }

  void zero_pivot(int s, int p) {
    begin_step(0, w_.var[s], -1, p, s, -1);
    --stats_.rank;
    retire(s);
  }

  // Writes the step's row variables and its m values per L column (from w_.l1, w_.l2).
  void write_rows(std::int64_t header, int m, int columns) {
    check_int_range(out_.ints() + m);
    check_int_range(out_.reals() + static_cast<std::int64_t>(columns) * m);
    const int* rows = w_.rows.data();
    if (int* out = out_.ints(m))
      for (int k = 0; k < m; ++k) out[k] = w_.var[rows[k]];
    if (double* out = out_.reals(m)) std::copy(w_.l1.data(), w_.l1.data() + m, out);
    if (columns == 2)
      if (double* out = out_.reals(m)) std::copy(w_.l2.data(), w_.l2.data() + m, out);
    out_.set_integer(header, m);
  }

  // A 1x1 pivot on slot s, whose off-diagonal non-zero rows (m of them) are in w_.rows.
  void pivot1(int s, int p, int m) {
    const double d = at(s, s);
    if (d < 0) ++stats_.negative;
    begin_step(1, w_.var[s], -1, p, s, -1);
    const std::int64_t header = out_.ints() - 1;
    const double dinv = 1.0 / d;
    out_.real(dinv);
    const double* cs = column(s);
    const int* rows = w_.rows.data();
    double* l = w_.l1.data();
    for (int k = 0; k < m; ++k) l[k] = cs[rows[k]] * dinv;
    write_rows(header, m, 1);
    // Schur update where the pivot's column is non-zero: F(i, j) -= l(i) * F(s, j).
    for (int kj = 0; kj < m; ++kj) {
      const int j = rows[kj];
      const double c = cs[j];
      double* col = column(j);
      for (int ki = 0; ki < m; ++ki) col[rows[ki]] -= l[ki] * c;
      w_.dirty[j] = 1;
    }
    retire(s);
    if (m > kNarrowPivot) count(static_cast<std::int64_t>(m) * m);
  }

  void pivot2(int s, int t, int p) {
    const double a = at(s, s), b = at(t, s), d = at(t, t);
    const double det = a * d - b * b;
    if (det < 0) {
      ++stats_.negative;
    } else if (a + d < 0) {
      stats_.negative += 2;
    }
    ++stats_.two_by_two;
    begin_step(2, w_.var[s], w_.var[t], p, s, t);
    const std::int64_t header = out_.ints() - 1;
    const double i00 = d / det, i01 = -b / det, i11 = a / det;
    if (double* r = out_.reals(3)) r[0] = i00, r[1] = i01, r[2] = i11;
    const double* cs = column(s);
    const double* ct = column(t);
    int* rows = w_.rows.data();
    double* l1 = w_.l1.data();
    double* l2 = w_.l2.data();
    int m = 0;
    for (int i = 0; i < size_; ++i) {
      if (i == s || i == t || (cs[i] == 0.0 && ct[i] == 0.0)) continue;
      rows[m] = i;
      l1[m] = cs[i] * i00 + ct[i] * i01;
      l2[m] = cs[i] * i01 + ct[i] * i11;
      ++m;
    }
    write_rows(header, m, 2);
    for (int kj = 0; kj < m; ++kj) {
      const int j = rows[kj];
      const double c1 = cs[j], c2 = ct[j];
      double* col = column(j);
      for (int ki = 0; ki < m; ++ki) col[rows[ki]] -= l1[ki] * c1 + l2[ki] * c2;
      w_.dirty[j] = 1;
    }
    if (s > t) std::swap(s, t);
    retire(t);
    retire(s);
    if (m > kNarrowPivot) count(2 * static_cast<std::int64_t>(m) * m);
  }

  int n_;
  double u_, ztol_;
  // The deadline is read after every kOperationsPerClockReading entries updated or scanned (tens
  // of microseconds). Only the work of wide fronts and long pivot rows is counted: a seed plan's
  // fronts of 10-20 never read the clock (their factorisations take microseconds), a degenerate
  // system's fronts of thousands do.
  void count(std::int64_t operations) {
    operations_ += operations;
    if (__builtin_expect(operations_ >= next_reading_, 0)) read_clock();
  }
 public:
  // Throws DeadlinePassed past the deadline.
  __attribute__((noinline, cold)) void read_clock() {
    next_reading_ = operations_ + kOperationsPerClockReading;
    const auto now = std::chrono::steady_clock::now().time_since_epoch();
    if (std::chrono::duration_cast<std::chrono::nanoseconds>(now).count() > deadline_ns_) throw DeadlinePassed{};
  }

 private:
  std::int64_t deadline_ns_ = 0;
  std::int64_t next_reading_ = 0;  // never, without a deadline
  std::int64_t operations_ = 0;
  Sink& out_;
  FactorStats& stats_;
  FactorWorkspace::Impl& w_;
  int cap_ = 0, size_ = 0;
};

}  // namespace

void prepare_assembly(const Coordinates& mat, const std::vector<int>& order, Assembly& out) {
  const int n = mat.n;
  out.n = std::max(0, n);
  out.order = order;
  out.start.assign(static_cast<size_t>(out.n) + 1, 0);
  out.other.clear();
  out.entry.clear();
  if (n <= 0) return;
  std::vector<int> pos(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) pos[order[k]] = k;
  std::vector<int>& start = out.start;
  for (int e = 0; e < mat.nz; ++e) {
    const int i = mat.row[e] - mat.base, j = mat.col[e] - mat.base;
    if (i < 0 || i >= n || j < 0 || j >= n) continue;
    ++start[std::min(pos[i], pos[j]) + 1];
  }
  for (int k = 0; k < n; ++k) start[k + 1] += start[k];
  out.other.resize(static_cast<size_t>(start[n]));
  out.entry.resize(static_cast<size_t>(start[n]));
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (int e = 0; e < mat.nz; ++e) {
    const int i = mat.row[e] - mat.base, j = mat.col[e] - mat.base;
    if (i < 0 || i >= n || j < 0 || j >= n) continue;
    const int k = std::min(pos[i], pos[j]);
    const int at = fill[k]++;
    out.other[at] = order[k] == i ? j : i;
    out.entry[at] = e;
  }
}

FactorSize factorize_assembled(const Assembly& assembly, const double* values, const LdlOptions& options,
                               double* reals, std::int64_t reals_capacity, int* ints, std::int64_t ints_capacity,
                               FactorStats& stats, FactorWorkspace& workspace) {
  const int n = assembly.n;
  FactorWorkspace::Impl& w = workspace.impl();
  Sink out(reals, reals_capacity, ints, ints_capacity);
  // The values, in bucket order, are read before the factor is written (`values` may alias `reals`).
  const size_t entries = assembly.entry.size();
  w.value.resize(entries);
  for (size_t at = 0; at < entries; ++at) w.value[at] = values[assembly.entry[at]];
  LdlOptions o = options;
  o.front_hint = std::clamp(o.front_hint, 0, n);
  Factoriser fz(n, o, out, stats, w);
  try {
    // Once at the start (a factorisation begun past the deadline fails at once), then as work is counted.
    if (o.deadline_ns != 0) fz.read_clock();
    for (int p = 0; p < n; ++p) {
      const int b = assembly.start[p];
      fz.assemble(p, assembly.order[p], assembly.other.data() + b, w.value.data() + b, assembly.start[p + 1] - b);
      fz.eliminate(p, p + 1 == n);
    }
  } catch (const DeadlinePassed&) {
    // The header stays unwritten (the constructor's 0): solve() refuses these arrays. The
    // workspace is left between two pivots; the next factorisation starts it afresh.
    return {out.reals(), out.ints(), false, true};
  }
  fz.finish();
  return {out.reals(), out.ints(), out.fits(), false};
}

void invalidate(int* ints, std::int64_t ints_size) {
  if (ints != nullptr && ints_size > 0) ints[0] = 0;
}

bool solve(const double* reals, std::int64_t reals_size, const int* ints, std::int64_t ints_size, int n, double* x) {
  // The header is only read once it is known to be there, and the factor only when it lies within
  // the arrays as given (a caller's copy may be shorter than the factor it holds).
  if (ints == nullptr || reals == nullptr || ints_size < kHeader || ints[0] != kMagic || ints[1] != n ||
      ints[4] > reals_size || ints[5] > ints_size) {
    return false;
  }
  const int steps = ints[2];
  const int* table = ints + ints[3];
  // Forward: L z = b, with D^-1 applied as each pivot's z is final.
  for (int k = 0; k < steps; ++k) {
    const int* h = ints + table[2 * k];
    const double* r = reals + table[2 * k + 1];
    const int kind = h[0], m = h[3];
    const int* rows = h + 4;
    if (kind == 1) {
      const double y = x[h[1]];
      const double* l = r + 1;
      for (int i = 0; i < m; ++i) x[rows[i]] -= l[i] * y;
      x[h[1]] = r[0] * y;
    } else if (kind == 2) {
      const double y1 = x[h[1]], y2 = x[h[2]];
      const double* l1 = r + 3;
      const double* l2 = l1 + m;
      for (int i = 0; i < m; ++i) x[rows[i]] -= l1[i] * y1 + l2[i] * y2;
      x[h[1]] = r[0] * y1 + r[1] * y2;
      x[h[2]] = r[1] * y1 + r[2] * y2;
    } else {
      x[h[1]] = 0.0;
    }
  }
  // Backward: L' x = w.
  for (int k = steps - 1; k >= 0; --k) {
    const int* h = ints + table[2 * k];
    const double* r = reals + table[2 * k + 1];
    const int kind = h[0], m = h[3];
    const int* rows = h + 4;
    if (kind == 1) {
      const double* l = r + 1;
      double s = 0.0;
      for (int i = 0; i < m; ++i) s += l[i] * x[rows[i]];
      x[h[1]] -= s;
    } else if (kind == 2) {
      const double* l1 = r + 3;
      const double* l2 = l1 + m;
      double s1 = 0.0, s2 = 0.0;
      for (int i = 0; i < m; ++i) s1 += l1[i] * x[rows[i]], s2 += l2[i] * x[rows[i]];
      x[h[1]] -= s1;
      x[h[2]] -= s2;
    }
  }
  return true;
}


}  // namespace armplan::kkt
