// Fuzz target: any bytes as a POST /v1/plan body through api::parse_plan_request. Never a crash, a
// hang or an exception; a refusal is a documented error body that reads back; an accepted request
// written back with serialize_plan_request is accepted again.
#include <cstddef>
#include <cstdint>
#include <string>

#include "armplan/api/api.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace armplan::api;
  const std::string body(reinterpret_cast<const char*>(data), size);
  const Expected<armplan::PlanRequest> parsed = parse_plan_request(body);
  if (!parsed) {
    const std::string text = dump_json(error_body(parsed.error()));
    const nlohmann::json back = nlohmann::json::parse(text, nullptr, false);
    if (back.is_discarded() || !parse_error_body(back)) __builtin_trap();
    return 0;
  }
  const Expected<armplan::PlanRequest> again = parse_plan_request(dump_json(serialize_plan_request(*parsed)));
  if (!again) __builtin_trap();
  return 0;
}
