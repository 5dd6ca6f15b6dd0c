#include "armplan/api/plan_json.hpp"

#include "armplan/api/request.hpp"
#include "armplan/api/response.hpp"

namespace armplan::api {

JsonResponse error_response(const ApiError& error) {
  return JsonResponse{http_status(error.code), error_body(error), error.code};
}

JsonResponse plan_json(std::string_view body, Planner& planner) noexcept {
  // (Should building even the internal_error body throw, i.e. memory is exhausted, noexcept ends the process.)
  const auto internal = [](const std::string& what) {
    return error_response(make_error(ErrorCode::internal_error, "internal error: " + what));
  };
  try {
    Expected<PlanRequest> request = parse_plan_request(body);
    if (!request) return error_response(request.error());
    const PlanResult result = planner.plan(*request);
    if (is_plan(result.status)) return JsonResponse{200, serialize_plan(result), std::nullopt};
    return error_response(error_from_result(result, *request));
  } catch (const std::exception& e) {
    return internal(e.what());
  } catch (...) {
    return internal("unknown exception");
  }
}

}  // namespace armplan::api
