#pragma once
// Ipopt's process clocks as armplan defines them (see ipopt_clocks.cpp). The planner calls this,
// which makes every program that plans link ipopt_clocks.cpp out of the static solver library (an
// archive member nothing references would be left out, and Ipopt would keep its getrusage clocks).

namespace armplan::detail {

using IpoptClock = double (*)();
IpoptClock ipopt_cpu_clock();

}  // namespace armplan::detail
