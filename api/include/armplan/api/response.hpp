#pragma once
// armplan::PlanResult -> the 200 body, and failed results -> ApiError.

#include <nlohmann/json.hpp>
#include <optional>

#include "armplan/api/error.hpp"
#include "armplan/solver/planner.hpp"

namespace armplan::api {

// The 200 body. Precondition: is_plan(result.status).
nlohmann::json serialize_plan(const PlanResult& result);

// The inverse of serialize_plan, for clients and tests: fills what the 200 body carries (not message,
// violation or failed_step). Refuses any other shape.
Expected<PlanResult> parse_plan_response(const nlohmann::json& body);

// The error code of a status; nullopt for the statuses that are plans.
std::optional<ErrorCode> error_code_for(PlanStatus status);

// The error for a result that is not a plan (from check_request() or Planner::plan()). `request` is the
// one planned: it names the joint or obstacle to blame and gives the limits in details.
// Precondition: !is_plan(result.status).
ApiError error_from_result(const PlanResult& result, const PlanRequest& request);

}  // namespace armplan::api
