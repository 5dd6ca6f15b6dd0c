#include "armplan/api/error.hpp"

#include "json_read.hpp"

namespace armplan::api {

std::optional<ErrorCode> error_code_from_string(std::string_view name) {
  for (const auto& info : kErrorCodes) {
    if (info.name == name) return info.code;
  }
  return std::nullopt;
}

ApiError make_error(ErrorCode code, std::string message, std::string field, nlohmann::json details) {
  ApiError error;
  error.code = code;
  error.message = std::move(message);
  error.field = std::move(field);
  error.details = details.is_object() ? std::move(details) : nlohmann::json::object();
  return error;
}

nlohmann::json error_body(const std::string& code, const std::string& message, const std::string& field,
                          const nlohmann::json& details, const std::string& request_id) {
  nlohmann::json inner = {{"code", code}, {"message", message}};
  if (!field.empty()) inner["field"] = field;
  inner["details"] = details.is_object() ? details : nlohmann::json::object();
  nlohmann::json body = {{"error", std::move(inner)}};
  if (!request_id.empty()) body["request_id"] = request_id;
  return body;
}

nlohmann::json error_body(const ApiError& error) {
  return error_body(std::string(to_string(error.code)), error.message, error.field, error.details);
}

std::optional<ApiError> parse_error_body(const nlohmann::json& body) {
  using namespace detail;
  try {
    expect_object(body, "", {"error"});
    const json& inner = required_member(body, "", "error");
    expect_object(inner, "/error", {"code", "message", "field", "details"});
    const auto code = error_code_from_string(read_string(required_member(inner, "/error", "code"), "/error/code"));
    if (!code) return std::nullopt;
    ApiError error;
    error.code = *code;
    error.message = read_string(required_member(inner, "/error", "message"), "/error/message");
    if (const json* field = find_member(inner, "field")) {
      error.field = read_string(*field, "/error/field");
      // A present field is never empty: "" (the whole body) is spelled by omitting it.
      if (error.field.empty() || error.field[0] != '/') return std::nullopt;
    }
    const json& details = required_member(inner, "/error", "details");
    require_object(details, "/error/details");
    error.details = details;
    return error;
  } catch (const ReadError&) {
    return std::nullopt;
  }
}

std::string dump_json(const nlohmann::json& value, int indent) {
  return value.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

std::string service_error_text(const ApiError& error, const std::string& request_id) {
  return dump_json(error_body(std::string(to_string(error.code)), error.message, error.field, error.details, request_id));
}

}  // namespace armplan::api
