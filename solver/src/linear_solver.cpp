#include "linear_solver.hpp"

#include <dlfcn.h>

#include <algorithm>

#include "armplan/solver/planner.hpp"

// Ipopt 3.11's linear-solver loader (libipopt, declared in coin/HSLLoader.h, which needs Ipopt's
// configuration macros): we load libhsl.so once ourselves, because the loader's statics are not
// synchronised and two Ipopt instances in two threads would otherwise race on the first load.
extern "C" {
int LSL_loadHSL(const char* libname, char* msgbuf, int msglen);
int LSL_isMA27available();
}

namespace armplan {
namespace detail {

// Empty when Ipopt can use armplan's libhsl.so (MA27 entry points), else why not. Loaded once
// per process, thread-safely.
const std::string& armplan_ldl_unavailable() {
  static const std::string reason = []() -> std::string {
    if (LSL_isMA27available()) return {};
    char buffer[512] = "unknown error";
    if (LSL_loadHSL(nullptr, buffer, static_cast<int>(sizeof buffer)) != 0)
      return std::string("libhsl.so could not be loaded: ") + buffer;
    if (!LSL_isMA27available()) return "libhsl.so lacks the MA27 entry points";
    return {};
  }();
  return reason;
}

namespace {

using SetDeadline = void (*)(long long);

// libhsl.so as Ipopt's loader opened it (RTLD_NOLOAD: found, not loaded again); null without it.
SetDeadline deadline_entry() {
  static const SetDeadline entry = []() -> SetDeadline {
    if (!armplan_ldl_unavailable().empty()) return nullptr;
    void* hsl = dlopen("libhsl.so", RTLD_NOW | RTLD_NOLOAD);
    if (hsl == nullptr) return nullptr;
    return reinterpret_cast<SetDeadline>(dlsym(hsl, "armplan_kkt_set_deadline"));
  }();
  return entry;
}

}  // namespace

FactorDeadline::FactorDeadline(std::chrono::steady_clock::time_point deadline) {
  if (SetDeadline set = deadline_entry())
    set(std::max<long long>(1, std::chrono::duration_cast<std::chrono::nanoseconds>(deadline.time_since_epoch()).count()));
}

FactorDeadline::~FactorDeadline() {
  if (SetDeadline set = deadline_entry()) set(0);
}

bool FactorDeadline::available() { return deadline_entry() != nullptr; }

// MUMPS (Debian's, sequential) keeps global state: two solves in two threads of one process crash.
// Every MUMPS solve holds this lock, so a Planner is safe in threads whatever its linear solver; in
// a single-threaded process (the server's workers) it is never contended.
std::mutex& mumps_lock() {
  static std::mutex m;
  return m;
}

// The Ipopt outcomes that a broken step computation ends in (a factorisation that failed, a
// singular system inertia correction could not fix, NaNs out of a solve): these are repeated with
// MUMPS. Ipopt answers a fatal factorisation error by entering its restoration phase, whose own
// factorisations fail too, so Restoration_Failed is among them; it can also be the problem's own
// doing, and then the repeat costs a second failing solve (within the same time limit).
bool linear_solver_may_be_at_fault(Ipopt::ApplicationReturnStatus s) {
  switch (s) {
    case Ipopt::Restoration_Failed:
    case Ipopt::Error_In_Step_Computation:
    case Ipopt::Invalid_Number_Detected:
    case Ipopt::Internal_Error:
    case Ipopt::Unrecoverable_Exception:
    case Ipopt::NonIpopt_Exception_Thrown:
    case Ipopt::Insufficient_Memory:
      return true;
    default:
      return false;
  }
}

LinearSolver effective_linear_solver(const SolverSettings& settings) {
  if (settings.linear_solver == LinearSolver::armplan_ldl && !armplan_ldl_unavailable().empty())
    return LinearSolver::mumps;
  return settings.linear_solver;
}

}  // namespace detail

const std::string& armplan_ldl_unavailable_reason() {
  return detail::armplan_ldl_unavailable();
}

}  // namespace armplan
