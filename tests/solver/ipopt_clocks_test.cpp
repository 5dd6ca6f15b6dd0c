// Ipopt's process clocks are armplan's (solver/src/ipopt_clocks.cpp): libipopt resolves
// Ipopt::CpuTime / Ipopt::SysTime through the process' global scope, which is what dlsym with
// RTLD_DEFAULT searches. If the definitions were not linked in or not exported, the stock ones
// (getrusage, process CPU time) would answer: then this fails.
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "armplan/solver/planner.hpp"

namespace armplan {
namespace {

using Clock = double (*)();

Clock resolve(const char* mangled) { return reinterpret_cast<Clock>(dlsym(RTLD_DEFAULT, mangled)); }

std::string object_of(Clock f) {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(f), &info) == 0 || info.dli_fname == nullptr) return "?";
  return info.dli_fname;
}

TEST(IpoptClocks, ResolveToArmplansDefinitions) {
  Planner planner;  // this program opts in (armplan_planning_executable); see also tests/kkt/unavailable_test.cpp
  for (const char* name : {"_ZN5Ipopt7CpuTimeEv", "_ZN5Ipopt7SysTimeEv"}) {
    const Clock f = resolve(name);
    ASSERT_NE(f, nullptr) << name;
    EXPECT_EQ(object_of(f).find("libipopt"), std::string::npos) << name << " resolves to " << object_of(f);
  }
}

// The replacement is a monotonic wall clock: it advances while the process sleeps, which a process
// CPU clock does not; system time is 0.
TEST(IpoptClocks, CpuTimeIsMonotonicWallTimeAndSysTimeIsZero) {
  const Clock cpu = resolve("_ZN5Ipopt7CpuTimeEv");
  const Clock sys = resolve("_ZN5Ipopt7SysTimeEv");
  ASSERT_NE(cpu, nullptr);
  ASSERT_NE(sys, nullptr);
  const double before = cpu();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const double after = cpu();
  EXPECT_GE(after - before, 0.045);
  EXPECT_LT(after - before, 60.0);
  EXPECT_EQ(sys(), 0.0);
}

// What matters is what libipopt's own calls reach: its statistics, taken with its CpuTime and
// SysTime, count a sleep inside an evaluation as time (a process CPU clock would not) and no
// system time. Also fails should libipopt ever bind its clocks internally (-Bsymbolic, LTO),
// which a symbol lookup from outside cannot see.
class SleepyQuadratic : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;
  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = 1, m = 0, nnz_jac_g = 0, nnz_h_lag = 1, style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number*, Number*) override {
    x_l[0] = -10.0, x_u[0] = 10.0;
    return true;
  }
  bool get_starting_point(Index, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    x[0] = 0.0;
    return true;
  }
  bool eval_f(Index, const Number* x, bool, Number& f) override {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    f = (x[0] - 1.0) * (x[0] - 1.0);
    return true;
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    g[0] = 2.0 * (x[0] - 1.0);
    return true;
  }
  bool eval_g(Index, const Number*, bool, Index, Number*) override { return true; }
  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index*, Index*, Number*) override { return true; }
  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index, Index* row, Index* col,
              Number* values) override {
    if (values == nullptr) {
      row[0] = 0, col[0] = 0;
    } else {
      values[0] = 2.0 * obj_factor;
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index, const Number*, const Number*, const Number*, Index, const Number*,
                         const Number*, Number, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {}
};

TEST(IpoptClocks, IpoptsOwnStatisticsUseThem) {
  Planner planner;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication(false);
  ASSERT_EQ(app->Initialize(""), Ipopt::Solve_Succeeded);
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetStringValue("linear_solver", "mumps");
  const Ipopt::SmartPtr<Ipopt::TNLP> nlp = new SleepyQuadratic();
  ASSERT_EQ(app->OptimizeTNLP(nlp), Ipopt::Solve_Succeeded);
  EXPECT_GE(app->Statistics()->TotalCpuTime(), 0.019) << "Ipopt's CPU clock did not count a 20 ms sleep";
  EXPECT_EQ(app->Statistics()->TotalSysTime(), 0.0);
}

}  // namespace
}  // namespace armplan
