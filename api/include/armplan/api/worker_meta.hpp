#pragma once
// The metadata frame a server worker sends before each answer body (server/src/worker_main.cpp
// writes it): what the server logs and counts without parsing the body.

#include <string>
#include <string_view>

#include "armplan/api/error.hpp"

namespace armplan::api {

struct WorkerAnswerMeta {
  int http_status = 500;
  std::string code;           // error code, empty for a plan
  std::string method;         // "direct" | "mpc", empty when the request did not parse
  std::string status;         // PlanStatus name when the planner ran
  std::string linear_solver;  // when the planner ran
  int iterations = 0;
  int linear_solver_fallbacks = 0;
  double solve_ms = 0.0;
  double worker_ms = 0.0;
  double total_ms = 0.0;   // the plan's timing.total_ms  // from the job's arrival in the worker to its answer being ready
  // The worker ends after this answer (its memory stayed above its limit after it released what it
  // could): the server replaces it at once, counted as a recycle, not as a fault.
  bool recycle = false;
};

// The metadata of `text`: an object with an integral http_status in [100, 599] and, each optional,
// the members above with their types (members it does not name are ignored). Anything else -- not
// JSON, a member of another type, a number out of range -- is an error: the worker that sent it is
// broken. Never throws.
Expected<WorkerAnswerMeta> parse_worker_answer_meta(std::string_view text);

}  // namespace armplan::api
