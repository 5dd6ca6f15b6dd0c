#pragma once
// The planner: one object per worker, reused across plans (it keeps its Ipopt application and its
// problem structures). Not thread-safe: use one Planner per thread. Note that Debian's Ipopt 3.11
// with MUMPS is not reentrant across threads of one process either (see the README).

#include <memory>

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
