// Ipopt with armplan's libhsl.so (LinearSolver::armplan_ldl) against Ipopt with MUMPS: every
// catalogue problem through both methods, and two planners in two threads (reentrancy).
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <thread>

#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"

namespace armplan {
namespace {

using testing::with_solver;

TEST(IpoptLdl, LoadsOurLibrary) {
  Planner planner;
  const PlanResult r = planner.plan(with_solver(testing::seed_request(Method::direct), LinearSolver::armplan_ldl));
  ASSERT_EQ(r.status, PlanStatus::optimal) << r.message;
  // The libhsl.so Ipopt loaded is the one this build made (found through our DT_RPATH).
  void* handle = dlopen("libhsl.so", RTLD_NOW | RTLD_NOLOAD);
  ASSERT_NE(handle, nullptr);
  void* symbol = dlsym(handle, "ma27bd_");
  ASSERT_NE(symbol, nullptr);
  Dl_info where{};
  ASSERT_NE(dladdr(symbol, &where), 0);
  char loaded[PATH_MAX], built[PATH_MAX];
  ASSERT_NE(realpath(where.dli_fname, loaded), nullptr);
  ASSERT_NE(realpath(ARMPLAN_HSL_PATH, built), nullptr);
  EXPECT_STREQ(loaded, built);
  dlclose(handle);
}

struct Case {
  testing::CatalogueEntry entry;
  Method method;
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.entry.name << "/" << to_string(c.method); }

std::vector<Case> cases() {
  std::vector<Case> out;
  for (const auto& e : testing::problem_catalogue())
    for (Method m : {Method::direct, Method::mpc}) out.push_back({e, m});
  return out;
}

class IpoptLdlCatalogue : public ::testing::TestWithParam<Case> {};

TEST_P(IpoptLdlCatalogue, SamePathAsMumps) {
  PlanRequest request = testing::with_test_time_limit(GetParam().entry.request);
  request.method = GetParam().method;
  Planner mumps_planner, ldl_planner;
  const PlanResult mumps = mumps_planner.plan(with_solver(request, LinearSolver::mumps));
  const PlanResult ldl = ldl_planner.plan(with_solver(request, LinearSolver::armplan_ldl));
  ASSERT_EQ(to_string(ldl.status), std::string(to_string(mumps.status))) << ldl.message;
  ASSERT_TRUE(is_plan(ldl.status)) << ldl.message;
  for (const std::string& why : testing::plan_violations(request, ldl)) ADD_FAILURE() << why;
  EXPECT_EQ(ldl.steps, mumps.steps);
  ASSERT_EQ(ldl.starts.size(), mumps.starts.size());
  auto close = [](double a, double b) { return std::fabs(a - b) <= 1e-8 * std::max(1.0, std::fabs(b)); };
  for (size_t s = 0; s < ldl.starts.size(); ++s) {
    EXPECT_EQ(ldl.starts[s].status, mumps.starts[s].status) << ldl.starts[s].name;
    // Different pivot orders round differently: over ~200 iterations (the whole arm's planar
    // problem) the paths may part by a few iterations, to the same optimum; on the 7-joint Panda a
    // start took 15 against 19 (the rollout's total the same, 103 and 103).
    EXPECT_NEAR(ldl.starts[s].iterations, mumps.starts[s].iterations, 5.0 + 0.03 * mumps.starts[s].iterations)
        << ldl.starts[s].name;
    if (is_plan(mumps.starts[s].status)) {
      EXPECT_TRUE(close(ldl.starts[s].cost, mumps.starts[s].cost))
          << ldl.starts[s].name << ": " << ldl.starts[s].cost << " vs " << mumps.starts[s].cost;
    }
  }
  // Starts that reach the same optimum tie to rounding: the chosen one may differ, not its cost.
  ASSERT_GE(ldl.chosen_start, 0);
  ASSERT_GE(mumps.chosen_start, 0);
  EXPECT_TRUE(close(ldl.starts[static_cast<size_t>(ldl.chosen_start)].cost,
                    mumps.starts[static_cast<size_t>(mumps.chosen_start)].cost));
  const double slack = 3.0 + 0.02 * mumps.iterations;  // mpc: a few per rollout of many steps
  EXPECT_NEAR(ldl.iterations, mumps.iterations, slack);
  EXPECT_LE(std::fabs(ldl.cost - mumps.cost), 1e-8 * std::max(1.0, std::fabs(mumps.cost)))
      << "ldl " << ldl.cost << " mumps " << mumps.cost;
  std::cout << "[ compare  ] " << GetParam().entry.name << "/" << to_string(GetParam().method)
            << " iterations mumps " << mumps.iterations << " ldl " << ldl.iterations << ", solve_ms mumps "
            << mumps.solve_ms << " ldl " << ldl.solve_ms << ", cost rel diff "
            << std::fabs(ldl.cost - mumps.cost) / std::max(1.0, std::fabs(mumps.cost)) << ", chosen start mumps "
            << mumps.chosen_start << " ldl " << ldl.chosen_start << "\n";
}

INSTANTIATE_TEST_SUITE_P(All, IpoptLdlCatalogue, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return i.param.entry.name + "_" + to_string(i.param.method);
                         });

// Random problems of the property tests (tests/solver/property_test.cpp's generator): the same
// status and the same optimum, whichever the outcome.
TEST(IpoptLdl, RandomProblemsSameOutcomeAsMumps) {
  std::mt19937_64 rng(20240604);
  const int count = std::getenv("ARMPLAN_TEST_SANITIZED") ? 4 : 24;
  for (int i = 0; i < count; ++i) {
    // The seed's formulation: MUMPS needs up to a minute for some of these in the whole arm's
    // (the catalogue above compares the two on that).
    PlanRequest request = testing::with_test_time_limit(
        testing::with_seed_formulation(testing::random_puma_request(rng, i % 3 == 0 ? Method::mpc : Method::direct)));
    request.solver.starting_strategy = StartingStrategy::zero_controls;
    Planner mumps_planner, ldl_planner;
    const PlanResult mumps = mumps_planner.plan(with_solver(request, LinearSolver::mumps));
    const PlanResult ldl = ldl_planner.plan(with_solver(request, LinearSolver::armplan_ldl));
    SCOPED_TRACE("random problem " + std::to_string(i) + " " + to_string(request.method));
    EXPECT_EQ(to_string(ldl.status), std::string(to_string(mumps.status))) << ldl.message;
    EXPECT_NEAR(ldl.iterations, mumps.iterations, 3.0 + 0.02 * mumps.iterations);
    if (is_plan(mumps.status) && is_plan(ldl.status)) {
      EXPECT_LE(std::fabs(ldl.cost - mumps.cost), 1e-8 * std::max(1.0, std::fabs(mumps.cost)));
      for (const std::string& why : testing::plan_violations(request, ldl)) ADD_FAILURE() << why;
    }
  }
}

// Reentrancy: two threads, each with its own Planner (and so its own Ipopt), plan the seed
// concurrently and get bit for bit what a serial run gets. Never try this with MUMPS.
TEST(IpoptLdl, TwoThreadsBitIdenticalToSerial) {
  const PlanRequest direct = with_solver(testing::seed_request(Method::direct), LinearSolver::armplan_ldl);
  const PlanRequest mpc = with_solver(testing::seed_request(Method::mpc), LinearSolver::armplan_ldl);
  // The threads run first: under ctest this is a process of its own, so they also race to be the
  // first to load libhsl.so (which the planner serialises).
  const int repetitions = std::getenv("ARMPLAN_TEST_SANITIZED") ? 1 : 3;
  std::vector<PlanResult> results(4);
  std::vector<std::thread> threads;
  for (int t = 0; t < 2; ++t)
    threads.emplace_back([&, t] {
      Planner planner;
      for (int rep = 0; rep < repetitions; ++rep) {
        results[static_cast<size_t>(2 * t)] = planner.plan(direct);
        results[static_cast<size_t>(2 * t + 1)] = planner.plan(mpc);
      }
    });
  for (auto& th : threads) th.join();
  Planner serial_planner;
  const PlanResult serial_direct = serial_planner.plan(direct);
  const PlanResult serial_mpc = serial_planner.plan(mpc);
  ASSERT_TRUE(is_plan(serial_direct.status));
  ASSERT_TRUE(is_plan(serial_mpc.status));
  for (int t = 0; t < 2; ++t) {
    const PlanResult& d = results[static_cast<size_t>(2 * t)];
    const PlanResult& m = results[static_cast<size_t>(2 * t + 1)];
    EXPECT_TRUE(testing::bitwise_equal(d.controls_rad_s, serial_direct.controls_rad_s)) << "thread " << t;
    EXPECT_TRUE(testing::bitwise_equal(m.controls_rad_s, serial_mpc.controls_rad_s)) << "thread " << t;
    EXPECT_EQ(d.iterations, serial_direct.iterations);
    EXPECT_EQ(m.iterations, serial_mpc.iterations);
    EXPECT_EQ(std::memcmp(&d.cost, &serial_direct.cost, sizeof(double)), 0);
    EXPECT_EQ(std::memcmp(&m.cost, &serial_mpc.cost, sizeof(double)), 0);
  }
}

}  // namespace
}  // namespace armplan
