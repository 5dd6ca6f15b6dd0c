#pragma once
// Private helpers of api/: strict readers of JSON values that name the offending member by its JSON
// Pointer. They report by throwing ReadError, which the public entry points catch: nothing leaves
// the library as an exception.

#include <cstddef>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "armplan/api/error.hpp"

namespace armplan::api::detail {

using nlohmann::json;

struct ReadError {
  ApiError error;
};

// RFC 6901: "~" -> "~0", "/" -> "~1".
std::string pointer_token(std::string_view key);
inline std::string child(const std::string& pointer, std::string_view key) { return pointer + "/" + pointer_token(key); }
inline std::string child(const std::string& pointer, std::size_t index) { return pointer + "/" + std::to_string(index); }

// "null", "boolean", "integer", "number", "string", "array" or "object".
const char* type_name(const json& value);
std::string number_text(double value);

// Throws ReadError{invalid_request at `field`, details {"rule": rule, ...extra}}.
[[noreturn]] void fail(const std::string& field, std::string_view rule, const std::string& what,
                       json extra = json::object());

struct Range {
  double min;
  double max;
  bool min_exclusive = false;
  bool max_exclusive = false;
};
constexpr Range closed(double min, double max) { return {min, max, false, false}; }
constexpr Range left_open(double min, double max) { return {min, max, true, false}; }

void require_object(const json& value, const std::string& pointer);
// An object whose members are all in `allowed` (an unknown one fails with rule "unknown field").
void require_members(const json& value, const std::string& pointer, std::initializer_list<std::string_view> allowed);
inline void expect_object(const json& value, const std::string& pointer,
                          std::initializer_list<std::string_view> allowed) {
  require_object(value, pointer);
  require_members(value, pointer, allowed);
}
const json* find_member(const json& object, std::string_view key);
const json& required_member(const json& object, const std::string& pointer, std::string_view key);

double read_number(const json& value, const std::string& pointer, const Range& range);
// Integral numbers (10 and 10.0 alike, as JSON Schema's "integer"), bounds checked before conversion.
int read_integer(const json& value, const std::string& pointer, int min, int max);
bool read_bool(const json& value, const std::string& pointer);
std::string read_string(const json& value, const std::string& pointer);
// The index of the value in `allowed` (rule "enum" otherwise).
std::size_t read_enum(const json& value, const std::string& pointer, const std::vector<std::string>& allowed);
void require_array(const json& value, const std::string& pointer);
// An array of length in [min_items, max_items], checked before anything is read or allocated.
void require_items(const json& value, const std::string& pointer, std::size_t min_items, std::size_t max_items);
std::vector<double> read_numbers(const json& value, const std::string& pointer, std::size_t size, const Range& range);

}  // namespace armplan::api::detail
