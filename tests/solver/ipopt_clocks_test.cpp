// Ipopt's process clocks are armplan's (solver/src/ipopt_clocks.cpp): libipopt resolves
// Ipopt::CpuTime / Ipopt::SysTime through the process' global scope, which is what dlsym with
// RTLD_DEFAULT searches. If the definitions were not linked in or not exported, the stock ones
// (getrusage, process CPU time) would answer: then this fails.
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
  Planner planner;  // the planner is what links the definitions into a program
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

}  // namespace
}  // namespace armplan
