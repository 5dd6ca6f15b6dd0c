// The frontal LDL' factorisation with threshold 1x1/2x2 pivoting and delayed pivots (see ldl.hpp).
#include <algorithm>
#include <climits>
#include <cmath>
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

// The dense frontal matrix: full symmetric storage, column-major with leading dimension cap.
class Front {
 public:
  int size() const { return size_; }
  double& at(int i, int j) { return f_[static_cast<size_t>(i) + static_cast<size_t>(j) * cap_]; }
  double* column(int j) { return f_.data() + static_cast<size_t>(j) * cap_; }
  int var(int s) const { return var_[s]; }
  int when(int s) const { return when_[s]; }
  void set_when(int s, int p) { when_[s] = p; }
  // Whether slot s's column changed (or a variable coupled to it was assembled) since its last
  // failed pivot test. Only such candidates are tested again: this saves re-testing delayed
  // pivots at every assembly. (A 2x2 partner's column may change without marking s; the pair is
  // then found from the partner's side, or later: it affects which stable pivot is taken, never
  // stability, and the final Bunch-Parlett step always completes the factorisation.)
  bool dirty(int s) const { return dirty_[s] != 0; }
  void set_dirty(int s, bool d) { dirty_[s] = d ? 1 : 0; }

  void reserve(int cap) {
    while (cap_ < cap) grow();
  }

  int add(int v, std::vector<int>& slot_of) {
    if (size_ == cap_) grow();
    const int s = size_++;
    for (int j = 0; j < size_; ++j) at(s, j) = 0.0, at(j, s) = 0.0;
    var_[s] = v;
    when_[s] = kNotAssembled;
    dirty_[s] = 1;
    slot_of[v] = s;
    return s;
  }

  // Removes slot s, moving the last slot into its place.
  void remove(int s, std::vector<int>& slot_of) {
    const int last = size_ - 1;
    slot_of[var_[s]] = -1;
    if (s != last) {
      for (int j = 0; j < last; ++j) {
        if (j == s) continue;
        at(j, s) = at(j, last);
        at(s, j) = at(last, j);
      }
      at(s, s) = at(last, last);
      var_[s] = var_[last];
      when_[s] = when_[last];
      dirty_[s] = dirty_[last];
      slot_of[var_[s]] = s;
    }
    size_ = last;
  }

 private:
  void grow() {
    const int cap = std::max(16, 2 * cap_);
    std::vector<double> f(static_cast<size_t>(cap) * cap, 0.0);
    for (int j = 0; j < size_; ++j)
      std::copy(column(j), column(j) + size_, f.data() + static_cast<size_t>(j) * cap);
    f_.swap(f);
    var_.resize(static_cast<size_t>(cap));
    when_.resize(static_cast<size_t>(cap));
    dirty_.resize(static_cast<size_t>(cap));
    cap_ = cap;
  }

  int cap_ = 0, size_ = 0;
  std::vector<double> f_;
  std::vector<int> var_, when_;
  std::vector<char> dirty_;
};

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
  Factoriser(int n, const LdlOptions& o, Sink& out, FactorStats& stats)
      : n_(n), u_(std::clamp(o.pivot_threshold, 0.0, 0.5)), ztol_(std::max(0.0, o.zero_tolerance)),
        out_(out), stats_(stats), slot_of_(static_cast<size_t>(n), -1) {
    stats_ = FactorStats{};
    stats_.rank = n;
    for (int k = 0; k < kHeader; ++k) out_.integer(0);
    front_.reserve(std::max(16, o.front_hint));
    table_.reserve(2 * static_cast<size_t>(n));
    l1_.reserve(64);
    l2_.reserve(64);
  }

  Front& front() { return front_; }
  std::vector<int>& slot_of() { return slot_of_; }

  // Variable v (in slot s) has been assembled at step p: it joins the candidates, and every
  // variable coupled to it in the front may now pair with it.
  void assembled(int v, int s) {
    pending_.push_back(v);
    const double* col = front_.column(s);
    for (int i = 0; i < front_.size(); ++i)
      if (col[i] != 0.0) front_.set_dirty(i, true);
    front_.set_dirty(s, true);
  }

  // Eliminates every acceptable fully-summed variable after assembly step p; with `all_assembled`
  // it eliminates everything that is left. Candidates are tried oldest first (delayed pivots
  // leave the front as soon as they can); a candidate is re-tested only once its column changed.
  void eliminate(int p, bool all_assembled) {
    stats_.max_front = std::max(stats_.max_front, front_.size());
    while (front_.size() > 0) {
      bool done = false;
      for (size_t k = 0; k < pending_.size() && !done; ++k) {
        const int c = slot_of_[pending_[k]];
        if (!front_.dirty(c)) continue;
        if (try_pivot(c, p)) {
          done = true;
        } else {
          front_.set_dirty(c, false);
        }
      }
      if (done) continue;
      if (!all_assembled) return;
      forced_pivot(p);
    }
  }

  void finish() {
    check_int_range(out_.ints() + static_cast<std::int64_t>(table_.size()));
    const int table_at = static_cast<int>(out_.ints());
    for (int v : table_) out_.integer(v);
    check_int_range(out_.reals());
    out_.set_integer(0, kMagic);
    out_.set_integer(1, n_);
    out_.set_integer(2, static_cast<int>(table_.size() / 2));
    out_.set_integer(3, table_at);
    out_.set_integer(4, static_cast<int>(out_.reals()));
    out_.set_integer(5, static_cast<int>(out_.ints()));
  }

 private:
  static void check_int_range(std::int64_t s) {
    if (s > static_cast<std::int64_t>(INT_MAX)) throw std::bad_alloc();
  }

  // The largest |F(k, c)| over k != c (and k != skip), and the fully-summed k of largest |F(k, c)|.
  double column_max(int c, int skip, int p, int* partner) {
    double g = 0.0, best = -1.0;
    if (partner) *partner = -1;
    const double* col = front_.column(c);
    for (int k = 0; k < front_.size(); ++k) {
      if (k == c || k == skip) continue;
      const double v = std::fabs(col[k]);
      g = std::max(g, v);
      if (partner && front_.when(k) <= p && v > best) best = v, *partner = k;
    }
    return g;
  }

  bool try_pivot(int c, int p) {
    int j = -1;
    const double a = front_.at(c, c);
    const double g = column_max(c, -1, p, &j);
    if (std::max(std::fabs(a), g) <= ztol_) {
      zero_pivot(c, p);
      return true;
    }
    if (std::fabs(a) > ztol_ && std::fabs(a) >= u_ * g) {
      pivot1(c, p);
      return true;
    }
    if (j < 0) return false;
    const double b = front_.at(j, c), d = front_.at(j, j);
    if (std::fabs(b) <= ztol_) return false;
    const double det = a * d - b * b;
    if (!(std::fabs(det) > kDetRelative * std::max(std::fabs(a * d), b * b))) return false;
    const double gc = column_max(c, j, p, nullptr), gj = column_max(j, c, p, nullptr);
    const double lim = std::fabs(det);
    if (u_ * (std::fabs(d) * gc + std::fabs(b) * gj) <= lim && u_ * (std::fabs(b) * gc + std::fabs(a) * gj) <= lim) {
      pivot2(c, j, p);
      return true;
    }
    return false;
  }

  // Bunch-Parlett on a front of fully-summed variables: always succeeds.
  void forced_pivot(int p) {
    ++stats_.forced;
    const int f = front_.size();
    int i0 = 0, r0 = -1, t0 = -1;
    double a0 = -1.0, b0 = 0.0;
    for (int j = 0; j < f; ++j) {
      const double* col = front_.column(j);
      if (std::fabs(col[j]) > a0) a0 = std::fabs(col[j]), i0 = j;
      for (int i = j + 1; i < f; ++i)
        if (std::fabs(col[i]) > b0) b0 = std::fabs(col[i]), r0 = i, t0 = j;
    }
    if (std::max(a0, b0) <= ztol_) {
      zero_pivot(i0, p);
    } else if (a0 >= kBunchParlettAlpha * b0) {
      pivot1(i0, p);
    } else {
      pivot2(t0, r0, p);
    }
  }

  void begin_step(int kind, int v1, int v2, int p, int slot1, int slot2) {
    check_int_range(out_.ints() + 8);
    check_int_range(out_.reals() + 8);
    table_.push_back(static_cast<int>(out_.ints()));
    table_.push_back(static_cast<int>(out_.reals()));
    out_.integer(kind);
    out_.integer(v1);
    out_.integer(v2);
    out_.integer(0);  // row count, set once known
    if (front_.when(slot1) < p) ++stats_.delayed;
    if (slot2 >= 0 && front_.when(slot2) < p) ++stats_.delayed;
  }

  void retire(int s) {
    const int v = front_.var(s);
    pending_.erase(std::find(pending_.begin(), pending_.end(), v));
    front_.remove(s, slot_of_);
  }

  void zero_pivot(int s, int p) {
    begin_step(0, front_.var(s), -1, p, s, -1);
    --stats_.rank;
    retire(s);
  }

  void pivot1(int s, int p) {
    const int f = front_.size();
    const double d = front_.at(s, s);
    if (d < 0) ++stats_.negative;
    begin_step(1, front_.var(s), -1, p, s, -1);
    const std::int64_t header = out_.ints() - 1;
    const double dinv = 1.0 / d;
    out_.real(dinv);
    const double* cs = front_.column(s);
    rows_.clear();
    l1_.clear();
    for (int i = 0; i < f; ++i) {
      if (i == s || cs[i] == 0.0) continue;
      rows_.push_back(i);
      l1_.push_back(cs[i] * dinv);
    }
    const int m = static_cast<int>(rows_.size());
    for (int k = 0; k < m; ++k) out_.integer(front_.var(rows_[k]));
    for (int k = 0; k < m; ++k) out_.real(l1_[k]);
    out_.set_integer(header, m);
    // Schur update where the pivot's column is non-zero: F(i, j) -= l(i) * F(s, j).
    for (int kj = 0; kj < m; ++kj) {
      const int j = rows_[kj];
      const double c = cs[j];
      double* col = front_.column(j);
      for (int ki = 0; ki < m; ++ki) col[rows_[ki]] -= l1_[ki] * c;
      front_.set_dirty(j, true);
    }
    retire(s);
  }

  void pivot2(int s, int t, int p) {
    const int f = front_.size();
    const double a = front_.at(s, s), b = front_.at(t, s), d = front_.at(t, t);
    const double det = a * d - b * b;
    if (det < 0) {
      ++stats_.negative;
    } else if (a + d < 0) {
      stats_.negative += 2;
    }
    ++stats_.two_by_two;
    begin_step(2, front_.var(s), front_.var(t), p, s, t);
    const std::int64_t header = out_.ints() - 1;
    const double i00 = d / det, i01 = -b / det, i11 = a / det;
    out_.real(i00);
    out_.real(i01);
    out_.real(i11);
    const double* cs = front_.column(s);
    const double* ct = front_.column(t);
    rows_.clear();
    l1_.clear();
    l2_.clear();
    for (int i = 0; i < f; ++i) {
      if (i == s || i == t || (cs[i] == 0.0 && ct[i] == 0.0)) continue;
      rows_.push_back(i);
      l1_.push_back(cs[i] * i00 + ct[i] * i01);
      l2_.push_back(cs[i] * i01 + ct[i] * i11);
    }
    const int m = static_cast<int>(rows_.size());
    for (int k = 0; k < m; ++k) out_.integer(front_.var(rows_[k]));
    for (int k = 0; k < m; ++k) out_.real(l1_[k]);
    for (int k = 0; k < m; ++k) out_.real(l2_[k]);
    out_.set_integer(header, m);
    for (int kj = 0; kj < m; ++kj) {
      const int j = rows_[kj];
      const double c1 = cs[j], c2 = ct[j];
      double* col = front_.column(j);
      for (int ki = 0; ki < m; ++ki) col[rows_[ki]] -= l1_[ki] * c1 + l2_[ki] * c2;
      front_.set_dirty(j, true);
    }
    if (s > t) std::swap(s, t);
    retire(t);
    retire(s);
  }

  int n_;
  double u_, ztol_;
  Sink& out_;
  FactorStats& stats_;
  std::vector<int> slot_of_;
  Front front_;
  std::vector<int> table_, pending_, rows_;
  std::vector<double> l1_, l2_;
};

}  // namespace

FactorSize factorize_into(const Coordinates& mat, const double* values, const std::vector<int>& order,
                          const LdlOptions& options, double* reals, std::int64_t reals_capacity, int* ints,
                          std::int64_t ints_capacity, FactorStats& stats) {
  const int n = mat.n;
  Sink out(reals, reals_capacity, ints, ints_capacity);
  if (n <= 0) {
    Factoriser empty(0, options, out, stats);
    empty.finish();
    return {out.reals(), out.ints(), out.fits()};
  }
  std::vector<int> pos(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) pos[order[k]] = k;
  // Entries by the assembly step of the first of their two variables.
  std::vector<int> start(static_cast<size_t>(n) + 1, 0);
  for (int e = 0; e < mat.nz; ++e) {
    const int i = mat.row[e] - mat.base, j = mat.col[e] - mat.base;
    if (i < 0 || i >= n || j < 0 || j >= n) continue;
    ++start[std::min(pos[i], pos[j]) + 1];
  }
  for (int k = 0; k < n; ++k) start[k + 1] += start[k];
  std::vector<int> other(static_cast<size_t>(start[n]));
  std::vector<double> value(static_cast<size_t>(start[n]));
  {
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int e = 0; e < mat.nz; ++e) {
      const int i = mat.row[e] - mat.base, j = mat.col[e] - mat.base;
      if (i < 0 || i >= n || j < 0 || j >= n) continue;
      const int k = std::min(pos[i], pos[j]);
      const int at = fill[k]++;
      other[at] = order[k] == i ? j : i;
      value[at] = values[e];
    }
  }
  // Only now may the factor be written (`values` may alias `reals`).
  LdlOptions o = options;
  o.front_hint = std::clamp(o.front_hint, 0, n);
  Factoriser fz(n, o, out, stats);
  Front& front = fz.front();
  std::vector<int>& slot_of = fz.slot_of();
  for (int p = 0; p < n; ++p) {
    const int v = order[p];
    const int s = slot_of[v] >= 0 ? slot_of[v] : front.add(v, slot_of);
    front.set_when(s, p);
    for (int e = start[p]; e < start[p + 1]; ++e) {
      const int w = other[e];
      const int sw = slot_of[w] >= 0 ? slot_of[w] : front.add(w, slot_of);
      front.at(s, sw) += value[e];
      if (sw != s) front.at(sw, s) += value[e];
      front.set_dirty(sw, true);
    }
    fz.assembled(v, s);
    fz.eliminate(p, p + 1 == n);
  }
  fz.finish();
  return {out.reals(), out.ints(), out.fits()};
}

void factorize(const Coordinates& matrix, const double* values, const std::vector<int>& order,
               const LdlOptions& options, std::vector<double>& reals, std::vector<int>& ints, FactorStats& stats) {
  const SymbolicEstimate est = estimate(matrix, order);
  reals.resize(static_cast<size_t>(std::max<std::int64_t>(16, 2 * est.reals)));
  ints.resize(static_cast<size_t>(std::max<std::int64_t>(16, 2 * est.ints)));
  LdlOptions o = options;
  o.front_hint = std::max(o.front_hint, est.max_front);
  for (;;) {
    const FactorSize size = factorize_into(matrix, values, order, o, reals.data(), static_cast<std::int64_t>(reals.size()),
                                           ints.data(), static_cast<std::int64_t>(ints.size()), stats);
    if (size.fits) {
      reals.resize(static_cast<size_t>(size.reals));
      ints.resize(static_cast<size_t>(size.ints));
      return;
    }
    reals.resize(static_cast<size_t>(std::max<std::int64_t>(size.reals, static_cast<std::int64_t>(reals.size()))));
    ints.resize(static_cast<size_t>(std::max<std::int64_t>(size.ints, static_cast<std::int64_t>(ints.size()))));
  }
}

bool solve(const double* reals, const int* ints, double* x) {
  if (ints == nullptr || reals == nullptr || ints[0] != kMagic) return false;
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

std::int64_t stored_reals(const int* ints) { return ints && ints[0] == kMagic ? ints[4] : -1; }
std::int64_t stored_ints(const int* ints) { return ints && ints[0] == kMagic ? ints[5] : -1; }

}  // namespace armplan::kkt
