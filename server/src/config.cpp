#include "armplan/server/config.hpp"

#include "armplan/api/limits.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <thread>

namespace armplan::server {
namespace {

// The options, in one table: flag, variable, help and bound here, the default the member's own
// (ServerConfig), which the help shows. The contract's limits (api/limits.hpp) bound the body and
// time-limit options: a server may be stricter, never looser.
void add_options(CLI::App& app, ServerConfig& c) {
  const CLI::Validator non_empty(
      [](std::string& v) { return v.empty() ? std::string("must not be empty") : std::string(); }, "", "non-empty");
  auto option = [&](const char* flag, auto& member, const char* env, const char* help) {
    return app.add_option(flag, member, help)->envname(env)->capture_default_str();
  };
  option("--host", c.host, "ARMPLAN_HOST", "address to listen on (0.0.0.0 in containers)")->check(non_empty);
  option("--port", c.port, "ARMPLAN_PORT", "TCP port; 0: an ephemeral one, logged once bound")->check(CLI::Range(0, 65535));
  option("--workers", c.workers, "ARMPLAN_WORKERS", "planning worker processes")
      ->check(CLI::Range(1, 256))
      ->default_str("cores");
  option("--queue", c.queue, "ARMPLAN_QUEUE", "plans that may wait for a worker before 429")->check(CLI::Range(0, 100000));
  option("--heavy-work", c.heavy_work, "ARMPLAN_HEAVY_WORK",
         "a plan whose work (variables + clearance rows over the NLPs it may solve) exceeds this is heavy")
      ->check(CLI::Range(0.0, 1e15));
  option("--reserved-workers", c.reserved_workers, "ARMPLAN_RESERVED_WORKERS",
         "workers that plan only light requests, fewer than --workers")
      ->check(CLI::Range(0, 255))
      ->default_str("1 (0 with one worker)");
  option("--spare-after-ms", c.spare_after_ms, "ARMPLAN_SPARE_AFTER_MS",
         "a plan on a reserved worker running this long lets a spare worker take the light plans (0: no spares)")
      ->check(CLI::Range(0.0, 600000.0));
  option("--heavy-queue", c.heavy_queue, "ARMPLAN_HEAVY_QUEUE", "heavy plans that may wait for a worker before 429")
      ->check(CLI::Range(0, 100000))
      ->default_str("workers - reserved");
  option("--max-body-bytes", c.max_body_bytes, "ARMPLAN_MAX_BODY_BYTES", "largest request body, bytes")
      ->check(CLI::Range(1024L, static_cast<long>(api::limits::kMaxBodyBytes)));
  option("--default-time-limit-ms", c.default_time_limit_ms, "ARMPLAN_DEFAULT_TIME_LIMIT_MS",
         "time limit of requests that set none, queue wait included")
      ->check(CLI::Range(api::limits::kMinTimeLimitMs, api::limits::kMaxTimeLimitMs));
  option("--max-time-limit-ms", c.max_time_limit_ms, "ARMPLAN_MAX_TIME_LIMIT_MS", "largest time limit a request may ask")
      ->check(CLI::Range(api::limits::kMinTimeLimitMs, api::limits::kMaxTimeLimitMs));
  option("--time-limit-grace-ms", c.time_limit_grace_ms, "ARMPLAN_TIME_LIMIT_GRACE_MS",
         "a worker still planning this long past a request's deadline is killed, the request answered 504")
      ->check(CLI::Range(1.0, 600000.0));
  option("--worker-memory-mib", c.worker_memory_mib, "ARMPLAN_WORKER_MEMORY_MIB",
         "after a plan, a worker above this resident memory returns memory; one still above is replaced (0: never)")
      ->check(CLI::Range(0, 1 << 20));
  option("--worker-nice", c.worker_nice, "ARMPLAN_WORKER_NICE",
         "added to each worker's niceness: the server's threads then preempt planning at once (0: the server's own)")
      ->check(CLI::Range(0, 19));
  option("--drain-timeout-ms", c.drain_timeout_ms, "ARMPLAN_DRAIN_TIMEOUT_MS",
         "on SIGTERM/SIGINT, time to finish queued and running plans")
      ->check(CLI::Range(0.0, 3600000.0));
  option("--head-timeout-ms", c.head_timeout_ms, "ARMPLAN_HEAD_TIMEOUT_MS",
         "a request's line and headers must arrive within this of their first byte, else 408")
      ->check(CLI::Range(100.0, 600000.0));
  option("--body-timeout-ms", c.body_timeout_ms, "ARMPLAN_BODY_TIMEOUT_MS",
         "a request's body must arrive within this of its head, else 408")
      ->check(CLI::Range(100.0, 600000.0));
  option("--log-level", c.log_level, "ARMPLAN_LOG_LEVEL", "log level")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));
  option("--log-format", c.log_format, "ARMPLAN_LOG_FORMAT", "text, or json: one object per line")
      ->check(CLI::IsMember({"text", "json"}));
  option("--worker-executable", c.worker_executable, "ARMPLAN_WORKER_EXECUTABLE", "path of armplan-worker")
      ->check(non_empty)
      ->default_str("beside the server");
}

std::unique_ptr<CLI::App> make_app(ServerConfig& config) {
  auto app = std::make_unique<CLI::App>(
      "Serves POST /v1/plan, GET /v1/presets, the viewer at /, /openapi.yaml, /healthz, /readyz and /metrics.\n"
      "Every option can also be set by its environment variable (Env); a flag wins over the variable.",
      "armplan-server");
  add_options(*app, config);
  app->get_formatter()->column_width(34);
  return app;
}

}  // namespace

std::string usage_text() {
  ServerConfig defaults;
  return make_app(defaults)->help();
}

int reserved_workers_of(const ServerConfig& config) {
  if (config.reserved_workers >= 0) return config.reserved_workers;
  return config.workers >= 2 ? 1 : 0;
}

int heavy_queue_of(const ServerConfig& config) {
  return config.heavy_queue >= 0 ? config.heavy_queue : config.workers - reserved_workers_of(config);
}

std::optional<std::string> parse_config(const std::vector<std::string>& args, ServerConfig& config, bool& help) {
  help = false;
  const auto app = make_app(config);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    app->parse(reversed);
  } catch (const CLI::CallForHelp&) {
    help = true;
    return std::nullopt;
  } catch (const CLI::ParseError& e) {
    return std::string(e.what());
  }
  if (config.workers == 0) config.workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (reserved_workers_of(config) >= config.workers) return "--reserved-workers must be fewer than --workers";
  if (config.default_time_limit_ms > config.max_time_limit_ms)
    return "the default time limit exceeds the maximum time limit";
  return std::nullopt;
}

}  // namespace armplan::server
