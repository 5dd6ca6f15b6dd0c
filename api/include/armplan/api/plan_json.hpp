#pragma once
// The whole contract in one call: request body -> parse -> validate -> plan -> response body.
// Shared by the HTTP server and the CLI so that both answer exactly alike.

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include "armplan/api/error.hpp"
#include "armplan/solver/planner.hpp"

namespace armplan::api {

struct JsonResponse {
  int http_status = 200;
  nlohmann::json body;
  std::optional<ErrorCode> error;  // set exactly when body is an error body
};

JsonResponse error_response(const ApiError& error);

// Never throws: an unexpected exception becomes internal_error (500).
JsonResponse plan_json(std::string_view body, Planner& planner) noexcept;

// What a service may impose on a request it has accepted.
struct PlanJsonOptions {
  // Replaces solver.time_limit_ms: the time left of the request's budget when a worker takes it.
  std::optional<double> time_limit_ms;
  // Called once the planner has returned, before the response is built (a worker tells its server
  // that the answer is near). Must not throw.
  std::function<void()> on_planned;
};

// The same, with the service's overrides; also reports the result for logs and metrics.
struct PlanJsonOutcome {
  JsonResponse response;
  // Both unset for a request refused before planning: by the parser, or by the planner's own
  // check_request() (start or target refused, an invalid problem), as parse_plan_request refuses it.
  std::optional<Method> method;  // set once the request parsed
  std::optional<PlanResult> result;  // set when the planner ran (trajectory arrays cleared)
};
PlanJsonOutcome plan_json(std::string_view body, Planner& planner, const PlanJsonOptions& options) noexcept;

}  // namespace armplan::api
