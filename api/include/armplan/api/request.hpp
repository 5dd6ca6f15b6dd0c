#pragma once
// POST /v1/plan request body -> armplan::PlanRequest. Shape, types, sizes and bounds are checked
// here (see limits.hpp); the problem's own preconditions by armplan::check_request(). The first
// problem found is reported, in the order of the schema (openapi.yaml).

#include <nlohmann/json.hpp>
#include <string_view>

#include "armplan/api/error.hpp"
#include "armplan/solver/planner.hpp"

namespace armplan::api {

// Never throws. Errors: invalid_json (field "", details.byte), invalid_request (field, details.rule),
// start_out_of_limits, start_in_collision, target_in_collision, body_too_large.
Expected<PlanRequest> parse_plan_request(std::string_view body) noexcept;

// The same on an already parsed document (no invalid_json / body_too_large then).
Expected<PlanRequest> plan_request_from_json(const nlohmann::json& body) noexcept;

}  // namespace armplan::api
