// armplan_workers_study [PLANS] [ROUNDS]: should the server's planning workers be threads of one
// process or processes? For each linear solver (armplan_ldl, mumps) and each design, 1 and 2
// workers each make PLANS seed direct plans (one start); prints plans per second, the 2-vs-1
// ratio, and whether every plan was optimal and bit-identical to a serial reference.
//   - threads: one Planner per thread in this process (MUMPS solves take the planner's process-wide
//     lock, so mumps threads are safe but serial);
//   - processes: fork()ed children, one Planner each (what armplan-server's armplan-worker is).
// ROUNDS repetitions, interleaved (threads, processes, threads, ...), report the median.
//   build/release/bench/armplan_workers_study 60 5
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "armplan/solver/heap.hpp"
#include "common/catalogue.hpp"
#include "common/plan_checks.hpp"

namespace {

using namespace armplan;
using Clock = std::chrono::steady_clock;

PlanRequest seed(LinearSolver solver) {
  PlanRequest r = testing::seed_request(Method::direct);
  r.solver.max_starts = 1;
  r.solver.linear_solver = solver;
  return r;
}

// Plans `count` times; true when every plan is optimal and equals `reference` bit for bit.
bool plan_many(const PlanRequest& request, int count, const PlanResult& reference) {
  Planner planner;
  bool all_good = true;
  for (int i = 0; i < count; ++i) {
    const PlanResult r = planner.plan(request);
    all_good = all_good && r.status == PlanStatus::optimal &&
               testing::bitwise_equal(r.controls_rad_s, reference.controls_rad_s);
  }
  return all_good;
}

struct Run {
  double seconds = 0;
  bool all_good = true;
};

Run with_threads(const PlanRequest& request, int workers, int plans, const PlanResult& reference) {
  std::atomic<bool> good{true};
  const Clock::time_point t0 = Clock::now();
  std::vector<std::thread> pool;
  for (int w = 0; w < workers; ++w)
    pool.emplace_back([&] {
      if (!plan_many(request, plans, reference)) good = false;
    });
  for (auto& t : pool) t.join();
  return {std::chrono::duration<double>(Clock::now() - t0).count(), good.load()};
}

Run with_processes(const PlanRequest& request, int workers, int plans, const PlanResult& reference) {
  const Clock::time_point t0 = Clock::now();
  std::vector<pid_t> children;
  for (int w = 0; w < workers; ++w) {
    const pid_t pid = ::fork();
    if (pid == 0) _exit(plan_many(request, plans, reference) ? 0 : 1);
    children.push_back(pid);
  }
  bool good = true;
  for (pid_t pid : children) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    good = good && WIFEXITED(status) && WEXITSTATUS(status) == 0;
  }
  return {std::chrono::duration<double>(Clock::now() - t0).count(), good};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int plans = argc > 1 ? std::max(1, std::atoi(argv[1])) : 60;
  const int rounds = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  armplan::configure_process_heap();  // as armplan-worker does; inherited by the forked children
  std::printf("%-12s %-10s %8s %12s %12s %9s %s\n", "solver", "design", "workers", "plans/s", "per plan ms",
              "2 vs 1", "all optimal and identical");
  bool everything_good = true;
  for (LinearSolver solver : {LinearSolver::armplan_ldl, LinearSolver::mumps}) {
    const PlanRequest request = seed(solver);
    // The serial reference (the children forked later inherit none of this planner's use: they make their own).
    PlanResult reference;
    {
      Planner planner;
      reference = planner.plan(request);
    }
    for (const char* design : {"threads", "processes"}) {
      std::vector<double> seconds[3];
      bool good = true;
      for (int round = 0; round < rounds; ++round) {
        for (int workers : {1, 2}) {
          const Run run = std::strcmp(design, "threads") == 0 ? with_threads(request, workers, plans, reference)
                                                              : with_processes(request, workers, plans, reference);
          seconds[workers].push_back(run.seconds);
          good = good && run.all_good;
        }
      }
      double per_second[3] = {0, 0, 0};
      for (int workers : {1, 2}) {
        per_second[workers] = workers * plans / median(seconds[workers]);
        std::printf("%-12s %-10s %8d %12.1f %12.3f %9s %s\n", to_string(solver), design, workers, per_second[workers],
                    1000.0 * median(seconds[workers]) / plans,
                    workers == 2 ? (std::to_string(per_second[2] / per_second[1]).substr(0, 4) + "x").c_str() : "",
                    good ? "yes" : "NO");
      }
      everything_good = everything_good && good;
    }
  }
  return everything_good ? 0 : 1;
}
