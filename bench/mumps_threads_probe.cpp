// armplan_mumps_threads_probe [THREADS] [SOLVES]: runs the seed's direct solve SOLVES times in
// each of THREADS threads, every thread with its own Planner (its own IpoptApplication), and
// prints how many solves ended optimal. With Debian's Ipopt 3.11 + MUMPS, two threads crash the
// process (SIGSEGV or heap corruption) in the first solves: why the server's workers are processes.
//   for i in $(seq 10); do build/release/bench/armplan_mumps_threads_probe 2; echo "exit $?"; done
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "common/catalogue.hpp"

int main(int argc, char** argv) {
  using namespace armplan;
  const int threads = argc > 1 ? std::atoi(argv[1]) : 2;
  const int solves = argc > 2 ? std::atoi(argv[2]) : 10;
  std::atomic<int> optimal{0}, other{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&] {
      Planner planner;
      PlanRequest r = testing::seed_request(Method::direct);
      r.solver.starting_strategy = StartingStrategy::zero_controls;
      for (int i = 0; i < solves; ++i) (planner.plan(r).status == PlanStatus::optimal ? optimal : other)++;
    });
  }
  for (auto& t : pool) t.join();
  std::printf("threads %d: %d of %d solves optimal, %d not\n", threads, optimal.load(), threads * solves, other.load());
  return other.load() == 0 ? 0 : 1;
}
