#pragma once
// The metadata frames between armplan-server and its workers (server/src/frame.hpp carries them):
// the job's, sent with each request body, and the answer's, sent before each answer body -- what the
// server logs and counts without parsing the body. Both written and read here, the one place that
// knows JSON.

#include <functional>
#include <string>
#include <string_view>

#include "armplan/api/error.hpp"
#include "armplan/solver/planner.hpp"

namespace armplan::api {

struct WorkerJobMeta {
  std::string request_id;
  double time_limit_ms = 0.0;  // what is left of the request's budget when the worker gets it
  double queue_ms = 0.0;       // how long it waited, for the plan's timing.queue_ms
};
std::string worker_job_meta_text(const WorkerJobMeta& meta);
// Lenient, for the worker: members missing or of another type keep their defaults (time_limit_ms 0:
// the request's own limit). Never throws.
WorkerJobMeta parse_worker_job_meta(std::string_view text) noexcept;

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
std::string worker_answer_meta_text(const WorkerAnswerMeta& meta);

// What a worker answers for one job: the metadata (without worker_ms and recycle, which the worker
// adds) and the body, a plan or error body with the service's members (request_id; for a plan
// timing.queue_ms). Never throws.
struct WorkerAnswer {
  WorkerAnswerMeta meta;
  std::string body;
};
// `on_planned`: as PlanJsonOptions::on_planned.
WorkerAnswer answer_worker_job(std::string_view meta_text, std::string_view body, Planner& planner,
                               const std::function<void()>& on_planned = {}) noexcept;

}  // namespace armplan::api
