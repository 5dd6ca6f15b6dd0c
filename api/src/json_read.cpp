#include "json_read.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace armplan::api::detail {

std::string pointer_token(std::string_view key) {
  std::string out;
  out.reserve(key.size());
  for (const char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

const char* type_name(const json& value) {
  switch (value.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return "boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned: return "integer";
    case json::value_t::number_float: return "number";
    case json::value_t::string: return "string";
    case json::value_t::array: return "array";
    case json::value_t::object: return "object";
    default: return "binary";
  }
}

std::string number_text(double value) { return json(value).dump(); }

namespace {
// A client's own text quoted in a message, cut short: an error body echoes a 900 KB member name
// once (in `field`, which must name it exactly), not three times.
// Quoted pointers of up to 256 characters (deep but legitimate nesting) stay whole.
std::string quoted_briefly(const std::string& text, std::size_t keep = 256) {
  if (text.size() <= keep) return text;
  return text.substr(0, keep) + "... (" + std::to_string(text.size()) + " characters)";
}
}  // namespace

void fail(const std::string& field, std::string_view rule, const std::string& what, json extra) {
  ApiError error;
  error.code = ErrorCode::invalid_request;
  error.field = field;
  error.message = (field.empty() ? std::string("request") : quoted_briefly(field)) + ": " + what;
  error.details = extra.is_object() ? std::move(extra) : json::object();
  error.details["rule"] = std::string(rule);
  throw ReadError{std::move(error)};
}

namespace {
[[noreturn]] void fail_type(const json& value, const std::string& pointer, const char* expected) {
  fail(pointer, "type", std::string("must be ") + (expected[0] == 'a' || expected[0] == 'o' || expected[0] == 'i' ? "an " : "a ") +
                            expected + ", got " + type_name(value),
       {{"expected", expected}, {"actual", type_name(value)}});
}
}  // namespace

void require_object(const json& value, const std::string& pointer) {
  if (!value.is_object()) fail_type(value, pointer, "object");
}

void require_members(const json& value, const std::string& pointer, std::initializer_list<std::string_view> allowed) {
  for (const auto& item : value.items()) {
    const std::string& key = item.key();
    if (std::find(allowed.begin(), allowed.end(), key) == allowed.end()) {
      json names = json::array();
      for (const auto name : allowed) names.push_back(std::string(name));
      fail(child(pointer, key), "unknown field", "unknown field \"" + quoted_briefly(key, 64) + "\"",
           {{"allowed", std::move(names)}});
    }
  }
}

const json* find_member(const json& object, std::string_view key) {
  const auto it = object.find(std::string(key));
  return it == object.end() ? nullptr : &*it;
}

const json& required_member(const json& object, const std::string& pointer, std::string_view key) {
  const json* member = find_member(object, key);
  if (member == nullptr) fail(child(pointer, key), "required", "is required");
  return *member;
}

double read_number(const json& value, const std::string& pointer, const Range& range) {
  if (!value.is_number()) fail_type(value, pointer, "number");
  const double x = value.get<double>();
  // nlohmann refuses literals that overflow a double, so this only guards odd callers.
  if (!std::isfinite(x)) fail(pointer, "finite", "must be a finite number");
  if (range.min_exclusive ? !(x > range.min) : !(x >= range.min)) {
    fail(pointer, range.min_exclusive ? "exclusiveMinimum" : "minimum",
         std::string("must be ") + (range.min_exclusive ? "> " : ">= ") + number_text(range.min) + ", got " +
             number_text(x),
         {{"limit", range.min}, {"value", x}});
  }
  if (range.max_exclusive ? !(x < range.max) : !(x <= range.max)) {
    fail(pointer, range.max_exclusive ? "exclusiveMaximum" : "maximum",
         std::string("must be ") + (range.max_exclusive ? "< " : "<= ") + number_text(range.max) + ", got " +
             number_text(x),
         {{"limit", range.max}, {"value", x}});
  }
  return x;
}

int read_integer(const json& value, const std::string& pointer, int min, int max) {
  if (!value.is_number()) fail_type(value, pointer, "integer");
  // Compare in the value's own representation so that 1e30 or 2^64-1 cannot overflow the cast.
  double x = 0.0;
  if (value.is_number_unsigned()) {
    x = static_cast<double>(value.get<std::uint64_t>());
  } else if (value.is_number_integer()) {
    x = static_cast<double>(value.get<std::int64_t>());
  } else {
    x = value.get<double>();
    if (!std::isfinite(x) || x != std::floor(x)) {
      fail(pointer, "type", "must be an integer, got " + number_text(x), {{"expected", "integer"}, {"actual", "number"}});
    }
  }
  if (x < min) {
    fail(pointer, "minimum", "must be >= " + std::to_string(min) + ", got " + number_text(x),
         {{"limit", min}, {"value", value}});
  }
  if (x > max) {
    fail(pointer, "maximum", "must be <= " + std::to_string(max) + ", got " + number_text(x),
         {{"limit", max}, {"value", value}});
  }
  return static_cast<int>(x);
}

bool read_bool(const json& value, const std::string& pointer) {
  if (!value.is_boolean()) fail_type(value, pointer, "boolean");
  return value.get<bool>();
}

std::string read_string(const json& value, const std::string& pointer) {
  if (!value.is_string()) fail_type(value, pointer, "string");
  return value.get<std::string>();
}

std::size_t read_enum(const json& value, const std::string& pointer, const std::vector<std::string>& allowed) {
  const std::string s = read_string(value, pointer);
  const auto it = std::find(allowed.begin(), allowed.end(), s);
  if (it == allowed.end()) {
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "\"" : ", \"") + a + "\"";
    fail(pointer, "enum", "must be one of " + list + ", got \"" + s + "\"", {{"allowed", allowed}});
  }
  return static_cast<std::size_t>(it - allowed.begin());
}

void require_array(const json& value, const std::string& pointer) {
  if (!value.is_array()) fail_type(value, pointer, "array");
}

void require_items(const json& value, const std::string& pointer, std::size_t min_items, std::size_t max_items) {
  require_array(value, pointer);
  const std::size_t size = value.size();
  const std::string expected = min_items == max_items ? "exactly " + std::to_string(min_items)
                               : size < min_items   ? "at least " + std::to_string(min_items)
                                                    : "at most " + std::to_string(max_items);
  if (size < min_items) {
    fail(pointer, "minItems", "must have " + expected + " items, got " + std::to_string(size),
         {{"limit", min_items}, {"actual", size}});
  }
  if (size > max_items) {
    fail(pointer, "maxItems", "must have " + expected + " items, got " + std::to_string(size),
         {{"limit", max_items}, {"actual", size}});
  }
}

std::vector<double> read_numbers(const json& value, const std::string& pointer, std::size_t size, const Range& range) {
  require_items(value, pointer, size, size);
  std::vector<double> out;
  out.reserve(size);
  for (std::size_t i = 0; i < size; ++i) out.push_back(read_number(value[i], child(pointer, i), range));
  return out;
}

}  // namespace armplan::api::detail
