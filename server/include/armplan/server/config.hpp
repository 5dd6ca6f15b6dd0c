#pragma once
// armplan-server's configuration: every flag also has an environment variable (flags win).

#include <optional>
#include <string>
#include <vector>

namespace armplan::server {

struct ServerConfig {
  std::string host = "127.0.0.1";
  int port = 8080;              // 0: an ephemeral port, logged once bound
  int workers = 0;              // 0: the number of cores
  int queue = 64;               // plans waiting for a worker before 429
  long max_body_bytes = 1 << 20;
  double default_time_limit_ms = 10000;  // for requests that give no solver.time_limit_ms
  double max_time_limit_ms = 60000;      // requests asking more are refused (400)
  double drain_timeout_ms = 30000;       // on SIGTERM: time to finish queued and running plans
  double head_timeout_ms = 10000;        // a request's head, from its first byte (else 408)
  double body_timeout_ms = 30000;        // a request's body, from the end of its head (else 408)
  std::string log_level = "info";        // trace | debug | info | warn | error | off
  std::string log_format = "text";       // text | json (one object per line)
  std::string worker_executable;         // default: armplan-worker beside this executable
};

// Parses argv (without argv[0]) over the environment. Returns an error sentence, or nullopt with
// `config` filled. `help` is set for --help.
std::optional<std::string> parse_config(const std::vector<std::string>& args, ServerConfig& config, bool& help);

std::string usage_text();

}  // namespace armplan::server
