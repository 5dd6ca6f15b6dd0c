#include "armplan/api/service_bodies.hpp"

#include <nlohmann/json.hpp>

namespace armplan::api {

std::string health_text() { return nlohmann::json{{"status", "ok"}}.dump(); }

std::string readiness_text(const Readiness& r) {
  return nlohmann::json{{"status", r.ready ? "ready" : "not_ready"},
                        {"workers_alive", r.workers_alive},
                        {"workers", r.workers},
                        {"draining", r.draining}}
      .dump();
}

}  // namespace armplan::api
