#include "armplan/server/log.hpp"

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <atomic>
#include "armplan/api/service_bodies.hpp"

namespace armplan::server {
namespace {

std::atomic<bool> g_json{false};

void emit(spdlog::level::level_enum level, const std::string& event, const api::LogFields& fields) {
  if (!spdlog::should_log(level)) return;
  if (g_json.load()) {
    const double ts = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    spdlog::log(level, "{}", api::json_log_line(event, spdlog::level::to_string_view(level).data(), ts, fields));
  } else {
    spdlog::log(level, "{}", api::text_log_line(event, fields));
  }
}

}  // namespace

void setup_logging(const std::string& level, const std::string& format) {
  // Idempotent: tests start several servers in one process.
  auto logger = spdlog::get("armplan");
  if (!logger) logger = spdlog::stderr_logger_mt("armplan");
  spdlog::set_default_logger(logger);
  g_json = format == "json";
  spdlog::set_pattern(g_json ? "%v" : "[%Y-%m-%d %H:%M:%S.%e] [%l] %v");
  spdlog::set_level(spdlog::level::from_str(level));
  spdlog::flush_on(spdlog::level::info);
}

void log_request(const std::string& request_id, const std::string& method, int http_status,
                 const std::string& plan_status, double queue_ms, double solve_ms, int iterations, double total_ms) {
  emit(spdlog::level::info, "plan",
       {{"request_id", request_id},
        {"method", method},
        {"http_status", http_status},
        {"status", plan_status},
        {"queue_ms", queue_ms},
        {"solve_ms", solve_ms},
        {"iterations", iterations},
        {"total_ms", total_ms}});
}

void log_overload(const std::string& request_id, int queue_depth, int busy) {
  emit(spdlog::level::warn, "overloaded",
       {{"request_id", request_id}, {"queue_depth", queue_depth}, {"workers_busy", busy}});
}

void log_worker_fault(const std::string& what, const std::string& request_id) {
  emit(spdlog::level::warn, "worker_fault", {{"request_id", request_id}, {"what", what}});
}

void log_event(bool warn, const std::string& event, const api::LogFields& fields) {
  emit(warn ? spdlog::level::warn : spdlog::level::info, event, fields);
}

}  // namespace armplan::server
