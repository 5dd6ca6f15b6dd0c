#pragma once
// Error codes of the contract, the one table that maps them to HTTP statuses and CLI exit codes,
// and the error body {"error": {code, message, field?, details}}.

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace armplan::api {

enum class ErrorCode {
  invalid_json,
  invalid_request,
  start_out_of_limits,
  start_in_collision,
  target_in_collision,
  infeasible,
  not_converged,
  solver_failed,
  time_limit_exceeded,
  // Reserved for the HTTP server; the planner never produces them.
  body_too_large,
  unsupported_media_type,
  not_found,
  method_not_allowed,
  overloaded,
  shutting_down,
  // Refusals of the HTTP layer, before a request reaches a route.
  request_timeout,
  headers_too_large,
  not_implemented,
  http_version_not_supported,
  internal_error,
};

// CLI exit codes: 0 a plan, 2 the request is invalid, 3 planning (or the service) failed, 4 timed out.
inline constexpr int kExitOk = 0;
inline constexpr int kExitInvalid = 2;
inline constexpr int kExitFailed = 3;
inline constexpr int kExitTimeLimit = 4;

struct ErrorCodeInfo {
  ErrorCode code;
  std::string_view name;  // the wire name, error.code
  int http_status;
  int exit_code;
};

// THE table. Order follows the enum so that lookup is an index.
inline constexpr std::array<ErrorCodeInfo, 20> kErrorCodes = {{
    {ErrorCode::invalid_json, "invalid_json", 400, kExitInvalid},
    {ErrorCode::invalid_request, "invalid_request", 400, kExitInvalid},
    {ErrorCode::start_out_of_limits, "start_out_of_limits", 422, kExitInvalid},
    {ErrorCode::start_in_collision, "start_in_collision", 422, kExitInvalid},
    {ErrorCode::target_in_collision, "target_in_collision", 422, kExitInvalid},
    {ErrorCode::infeasible, "infeasible", 422, kExitFailed},
    {ErrorCode::not_converged, "not_converged", 422, kExitFailed},
    {ErrorCode::solver_failed, "solver_failed", 422, kExitFailed},
    {ErrorCode::time_limit_exceeded, "time_limit_exceeded", 504, kExitTimeLimit},
    {ErrorCode::body_too_large, "body_too_large", 413, kExitFailed},
    {ErrorCode::unsupported_media_type, "unsupported_media_type", 415, kExitFailed},
    {ErrorCode::not_found, "not_found", 404, kExitFailed},
    {ErrorCode::method_not_allowed, "method_not_allowed", 405, kExitFailed},
    {ErrorCode::overloaded, "overloaded", 429, kExitFailed},
    {ErrorCode::shutting_down, "shutting_down", 503, kExitFailed},
    {ErrorCode::request_timeout, "request_timeout", 408, kExitFailed},
    {ErrorCode::headers_too_large, "headers_too_large", 431, kExitFailed},
    {ErrorCode::not_implemented, "not_implemented", 501, kExitFailed},
    {ErrorCode::http_version_not_supported, "http_version_not_supported", 505, kExitFailed},
    {ErrorCode::internal_error, "internal_error", 500, kExitFailed},
}};

constexpr const ErrorCodeInfo& error_code_info(ErrorCode code) { return kErrorCodes[static_cast<std::size_t>(code)]; }
constexpr std::string_view to_string(ErrorCode code) { return error_code_info(code).name; }
constexpr int http_status(ErrorCode code) { return error_code_info(code).http_status; }
constexpr int exit_code(ErrorCode code) { return error_code_info(code).exit_code; }
std::optional<ErrorCode> error_code_from_string(std::string_view name);

struct ApiError {
  ErrorCode code = ErrorCode::internal_error;
  std::string message;
  // JSON Pointer (RFC 6901) of the one member to blame; empty when no single member is (the body
  // as a whole, or a failure of the plan itself). The error body omits it when empty.
  std::string field;
  nlohmann::json details = nlohmann::json::object();  // always an object
};

ApiError make_error(ErrorCode code, std::string message, std::string field = {},
                    nlohmann::json details = nlohmann::json::object());

// {"error": {"code", "message", "field" (when not empty), "details"}}.
nlohmann::json error_body(const ApiError& error);
// The same shape for any code string, with the service's request_id member when not empty: for a
// client's own codes (transport_error, invalid_response) beside the service's. One builder of
// error bodies for everyone.
nlohmann::json error_body(const std::string& code, const std::string& message, const std::string& field,
                          const nlohmann::json& details, const std::string& request_id = {});
// error_body with the service's request_id member (when not empty), serialised: every error answer
// of the service, whoever decides it (the HTTP layer, the pool, a worker).
std::string service_error_text(const ApiError& error, const std::string& request_id);
// The inverse, for clients and tests: nullopt unless `body` has exactly the documented shape.
std::optional<ApiError> parse_error_body(const nlohmann::json& body);

// Serialises for output: never throws on odd strings (invalid UTF-8 is replaced), indent < 0 is one line.
std::string dump_json(const nlohmann::json& value, int indent = -1);

// A value or the error that prevented it (C++17 stand-in for std::expected).
template <class T, class E = ApiError>
class Expected {
 public:
  Expected(T value) : value_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit by design
  Expected(E error) : value_(std::in_place_index<1>, std::move(error)) {}  // NOLINT
  bool has_value() const { return value_.index() == 0; }
  explicit operator bool() const { return has_value(); }
  const T& value() const& { return std::get<0>(value_); }
  T& value() & { return std::get<0>(value_); }
  T&& value() && { return std::get<0>(std::move(value_)); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }
  const E& error() const& { return std::get<1>(value_); }
  E&& error() && { return std::get<1>(std::move(value_)); }

 private:
  std::variant<T, E> value_;
};

}  // namespace armplan::api
