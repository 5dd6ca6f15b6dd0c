// An executable linked without armplan_planning_executable, as a library user's would be: without
// the rpath to libhsl.so armplan_ldl (the default) cannot be loaded, so plans use MUMPS and say so --
// never Ipopt's Invalid_Option, an exit, or a failed plan; and the solver library changes nothing
// process-wide by itself (Ipopt keeps its own clocks).
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <string>

#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"

namespace armplan {
namespace {

TEST(SolverLibrary, LeavesIpoptsClocksToPrograms) {
  Planner planner;  // a program that plans, without opting in
  for (const char* name : {"_ZN5Ipopt7CpuTimeEv", "_ZN5Ipopt7SysTimeEv"}) {
    void* f = dlsym(RTLD_DEFAULT, name);
    ASSERT_NE(f, nullptr) << name;
    Dl_info info{};
    ASSERT_NE(dladdr(f, &info), 0);
    EXPECT_NE(std::string(info.dli_fname ? info.dli_fname : "").find("libipopt"), std::string::npos)
        << name << " resolves to " << (info.dli_fname ? info.dli_fname : "?");
  }
}

TEST(IpoptLdlUnavailable, PlansWithMumpsAndSaysSo) {
  if (void* h = dlopen("libhsl.so", RTLD_NOW)) {
    dlclose(h);
    GTEST_SKIP() << "a libhsl.so is on this machine's library path";
  }
  EXPECT_NE(armplan_ldl_unavailable_reason().find("libhsl.so"), std::string::npos)
      << armplan_ldl_unavailable_reason();
  PlanRequest request = testing::seed_request(Method::direct);
  request.solver.max_starts = 1;
  ASSERT_EQ(request.solver.linear_solver, LinearSolver::armplan_ldl);  // the default
  Planner planner;
  const PlanResult r = planner.plan(request);
  ASSERT_EQ(r.status, PlanStatus::optimal) << r.message;
  EXPECT_EQ(r.linear_solver, LinearSolver::mumps);
  EXPECT_EQ(r.linear_solver_fallbacks, 0);
  EXPECT_TRUE(testing::plan_violations(request, r).empty());
  request.solver.linear_solver = LinearSolver::mumps;
  const PlanResult m = planner.plan(request);
  EXPECT_TRUE(testing::bitwise_equal(m.controls_rad_s, r.controls_rad_s));
}

}  // namespace
}  // namespace armplan
