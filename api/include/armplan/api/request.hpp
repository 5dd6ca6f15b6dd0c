#pragma once
// POST /v1/plan request body -> armplan::PlanRequest. Shape, types, sizes and bounds are checked
// here (see limits.hpp); the problem's own preconditions by armplan::check_request(). The first
// problem found is reported, in the order of the schema (openapi.yaml).

#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include "armplan/api/error.hpp"
#include "armplan/solver/planner.hpp"

namespace armplan::api {

// Never throws. Errors: invalid_json (field "", details.byte), invalid_request (field, details.rule),
// start_out_of_limits, start_in_collision, target_in_collision, body_too_large.
Expected<PlanRequest> parse_plan_request(std::string_view body) noexcept;

// The same without the refusals check_request() makes (start_out_of_limits, start_in_collision,
// target_in_collision): for a caller that hands the request to Planner::plan at once, which makes
// them itself (plan_json), so that they are not computed twice.
Expected<PlanRequest> parse_plan_request_to_plan(std::string_view body) noexcept;

// A service's reading of a request: the plan request, and the time limit the body itself set (the
// service applies its own default, and its own maximum, otherwise). One parse of the body.
struct ServiceRequest {
  PlanRequest plan;
  std::optional<double> time_limit_ms;  // solver.time_limit_ms when the body gives it
};
Expected<ServiceRequest> parse_service_request(std::string_view body) noexcept;

// The same on an already parsed document (no invalid_json / body_too_large then).
Expected<PlanRequest> plan_request_from_json(const nlohmann::json& body) noexcept;

// The inverse of parse_plan_request, so that a C++ caller never writes a request body by hand. Every
// member is written, defaults included (collision.substeps only when set: absent is automatic). The
// arm is written as its preset (with link_lengths for puma560, and every limit) when arm.name names a
// preset and the chain is that preset's (link lengths may differ), with collision_spheres only when
// they are not the preset's own for those link lengths; otherwise as a chain (preset "custom") with its
// collision_spheres (an empty list too). Obstacles are written with their "type". Numbers are written exactly, so
// parse_plan_request(dump(serialize_plan_request(r))) gives r back member for member, for every r the
// parser could have produced; the parser's own normalisations apply to other requests (an empty
// weights.R is written as n ones, the parser's spelling of "all 1"; a chain arm is named "custom").
// Never throws for a request whose vectors have their documented sizes.
nlohmann::json serialize_plan_request(const PlanRequest& request);

}  // namespace armplan::api
