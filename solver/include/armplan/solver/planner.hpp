#pragma once
// The planner: one object per worker, reused across plans (it keeps its Ipopt application and its
// problem structures). Not thread-safe: use one Planner per thread. Planners in several threads run
// in parallel with armplan_ldl; MUMPS solves (Debian's MUMPS is not reentrant) take a process-wide
// lock, so they are safe in threads but serial.

#include <memory>
#include <string>

#include "armplan/solver/problem.hpp"
#include "armplan/solver/result.hpp"

namespace armplan {

struct PlanRequest {
  Method method = Method::direct;
  Problem problem;
  DirectSettings direct;
  MpcSettings mpc;
  SolverSettings solver;
};

// Checks the request's preconditions without solving: consistent arm, sizes, finite numbers,
// positive dt and radii, the start within limits and out of every obstacle, the target out of every
// obstacle. Returns nullopt when the request can be planned, otherwise a result carrying the status
// (invalid_problem, start_out_of_limits, start_in_collision, target_in_collision), the message and,
// where one joint or obstacle is to blame, violation.index.
std::optional<PlanResult> check_request(const PlanRequest& request);

// What a plan may cost, as a size, for admission and scheduling (armplan-server's fair queue):
// summed over every NLP the plan may solve (each start of a direct plan; each start of an MPC
// plan's first step and each later step up to max_steps), its variables plus its clearance rows
// before screening. An Ipopt iteration's time is linear in it (evaluations and the KKT solve are
// linear in rows); iterations are not predicted. The seed's examples: ~2.5e4 (direct), ~6e5 (MPC).
// Precondition: check_request(request) found nothing invalid.
double plan_work(const PlanRequest& request);

// Clearance rows of the largest NLP the request may build, before screening: steps x (samples per
// step x bodies x obstacles + the samples of each self-collision pair whose spheres can meet). The
// request is refused beyond kMaxClearanceRows. Precondition: a consistent arm (validate_arm).
double clearance_row_bound(const PlanRequest& request);

// Empty when armplan_ldl can be used in this process (libhsl.so loaded, once, thread-safely),
// otherwise why not; plans asking for it then use MUMPS.
const std::string& armplan_ldl_unavailable_reason();

class Planner {
 public:
  Planner();
  ~Planner();
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;

  // Plans with the request's method. Never throws; every failure is a status.
  PlanResult plan(const PlanRequest& request);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armplan
