// armplan_starts_study: what the starting strategy changes, on seeded random PUMA 560 scenarios.
// For each scenario it plans the direct problem from zero controls and with the multi-start
// strategy, and prints iterations, cost and time side by side; the summary counts the scenarios
// where zero controls end above the best optimum found. Usage: armplan_starts_study [COUNT] [SEED]
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "armplan/solver/heap.hpp"
#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"

namespace {

using namespace armplan;

// The study's scenarios: spheres nearer the middle of the way and less scattered than the
// property tests' (kept as they were when the figures in docs/performance.md were taken).
PlanRequest scenario(std::mt19937_64& rng) { return testing::random_puma_request(rng, Method::direct, {0.25, 0.5, 0.1}); }

}  // namespace

int main(int argc, char** argv) {
  configure_process_heap();
  const int count = argc > 1 ? std::atoi(argv[1]) : 24;
  std::mt19937_64 rng(argc > 2 ? std::strtoull(argv[2], nullptr, 10) : 2026);
  Planner planner;
  int zero_worse = 0, zero_failed = 0, multi_failed = 0;
  double worst_ratio = 1.0, zero_ms = 0.0, multi_ms = 0.0;
  std::printf("%3s %4s | %-10s %5s %10s %8s | %-10s %5s %10s %8s %-14s | %s\n", "#", "obst", "zero", "iter", "cost",
              "ms", "multi", "iter", "cost", "ms", "chosen", "zero/best");
  for (int s = 0; s < count; ++s) {
    PlanRequest r = scenario(rng);
    r.solver.starting_strategy = StartingStrategy::zero_controls;
    const PlanResult zero = planner.plan(r);
    r.solver.starting_strategy = StartingStrategy::multi_start;
    const PlanResult multi = planner.plan(r);
    zero_ms += zero.solve_ms;
    multi_ms += multi.solve_ms;
    zero_failed += is_plan(zero.status) ? 0 : 1;
    multi_failed += is_plan(multi.status) ? 0 : 1;
    double ratio = 0.0;
    if (is_plan(zero.status) && is_plan(multi.status)) {
      ratio = zero.cost / multi.cost;
      if (ratio > 1.0 + 1e-6) ++zero_worse;
      worst_ratio = std::max(worst_ratio, ratio);
    }
    if (std::getenv("STUDY_DUMP") && std::atoi(std::getenv("STUDY_DUMP")) == s) {
      std::printf("start %.17g %.17g %.17g target %.17g %.17g %.17g\n", r.problem.start_rad[0], r.problem.start_rad[1],
                  r.problem.start_rad[2], r.problem.target_m.x(), r.problem.target_m.y(), r.problem.target_m.z());
      for (const Obstacle& o : r.problem.obstacles)
        std::printf("obstacle %.17g %.17g %.17g r %.17g\n", o.center_m.x(), o.center_m.y(), o.center_m.z(), o.radius_m);
    }
    const char* chosen = multi.chosen_start >= 0 ? multi.starts[static_cast<size_t>(multi.chosen_start)].name.c_str() : "-";
    std::printf("%3d %4zu | %-10s %5d %10.6f %8.1f | %-10s %5d %10.6f %8.1f %-14s | %.4f\n", s, r.problem.obstacles.size(),
                to_string(zero.status), zero.iterations, zero.cost, zero.solve_ms, to_string(multi.status),
                multi.iterations, multi.cost, multi.solve_ms, chosen, ratio);
  }
  std::printf("\nzero controls above the best found (> 1e-6 relative): %d of %d; worst ratio %.3f\n", zero_worse, count,
              worst_ratio);
  std::printf("failures: zero controls %d, multi-start %d\n", zero_failed, multi_failed);
  std::printf("total solve ms: zero controls %.1f, multi-start %.1f (ratio %.2f)\n", zero_ms, multi_ms, multi_ms / zero_ms);
  return 0;
}
