#pragma once
// The bodies of armplan-server's operational endpoints (openapi.yaml: Health, Readiness), and its
// log lines.

#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace armplan::api {

std::string health_text();  // {"status": "ok"}

struct Readiness {
  bool ready = false;
  int workers_alive = 0;
  int workers = 0;
  bool draining = false;
};
std::string readiness_text(const Readiness& readiness);

// armplan-server's log lines (docs/reliability.md; callers read the "listening" line for the port).
// A field's value: text, an integer, a number or a flag (a string literal is text, not a flag).
struct LogValue {
  std::variant<std::string, long long, double, bool> value;
  LogValue(std::string v) : value(std::move(v)) {}
  LogValue(const char* v) : value(std::string(v)) {}
  LogValue(int v) : value(static_cast<long long>(v)) {}
  LogValue(long v) : value(static_cast<long long>(v)) {}
  LogValue(long long v) : value(v) {}
  LogValue(double v) : value(v) {}
  LogValue(bool v) : value(v) {}
};
using LogFields = std::vector<std::pair<std::string, LogValue>>;
// One JSON object on one line: the fields with event, level and ts (seconds since the Unix epoch).
std::string json_log_line(const std::string& event, const std::string& level, double ts, const LogFields& fields);
// The event, then key=value for each field (strings as they are, other values as in JSON).
std::string text_log_line(const std::string& event, const LogFields& fields);

}  // namespace armplan::api
