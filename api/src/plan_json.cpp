#include "armplan/api/plan_json.hpp"

#include "armplan/api/request.hpp"
#include "armplan/api/response.hpp"

namespace armplan::api {

JsonResponse error_response(const ApiError& error) {
  return JsonResponse{http_status(error.code), error_body(error), error.code};
}

JsonResponse plan_json(std::string_view body, Planner& planner) noexcept {
  return plan_json(body, planner, PlanJsonOptions{}).response;
}

PlanJsonOutcome plan_json(std::string_view body, Planner& planner, const PlanJsonOptions& options) noexcept {
  // (Should building even the internal_error body throw, i.e. memory is exhausted, noexcept ends the process.)
  const auto internal = [](const std::string& what) {
    return PlanJsonOutcome{error_response(make_error(ErrorCode::internal_error, "internal error: " + what)), {}, {}};
  };
  try {
    // Planner::plan refuses what check_request() refuses, with the same result, which becomes the
    // same error body below.
    Expected<PlanRequest> request = parse_plan_request_to_plan(body);
    if (!request) return PlanJsonOutcome{error_response(request.error()), std::nullopt, std::nullopt};
    if (options.time_limit_ms) request->solver.time_limit_ms = *options.time_limit_ms;
    PlanResult result = planner.plan(*request);
    if (options.on_planned) options.on_planned();
    if (is_refusal(result.status)) {
      // Refused before any solve (check_request): reported as the parser would have, with no
      // planner outcome (no method, no linear solver) for logs and metrics.
      return PlanJsonOutcome{error_response(error_from_result(result, *request)), std::nullopt, std::nullopt};
    }
    PlanJsonOutcome out;
    out.method = request->method;
    out.response = is_plan(result.status) ? JsonResponse{200, serialize_plan(result, request->problem), std::nullopt}
                                          : error_response(error_from_result(result, *request));
    result.controls_rad_s.clear();
    result.joints_rad.clear();
    result.end_effector_m.clear();
    result.distance_to_target_m.clear();
    out.result = std::move(result);
    return out;
  } catch (const std::exception& e) {
    return internal(e.what());
  } catch (...) {
    return internal("unknown exception");
  }
}

}  // namespace armplan::api
