#pragma once
// Ipopt's process clocks as armplan defines them (see ipopt_clocks.cpp). The planner takes their
// addresses, which also makes every program that plans link ipopt_clocks.cpp out of the static
// solver library (an archive member nothing referenced would be left out, and Ipopt would keep
// its getrusage clocks).

namespace armplan::detail {

using IpoptClock = double (*)();
IpoptClock ipopt_cpu_clock();
IpoptClock ipopt_sys_clock();

}  // namespace armplan::detail
