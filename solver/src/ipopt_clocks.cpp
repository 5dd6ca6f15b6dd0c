// Ipopt 3.11's process clocks, replaced in every program that opts in (CMake:
// armplan_planning_executable links this object; the solver library leaves it out, as it changes
// Ipopt's statistics and max_cpu_time for everything else in the process).
//
// Why: Ipopt times every phase of every iteration (TimedTask Start/End around evaluations, the
// search direction, the line search ...) with CpuTime() and SysTime(), each a getrusage(RUSAGE_SELF)
// system call: 1146 calls in one seed direct plan (strace -c), ~1.4-1.8 us each on this project's
// virtual machines, about half of that plan's wall time (callgrind, which counts user-space
// instructions only, does not see it). Nothing reads those figures: armplan prints no Ipopt
// statistics, takes its timings with steady_clock and enforces its time limits from the
// intermediate callback (Ipopt's max_cpu_time stays at its default of 10^6 s).
//
// How: libipopt calls its own exported Ipopt::CpuTime / Ipopt::SysTime through the PLT, so a
// definition in the executable interposes on them (the linker exports it because libipopt, a
// dynamic object in the link, defines the same symbol; tests/solver/ipopt_clocks_test.cpp checks
// that the process resolves them here, tests/deploy/runtime_libs.mjs that the installed worker and
// CLI export them, tests/solver/ipopt_clocks_test.cpp also that Ipopt's own statistics count a
// sleep in an evaluation). CpuTime answers monotonic wall-clock seconds (a vDSO read, ~30 ns):
// Ipopt's phase timings become wall timings. Its only other use in 3.11 is max_cpu_time, checked
// only when set below its default of 10^6 s, which the planner never does (it would now limit the
// wall time since the application's first solve: Ipopt keeps that start across re-optimisations).
// SysTime answers 0. WallclockTime is Ipopt's own and already cheap. Plans are bit-identical.
#include <IpUtils.hpp>
#include <chrono>

namespace Ipopt {

Number CpuTime() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

Number SysTime() { return 0.0; }

}  // namespace Ipopt
