// Linked against the test build of libhsl.so whose every factorisation fails fatally: each Ipopt
// solve with armplan_ldl breaks down at its first step computation, and the planner must repeat it
// with MUMPS, count it, and return exactly MUMPS's plan.
#include <gtest/gtest.h>

#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"

namespace armplan {
namespace {

using testing::with_solver;

TEST(LinearSolverFallback, DirectPlanIsMumpsPlanAndEverySolveIsCounted) {
  ASSERT_TRUE(armplan_ldl_unavailable_reason().empty()) << armplan_ldl_unavailable_reason();
  const PlanRequest request = testing::seed_request(Method::direct);  // 4 starts
  Planner planner;
  const PlanResult ldl = planner.plan(with_solver(request, LinearSolver::armplan_ldl));
  const PlanResult mumps = planner.plan(with_solver(request, LinearSolver::mumps));
  ASSERT_TRUE(is_plan(ldl.status)) << ldl.message;
  EXPECT_EQ(ldl.linear_solver, LinearSolver::armplan_ldl);
  EXPECT_EQ(ldl.linear_solver_fallbacks, ldl.solves);
  EXPECT_GE(ldl.solves, static_cast<int>(ldl.starts.size()));
  EXPECT_EQ(mumps.linear_solver_fallbacks, 0);
  EXPECT_TRUE(testing::bitwise_equal(ldl.controls_rad_s, mumps.controls_rad_s));
  EXPECT_EQ(ldl.cost, mumps.cost);
  EXPECT_TRUE(testing::plan_violations(request, ldl).empty());
  // The failed attempts stopped at their first factorisation: a few iterations at most on top.
  EXPECT_LE(ldl.iterations, mumps.iterations + 2 * ldl.solves);
}

TEST(LinearSolverFallback, MpcStepsFallBackAndStillReach) {
  PlanRequest request = testing::seed_request(Method::mpc);
  request.solver.max_starts = 1;
  Planner planner;
  const PlanResult ldl = planner.plan(with_solver(request, LinearSolver::armplan_ldl));
  const PlanResult mumps = planner.plan(with_solver(request, LinearSolver::mumps));
  ASSERT_EQ(ldl.status, PlanStatus::reached) << ldl.message;
  // One fallback per step: the first step's start, then every warm-started re-optimisation.
  EXPECT_EQ(ldl.linear_solver_fallbacks, ldl.solves);
  EXPECT_GE(ldl.solves, ldl.steps);
  EXPECT_TRUE(testing::bitwise_equal(ldl.controls_rad_s, mumps.controls_rad_s));
  EXPECT_TRUE(testing::plan_violations(request, ldl).empty());
}

}  // namespace
}  // namespace armplan
