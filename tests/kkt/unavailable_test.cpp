// An executable linked without the rpath to libhsl.so: LinearSolver::armplan_ldl must fail
// cleanly (a status and a message, not Ipopt's Invalid_Option or an exit), and MUMPS keeps working.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include "common/catalogue.hpp"

namespace armplan {
namespace {

TEST(IpoptLdlUnavailable, FailsWithAMessageAndMumpsStillWorks) {
  if (void* h = dlopen("libhsl.so", RTLD_NOW)) {
    dlclose(h);
    GTEST_SKIP() << "a libhsl.so is on this machine's library path";
  }
  PlanRequest request = testing::seed_request(Method::direct);
  request.solver.max_starts = 1;
  request.solver.linear_solver = LinearSolver::armplan_ldl;
  Planner planner;
  const PlanResult r = planner.plan(request);
  EXPECT_EQ(r.status, PlanStatus::numerical_failure);
  EXPECT_NE(r.message.find("armplan_ldl unavailable"), std::string::npos) << r.message;
  request.solver.linear_solver = LinearSolver::mumps;
  EXPECT_EQ(planner.plan(request).status, PlanStatus::optimal);
}

}  // namespace
}  // namespace armplan
