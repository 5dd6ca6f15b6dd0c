#pragma once
// The bodies of armplan-server's operational endpoints (openapi.yaml: Health, Readiness).

#include <string>

namespace armplan::api {

std::string health_text();  // {"status": "ok"}

struct Readiness {
  bool ready = false;
  int workers_alive = 0;
  int workers = 0;
  bool draining = false;
};
std::string readiness_text(const Readiness& readiness);

}  // namespace armplan::api
