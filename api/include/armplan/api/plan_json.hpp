#pragma once
// The whole contract in one call: request body -> parse -> validate -> plan -> response body.
// Shared by the HTTP server and the CLI so that both answer exactly alike.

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

}  // namespace armplan::api
