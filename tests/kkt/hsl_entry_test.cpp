// libhsl.so through the four entry points Ipopt calls (ma27id_, ma27ad_, ma27bd_, ma27cd_), loaded
// with dlopen as Ipopt's loader does: what a factorisation that did not fit leaves behind. Ipopt
// answers INFO(1) = -3/-4 by growing IW/A and factorising again, but whatever the arrays hold then,
// a solve on them must refuse (every component NaN) rather than read a factor that is not there.
// The arrays are exactly as long as declared, so that under AddressSanitizer a read past them is
// an error.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "inequality_kkt.hpp"

namespace armplan::kkt {
namespace {

using testing::inequality_kkt;
using testing::InequalityKkt;

// Fortran calling convention: every argument by pointer (hsl_entry.cpp).
using Ma27id = void(int* icntl, double* cntl);
using Ma27ad = void(int* n, int* nz, const int* irn, const int* jcn, int* iw, int* liw, int* ikeep, int* iw1,
                    int* nsteps, int* iflag, int* icntl, double* cntl, int* info, double* ops);
using Ma27bd = void(int* n, int* nz, const int* irn, const int* jcn, double* a, int* la, int* iw, int* liw,
                    int* ikeep, int* nsteps, int* maxfrt, int* iw1, int* icntl, double* cntl, int* info);
using Ma27cd = void(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt, double* rhs, int* iw1,
                    int* nsteps, int* icntl, double* cntl);

class HslEntry : public ::testing::Test {
 protected:
  void SetUp() override {
    handle_ = dlopen(ARMPLAN_HSL_PATH, RTLD_NOW | RTLD_LOCAL);
    ASSERT_NE(handle_, nullptr) << dlerror();
    id_ = reinterpret_cast<Ma27id*>(dlsym(handle_, "ma27id_"));
    ad_ = reinterpret_cast<Ma27ad*>(dlsym(handle_, "ma27ad_"));
    bd_ = reinterpret_cast<Ma27bd*>(dlsym(handle_, "ma27bd_"));
    cd_ = reinterpret_cast<Ma27cd*>(dlsym(handle_, "ma27cd_"));
    ASSERT_TRUE(id_ && ad_ && bd_ && cd_);
    id_(icntl_, cntl_);
    k_ = inequality_kkt(8, 6, 20240613);
    n_ = k_.n;
    nz_ = k_.nz();
    ikeep_.assign(3 * static_cast<std::size_t>(n_), 0);
    int liw = 2 * nz_ + 3 * n_, iflag = 0;
    std::vector<int> iw(static_cast<std::size_t>(liw)), iw1(2 * static_cast<std::size_t>(n_));
    double ops = 0.0;
    ad_(&n_, &nz_, k_.irn.data(), k_.jcn.data(), iw.data(), &liw, ikeep_.data(), iw1.data(), &nsteps_, &iflag,
        icntl_, cntl_, info_, &ops);
    ASSERT_EQ(info_[0], 0);
    // The sizes a factor needs (INFO(9), INFO(10)), from one in arrays of Ipopt's recommended size.
    Arrays ample = arrays(std::max(nz_, 5 * info_[4]), 5 * info_[5]);
    factor(ample);
    ASSERT_EQ(info_[0], 0);
    reals_needed_ = info_[8];
    ints_needed_ = info_[9];
    ASSERT_GT(reals_needed_, nz_) << "the factor must need more than the values' room for the -4 case";
  }
  void TearDown() override {
    if (handle_ != nullptr) dlclose(handle_);
  }

  struct Arrays {
    std::vector<double> a;
    std::vector<int> iw;
    int la() const { return static_cast<int>(a.size()); }
    int liw() const { return static_cast<int>(iw.size()); }
  };

  // A of `la` reals holding the values (as Ipopt fills it), IW of `liw` ints.
  Arrays arrays(int la, int liw) const {
    Arrays out{std::vector<double>(static_cast<std::size_t>(la), 0.0), std::vector<int>(static_cast<std::size_t>(liw), 0)};
    std::copy(k_.val.begin(), k_.val.end(), out.a.begin());
    return out;
  }

  // ma27bd_ with the capacities `la`/`liw` declared (by default the arrays' own); INFO(1) in info_[0].
  void factor(Arrays& x, int la = -1, int liw = -1) {
    la = la < 0 ? x.la() : la;
    liw = liw < 0 ? x.liw() : liw;
    std::vector<int> iw1(static_cast<std::size_t>(nsteps_));
    bd_(&n_, &nz_, k_.irn.data(), k_.jcn.data(), x.a.data(), &la, x.iw.data(), &liw, ikeep_.data(), &nsteps_,
        &maxfrt_, iw1.data(), icntl_, cntl_, info_);
  }

  // ma27cd_ on b = (1, 2, ..., n); the solution.
  std::vector<double> solve(Arrays& x) {
    std::vector<double> rhs(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i) rhs[static_cast<std::size_t>(i)] = i + 1.0;
    std::vector<double> w(static_cast<std::size_t>(std::max(1, maxfrt_)));
    std::vector<int> iw1(static_cast<std::size_t>(nsteps_));
    int la = x.la(), liw = x.liw();
    cd_(&n_, x.a.data(), &la, x.iw.data(), &liw, w.data(), &maxfrt_, rhs.data(), iw1.data(), &nsteps_, icntl_, cntl_);
    return rhs;
  }

  static bool all_nan(const std::vector<double>& x) {
    return std::all_of(x.begin(), x.end(), [](double v) { return std::isnan(v); });
  }

  // max |A x - b| / max |b| for b = (1, ..., n).
  double residual(const std::vector<double>& x) const {
    const std::vector<double> ax = testing::multiply(k_, x);
    double r = 0.0;
    for (int i = 0; i < n_; ++i) r = std::max(r, std::fabs(ax[static_cast<std::size_t>(i)] - (i + 1.0)));
    return r / n_;
  }

  void* handle_ = nullptr;
  Ma27id* id_ = nullptr;
  Ma27ad* ad_ = nullptr;
  Ma27bd* bd_ = nullptr;
  Ma27cd* cd_ = nullptr;
  int icntl_[30] = {};
  double cntl_[5] = {};
  int info_[20] = {};
  InequalityKkt k_;
  int n_ = 0, nz_ = 0, nsteps_ = 0, maxfrt_ = 0;
  std::vector<int> ikeep_;
  int reals_needed_ = 0, ints_needed_ = 0;
};

TEST_F(HslEntry, ExactlyTheSizesNeededFactoriseAndSolve) {
  Arrays x = arrays(reals_needed_, ints_needed_);
  factor(x);
  ASSERT_EQ(info_[0], 0);
  EXPECT_LT(residual(solve(x)), 1e-8);
}

// armplan_kkt_set_deadline (the planner finds it with dlsym): past its time the calling thread's
// factorisations fail fatally (INFO(1) = -11) and leave nothing a solve would read; 0 lifts it; a
// deadline not reached changes nothing.
TEST_F(HslEntry, AFactorisationPastTheDeadlineFailsAndItsArraysAreRefused) {
  using SetDeadline = void(long long);
  auto* set_deadline = reinterpret_cast<SetDeadline*>(dlsym(handle_, "armplan_kkt_set_deadline"));
  ASSERT_NE(set_deadline, nullptr);
  Arrays free_run = arrays(2 * reals_needed_, 2 * ints_needed_);
  factor(free_run);
  ASSERT_EQ(info_[0], 0);
  const std::vector<double> expected = solve(free_run);

  set_deadline(1);  // 1 ns after the clock's epoch: long past
  Arrays x = arrays(2 * reals_needed_, 2 * ints_needed_);
  factor(x);
  EXPECT_EQ(info_[0], -11);
  EXPECT_TRUE(all_nan(solve(x)));

  const long long in_an_hour = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   (std::chrono::steady_clock::now() + std::chrono::hours(1)).time_since_epoch())
                                   .count();
  set_deadline(in_an_hour);
  Arrays y = arrays(2 * reals_needed_, 2 * ints_needed_);
  factor(y);
  ASSERT_EQ(info_[0], 0);
  EXPECT_EQ(solve(y), expected);

  set_deadline(0);
  Arrays z = arrays(2 * reals_needed_, 2 * ints_needed_);
  factor(z);
  ASSERT_EQ(info_[0], 0);
  EXPECT_EQ(solve(z), expected);
}

// The analysis reads the same deadline: past it ma27ad_ fails fatally (INFO(1) = -11) and caches
// nothing, so the next analysis of that pattern, with the deadline lifted, orders it afresh and
// gives the order the fixture's did.
TEST_F(HslEntry, AnAnalysisPastTheDeadlineFailsAndTheNextIsTheSame) {
  using SetDeadline = void(long long);
  auto* set_deadline = reinterpret_cast<SetDeadline*>(dlsym(handle_, "armplan_kkt_set_deadline"));
  ASSERT_NE(set_deadline, nullptr);
  const InequalityKkt other = inequality_kkt(9, 6, 7);  // a pattern the fixture did not analyse
  int n = other.n, nz = other.nz(), liw = 2 * nz + 3 * n, iflag = 0, nsteps = 0;
  std::vector<int> iw(static_cast<std::size_t>(liw)), iw1(2 * static_cast<std::size_t>(n)), ikeep(3 * static_cast<std::size_t>(n));
  double ops = 0.0;
  const auto analyse = [&](std::vector<int>& keep) {
    ad_(&n, &nz, other.irn.data(), other.jcn.data(), iw.data(), &liw, keep.data(), iw1.data(), &nsteps, &iflag, icntl_,
        cntl_, info_, &ops);
  };
  set_deadline(1);
  analyse(ikeep);
  EXPECT_EQ(info_[0], -11);
  set_deadline(0);
  std::vector<int> after(ikeep.size());
  analyse(after);
  ASSERT_EQ(info_[0], 0);
  std::vector<int> fresh(ikeep.size());
  analyse(fresh);  // from the cache now
  EXPECT_EQ(after, fresh);
}

TEST_F(HslEntry, ASolveAfterATooSmallAIsRefused) {
  Arrays x = arrays(nz_, 2 * ints_needed_);  // room for the values, not for the factor
  factor(x);
  ASSERT_EQ(info_[0], -4);
  EXPECT_EQ(info_[1], reals_needed_);
  EXPECT_TRUE(all_nan(solve(x)));
}

TEST_F(HslEntry, ASolveAfterATooSmallIwIsRefused) {
  for (const int liw : {ints_needed_ - 1, ints_needed_ / 2, 16}) {
    SCOPED_TRACE("liw " + std::to_string(liw));
    Arrays x = arrays(2 * reals_needed_, liw);
    factor(x);
    ASSERT_EQ(info_[0], -3);
    EXPECT_EQ(info_[1], ints_needed_);
    EXPECT_TRUE(all_nan(solve(x)));
  }
}

// A refactorisation that fails leaves no trace of the factor it replaced: the values Ipopt wrote
// over A are not that factor's any more.
TEST_F(HslEntry, AFailedRefactorisationInvalidatesTheLastFactor) {
  Arrays x = arrays(reals_needed_, ints_needed_);
  factor(x);
  ASSERT_EQ(info_[0], 0);
  ASSERT_LT(residual(solve(x)), 1e-8);
  std::copy(k_.val.begin(), k_.val.end(), x.a.begin());
  factor(x, nz_ - 1);  // A declared shorter than the values: refused before any work
  ASSERT_EQ(info_[0], -4);
  EXPECT_TRUE(all_nan(solve(x)));
}

// A factor copied into arrays shorter than it (as a caller regrowing the wrong array would): the
// solve is given the arrays' lengths (LA, LIW) and must not read beyond them.
TEST_F(HslEntry, ASolveOnArraysShorterThanTheirFactorIsRefused) {
  Arrays x = arrays(reals_needed_, ints_needed_);
  factor(x);
  ASSERT_EQ(info_[0], 0);
  Arrays short_a{std::vector<double>(x.a.begin(), x.a.end() - 1), x.iw};
  EXPECT_TRUE(all_nan(solve(short_a)));
  Arrays short_iw{x.a, std::vector<int>(x.iw.begin(), x.iw.end() - 1)};
  EXPECT_TRUE(all_nan(solve(short_iw)));
}

}  // namespace
}  // namespace armplan::kkt
