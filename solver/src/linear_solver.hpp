#pragma once
// Which linear solver Ipopt factorises with, and what each needs: armplan_ldl through libhsl.so
// (loaded once per process), MUMPS behind a process-wide lock and with an ordering that suits the
// problem's length, and which Ipopt outcomes a broken factorisation ends in.

#include <IpIpoptApplication.hpp>
#include <chrono>
#include <mutex>
#include <string>

#include "armplan/solver/problem.hpp"

namespace armplan::detail {

// Empty when Ipopt can use armplan's libhsl.so (MA27 entry points), else why not. Loaded once
// per process, thread-safely.
const std::string& armplan_ldl_unavailable();

// Scopes a deadline for the armplan_ldl factorisations of the calling thread (libhsl.so's
// armplan_kkt_set_deadline, found once with dlsym): Ipopt's callbacks stop a solve between
// evaluations, but one factorisation of a degenerate KKT system can take seconds. Without the
// entry point (another libhsl.so), it does nothing.
class FactorDeadline {
 public:
  explicit FactorDeadline(std::chrono::steady_clock::time_point deadline);
  ~FactorDeadline();
  FactorDeadline(const FactorDeadline&) = delete;
  FactorDeadline& operator=(const FactorDeadline&) = delete;
  // Whether libhsl.so's deadline entry point was found (tests).
  static bool available();
};

// The solver a plan asking for `settings.linear_solver` gets: MUMPS where armplan_ldl cannot load.
LinearSolver effective_linear_solver(const SolverSettings& settings);

// Held by every MUMPS solve (Debian's sequential MUMPS keeps global state).
std::mutex& mumps_lock();

// Whether Ipopt's outcome can be the linear solver's doing (then the solve is repeated with MUMPS).
bool linear_solver_may_be_at_fault(Ipopt::ApplicationReturnStatus s);

// Steps an NLP needs before MUMPS may order its KKT system with PORD. PORD, as MUMPS calls it,
// ends the process (exit from orderMinPriority: "no valid number of stages in multisector")
// whenever the graph it is handed is complete: it merges indistinguishable vertices -- all the
// vertices of a complete graph -- into one, always builds a two-stage multisector (its own "fewer
// than 100 nodes: no separators" fallback runs only at a message level MUMPS never sets), and
// refuses a graph with fewer vertices than stages. The graph is MUMPS's compressed one, where each
// 2x2 pivot of its matching (two adjacent vertices) is one node; it is complete, for instance, for
// one joint and one step, for fixed velocities (Ipopt removes fixed variables) and one step, and
// for one joint, fixed velocities and two steps. Our KKT graph is banded in time: a vertex
// (variable, row or slack) of step k touches steps k - 1 to k + 1 only, so a merged pair spans at
// most two steps, and from 5 steps on no node of the first step is adjacent to one of the last:
// the graph is never complete, whatever MUMPS matches. Shorter problems are ordered with AMD, a
// minimum-degree ordering like the one PORD means for small graphs. PORD was measured
// (docs/performance.md) on the seed's direct plan (K = 26), on K = 201 and on the seed's MPC
// horizon of 10.
constexpr int kMinStepsForPord = 5;

}  // namespace armplan::detail
