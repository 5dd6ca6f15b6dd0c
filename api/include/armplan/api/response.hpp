#pragma once
// armplan::PlanResult -> the 200 body, and failed results -> ApiError.

#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include "armplan/api/error.hpp"
#include "armplan/solver/planner.hpp"

namespace armplan::api {

// The 200 body of a plan of `problem`: the result's trajectory and figures, and the problem's resolved
// arm (preset name, chain in the request's format, limits, collision spheres) and collision setting
// (with result.substeps, the samples per step used), so that the body alone is enough to draw or
// check the plan. Precondition: is_plan(result.status).
nlohmann::json serialize_plan(const PlanResult& result, const Problem& problem);

// What a 200 body tells of the problem beyond PlanResult: the arm and collision setting planned with.
struct PlannedSetting {
  Arm arm;                       // name = the body's arm.preset
  CollisionSettings collision;   // substeps: the number used (PlanResult::substeps), 0 when not continuous
  std::vector<Obstacle> obstacles;  // the request's, as planned with
};

// The inverse of serialize_plan, for clients and tests: fills what the 200 body carries (not message,
// violation or failed_step), and `setting` when given. Refuses any other shape.
Expected<PlanResult> parse_plan_response(const nlohmann::json& body, PlannedSetting* setting = nullptr);
// The same from the body's text, as a file or the service holds it: a service body's request_id and
// timing.queue_ms are accepted (and dropped). Text that is not JSON is invalid_json.
Expected<PlanResult> parse_plan_response_text(std::string_view text, PlannedSetting* setting = nullptr);

// What the service puts around api's bodies (openapi.yaml: PlanResponse, PlanErrorBody): the
// request's id beside the body, and a plan's wait, timing.queue_ms. The one place that unwraps it.
struct ServiceEnvelope {
  std::string request_id;          // empty when the body has none
  std::optional<double> queue_ms;  // plans only
};
// A service's 200 body: the plan, read strictly (parse_plan_response) once the envelope is off.
Expected<PlanResult> parse_service_plan(std::string_view text, ServiceEnvelope* envelope = nullptr,
                                        PlannedSetting* setting = nullptr);
// A service's error body: the error (exactly the documented shape) once the envelope is off, or
// nullopt for anything else.
std::optional<ApiError> parse_service_error(std::string_view text, ServiceEnvelope* envelope = nullptr);

// The error code of a status; nullopt for the statuses that are plans.
std::optional<ErrorCode> error_code_for(PlanStatus status);

// The error for a result that is not a plan (from check_request() or Planner::plan()). `request` is the
// one planned: it names the joint or obstacle to blame and gives the limits in details.
// Precondition: !is_plan(result.status).
ApiError error_from_result(const PlanResult& result, const PlanRequest& request);

}  // namespace armplan::api
