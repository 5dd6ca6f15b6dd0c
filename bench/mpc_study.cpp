// armplan_mpc_study: how MPC rollouts behave over the test catalogue and seeded random PUMA 560
// scenarios — outcome, steps, executed cost, Ipopt iterations per warm step (steps after the
// first, cold one; a failed rollout's failing step is not among them), the median warm step,
// linear-solver fallbacks (all steps), and whether the executed trajectory passes the tests' plan
// checks. For comparing solver settings between builds: everything but the times is the same in
// every run of one build.
// Usage: armplan_mpc_study [RANDOM_COUNT] [SEED]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "armplan/solver/heap.hpp"
#include "common/catalogue.hpp"
#include "common/percentile.hpp"
#include "common/plan_checks.hpp"

namespace {

using namespace armplan;

struct Row {
  std::string name;
  PlanRequest request;
};

}  // namespace

int main(int argc, char** argv) {
  configure_process_heap();
  const int count = argc > 1 ? std::atoi(argv[1]) : 24;
  std::mt19937_64 rng(argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 2026);
  std::vector<Row> rows;
  for (testing::CatalogueEntry& e : testing::problem_catalogue()) {
    e.request.method = Method::mpc;
    rows.push_back({e.name, e.request});
    e.request.mpc.terminal_weight = 1.0;
    rows.push_back({e.name + "+V", e.request});
  }
  for (int s = 0; s < count; ++s) rows.push_back({"random_" + std::to_string(s), testing::random_puma_request(rng, Method::mpc)});

  Planner planner;
  int warm_steps = 0, warm_iterations = 0, failed = 0, violated = 0, fallbacks = 0;
  std::vector<double> all_warm_ms;
  std::printf("%-28s %-13s %5s %12s %9s %8s %4s %s\n", "problem", "status", "steps", "cost", "it/warm", "warm_ms", "fb",
              "checks");
  for (const Row& row : rows) {
    const PlanResult r = planner.plan(row.request);
    int it = 0;
    std::vector<double> ms;
    for (size_t k = 1; k < r.step_iterations.size(); ++k) {
      it += r.step_iterations[k];
      ms.push_back(r.step_solve_ms[k]);
    }
    const int warm = static_cast<int>(ms.size());
    warm_steps += warm;
    warm_iterations += it;
    all_warm_ms.insert(all_warm_ms.end(), ms.begin(), ms.end());
    fallbacks += r.linear_solver_fallbacks;
    const std::vector<std::string> problems = testing::plan_violations(row.request, r);
    failed += is_plan(r.status) ? 0 : 1;
    violated += problems.empty() ? 0 : 1;
    std::printf("%-28s %-13s %5d %12.8f %9.3f %8.3f %4d %s\n", row.name.c_str(), to_string(r.status),
                static_cast<int>(r.step_iterations.size()), r.cost, warm ? static_cast<double>(it) / warm : 0.0,
                testing::percentile(ms, 50.0), r.linear_solver_fallbacks,
                problems.empty() ? "ok" : problems.front().c_str());
  }
  std::printf("\n%zu rollouts: %d not a plan, %d failing the plan checks, %d linear-solver fallbacks; %d warm steps, "
              "%.3f Ipopt iterations per warm step, median warm step %.3f ms\n",
              rows.size(), failed, violated, fallbacks, warm_steps,
              warm_steps ? static_cast<double>(warm_iterations) / warm_steps : 0.0,
              testing::percentile(all_warm_ms, 50.0));
  return 0;
}
