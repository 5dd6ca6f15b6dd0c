#pragma once
// armplan-server's log lines (spdlog, on stderr): text, or one JSON object per line.

#include <string>

#include "armplan/api/service_bodies.hpp"
#include "armplan/server/config.hpp"

namespace armplan::server {

void setup_logging(const std::string& level, const std::string& format);
// One line per plan request.
void log_request(const std::string& request_id, const std::string& method, int http_status,
                 const std::string& plan_status, double queue_ms, double solve_ms, int iterations, double total_ms);
void log_overload(const std::string& request_id, int queue_depth, int busy);
void log_worker_fault(const std::string& what, const std::string& request_id);
// An event with fields, at info or warn level.
void log_event(bool warn, const std::string& event, const api::LogFields& fields);

}  // namespace armplan::server
