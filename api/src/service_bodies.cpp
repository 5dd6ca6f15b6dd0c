#include "armplan/api/service_bodies.hpp"

#include <nlohmann/json.hpp>

#include "armplan/api/error.hpp"

namespace armplan::api {

std::string health_text() { return nlohmann::json{{"status", "ok"}}.dump(); }

std::string readiness_text(const Readiness& r) {
  return nlohmann::json{{"status", r.ready ? "ready" : "not_ready"},
                        {"workers_alive", r.workers_alive},
                        {"workers", r.workers},
                        {"draining", r.draining}}
      .dump();
}

namespace {

nlohmann::json json_of(const LogValue& value) {
  return std::visit([](const auto& v) { return nlohmann::json(v); }, value.value);
}

}  // namespace

std::string json_log_line(const std::string& event, const std::string& level, double ts, const LogFields& fields) {
  nlohmann::json line = nlohmann::json::object();
  for (const auto& [key, value] : fields) line[key] = json_of(value);
  line["event"] = event;
  line["level"] = level;
  line["ts"] = ts;
  return dump_json(line);
}

std::string text_log_line(const std::string& event, const LogFields& fields) {
  nlohmann::json sorted = nlohmann::json::object();  // keys in order, as in the JSON lines
  for (const auto& [key, value] : fields) sorted[key] = json_of(value);
  std::string line = event;
  for (const auto& [key, value] : sorted.items())
    line += " " + key + "=" + (value.is_string() ? value.get<std::string>() : dump_json(value));
  return line;
}

}  // namespace armplan::api
