#include "armplan/server/config.hpp"

#include "armplan/api/limits.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <functional>
#include <limits>
#include <thread>

namespace armplan::server {
namespace {

struct Option {
  const char* flag;
  const char* env;
  const char* help;
  std::function<std::optional<std::string>(const std::string&, ServerConfig&)> set;
};

std::optional<long> to_long(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (errno != 0 || *end != '\0') return std::nullopt;
  return v;
}

std::optional<double> to_double(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(s.c_str(), &end);
  if (errno != 0 || *end != '\0' || !(v == v)) return std::nullopt;
  return v;
}

auto integer(long lo, long hi, long ServerConfig::*field) {
  return [=](const std::string& v, ServerConfig& c) -> std::optional<std::string> {
    const auto n = to_long(v);
    if (!n || *n < lo || *n > hi) return "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    c.*field = *n;
    return std::nullopt;
  };
}

auto integer_int(long lo, long hi, int ServerConfig::*field) {
  return [=](const std::string& v, ServerConfig& c) -> std::optional<std::string> {
    const auto n = to_long(v);
    if (!n || *n < lo || *n > hi) return "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    c.*field = static_cast<int>(*n);
    return std::nullopt;
  };
}

auto milliseconds(double lo, double hi, double ServerConfig::*field) {
  return [=](const std::string& v, ServerConfig& c) -> std::optional<std::string> {
    const auto n = to_double(v);
    if (!n || *n < lo || *n > hi) return "must be a number of milliseconds in [" + std::to_string(static_cast<long>(lo)) + ", " + std::to_string(static_cast<long>(hi)) + "]";
    c.*field = *n;
    return std::nullopt;
  };
}

auto one_of(std::vector<std::string> allowed, std::string ServerConfig::*field) {
  return [=](const std::string& v, ServerConfig& c) -> std::optional<std::string> {
    for (const auto& a : allowed)
      if (a == v) {
        c.*field = v;
        return std::nullopt;
      }
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    return "must be one of " + list;
  };
}

const std::vector<Option>& options() {
  static const std::vector<Option> table = {
      {"--host", "ARMPLAN_HOST", "address to listen on (default 127.0.0.1; 0.0.0.0 in containers)",
       [](const std::string& v, ServerConfig& c) -> std::optional<std::string> {
         if (v.empty()) return "must not be empty";
         c.host = v;
         return std::nullopt;
       }},
      {"--port", "ARMPLAN_PORT", "TCP port (default 8080; 0 = ephemeral, the chosen port is logged)",
       integer_int(0, 65535, &ServerConfig::port)},
      {"--workers", "ARMPLAN_WORKERS", "planning worker processes (default: number of cores)",
       integer_int(1, 256, &ServerConfig::workers)},
      {"--queue", "ARMPLAN_QUEUE", "plans that may wait for a worker before 429 (default 64)",
       integer_int(0, 100000, &ServerConfig::queue)},
      {"--heavy-work", "ARMPLAN_HEAVY_WORK",
       "a plan whose work (variables + clearance rows over the NLPs it may solve) exceeds this is heavy (default 2e6)",
       [](const std::string& v, ServerConfig& c) -> std::optional<std::string> {
         const auto n = to_double(v);
         if (!n || *n < 0.0 || *n > 1e15) return "must be a number in [0, 1e15]";
         c.heavy_work = *n;
         return std::nullopt;
       }},
      {"--reserved-workers", "ARMPLAN_RESERVED_WORKERS",
       "workers that plan only light requests, fewer than --workers (default 1 with 2 or more workers, else 0)",
       integer_int(0, 255, &ServerConfig::reserved_workers)},
      {"--heavy-queue", "ARMPLAN_HEAVY_QUEUE",
       "heavy plans that may wait for a worker before 429 (default: the workers that take heavy plans)",
       integer_int(0, 100000, &ServerConfig::heavy_queue)},
      // The contract's limits bound these (api/limits.hpp): a server may be stricter, never looser.
      {"--max-body-bytes", "ARMPLAN_MAX_BODY_BYTES", "largest request body, bytes (default and at most 1048576)",
       integer(1024, static_cast<long>(api::limits::kMaxBodyBytes), &ServerConfig::max_body_bytes)},
      {"--default-time-limit-ms", "ARMPLAN_DEFAULT_TIME_LIMIT_MS",
       "time limit of requests that set none, queue wait included (default 10000)",
       milliseconds(api::limits::kMinTimeLimitMs, api::limits::kMaxTimeLimitMs, &ServerConfig::default_time_limit_ms)},
      {"--max-time-limit-ms", "ARMPLAN_MAX_TIME_LIMIT_MS", "largest time limit a request may ask (default and at most 60000)",
       milliseconds(api::limits::kMinTimeLimitMs, api::limits::kMaxTimeLimitMs, &ServerConfig::max_time_limit_ms)},
      {"--time-limit-grace-ms", "ARMPLAN_TIME_LIMIT_GRACE_MS",
       "a worker still planning this long past a request's deadline is killed, the request answered 504 (default 50)",
       milliseconds(1, 600000, &ServerConfig::time_limit_grace_ms)},
      {"--worker-memory-mib", "ARMPLAN_WORKER_MEMORY_MIB",
       "after a plan, a worker above this resident memory (MiB) returns memory; one still above is replaced (default 32; 0: never)",
       integer_int(0, 1 << 20, &ServerConfig::worker_memory_mib)},
      {"--drain-timeout-ms", "ARMPLAN_DRAIN_TIMEOUT_MS",
       "on SIGTERM/SIGINT, time to finish queued and running plans (default 30000)",
       milliseconds(0, 3600000, &ServerConfig::drain_timeout_ms)},
      {"--head-timeout-ms", "ARMPLAN_HEAD_TIMEOUT_MS",
       "a request's line and headers must arrive within this long of their first byte, else 408 (default 10000)",
       milliseconds(100, 600000, &ServerConfig::head_timeout_ms)},
      {"--body-timeout-ms", "ARMPLAN_BODY_TIMEOUT_MS",
       "a request's body must arrive within this long of its head, else 408 (default 30000)",
       milliseconds(100, 600000, &ServerConfig::body_timeout_ms)},
      {"--log-level", "ARMPLAN_LOG_LEVEL", "trace | debug | info | warn | error | off (default info)",
       one_of({"trace", "debug", "info", "warn", "error", "off"}, &ServerConfig::log_level)},
      {"--log-format", "ARMPLAN_LOG_FORMAT", "text | json, one object per line (default text)",
       one_of({"text", "json"}, &ServerConfig::log_format)},
      {"--worker-executable", "ARMPLAN_WORKER_EXECUTABLE", "path of armplan-worker (default: beside armplan-server)",
       [](const std::string& v, ServerConfig& c) -> std::optional<std::string> {
         if (v.empty()) return "must not be empty";
         c.worker_executable = v;
         return std::nullopt;
       }},
  };
  return table;
}

}  // namespace

std::string usage_text() {
  std::string s =
      "usage: armplan-server [OPTIONS]\n"
      "Serves POST /v1/plan, GET /v1/presets, /openapi.yaml, /healthz, /readyz and /metrics.\n"
      "Every option can also be set by its environment variable; a flag wins over the variable.\n\n";
  for (const Option& o : options()) {
    std::string left = std::string("  ") + o.flag + " VALUE";
    left.resize(std::max<size_t>(30, left.size() + 2), ' ');
    s += left + o.help + "  [" + o.env + "]\n";
  }
  s += "  --help                      this text\n";
  return s;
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
  for (const Option& o : options()) {
    if (const char* v = std::getenv(o.env)) {
      if (auto why = o.set(v, config)) return std::string(o.env) + " " + *why;
    }
  }
  for (size_t i = 0; i < args.size(); ++i) {
    std::string flag = args[i], value;
    if (flag == "--help" || flag == "-h") {
      help = true;
      return std::nullopt;
    }
    const size_t eq = flag.find('=');
    bool have_value = false;
    if (eq != std::string::npos) {
      value = flag.substr(eq + 1);
      flag = flag.substr(0, eq);
      have_value = true;
    }
    const Option* match = nullptr;
    for (const Option& o : options())
      if (flag == o.flag) match = &o;
    if (!match) return "unknown option " + flag + " (see --help)";
    if (!have_value) {
      if (i + 1 >= args.size()) return flag + " needs a value";
      value = args[++i];
    }
    if (auto why = match->set(value, config)) return flag + " " + *why;
  }
  if (config.workers == 0) config.workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (reserved_workers_of(config) >= config.workers) return "--reserved-workers must be fewer than --workers";
  if (config.default_time_limit_ms > config.max_time_limit_ms)
    return "the default time limit exceeds the maximum time limit";
  return std::nullopt;
}

}  // namespace armplan::server
