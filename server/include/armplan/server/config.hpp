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
  // The fair queue (worker_pool.hpp): plans whose armplan::plan_work exceeds heavy_work are heavy;
  // they never run on the reserved workers and at most heavy_queue of them wait.
  double heavy_work = 2e6;
  int reserved_workers = -1;    // -1: 1 when workers >= 2, else 0
  int heavy_queue = -1;         // -1: workers - reserved_workers
  // A plan on a reserved worker that has run this long is overdue, and a spare worker process (one
  // per reserved worker) takes the light plans while it runs: small plans can be slow. 0: no spares.
  double spare_after_ms = 250;
  long max_body_bytes = 1 << 20;
  double default_time_limit_ms = 10000;  // for requests that give no solver.time_limit_ms
  double max_time_limit_ms = 60000;      // requests asking more are refused (400)
  // A worker still planning this long past a request's deadline is killed and the request answered
  // 504: time limits hold within this (plus the answer's way back).
  double time_limit_grace_ms = 50;
  // After a plan, a worker above this resident memory gives its planner's structures and free
  // memory back; one still above it is replaced. 0: never.
  int worker_memory_mib = 32;
  // Added to each worker's niceness (0-19). With every core planning, a thread of the server woken
  // by a request or an answer then preempts a planning worker at once instead of waiting for its
  // time slice (docs/performance.md: the edge's p90 at 8 clients on 2 cores, a median of four
  // rounds 3.0 -> 1.35 ms at 2). It also makes the workers yield to the machine's other work, so it
  // is the deployment's choice (the image sets 2), not the binary's: 0 keeps the server's own niceness.
  int worker_nice = 0;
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

// The fair queue's sizes with their defaults resolved (-1: automatic).
int reserved_workers_of(const ServerConfig& config);
int heavy_queue_of(const ServerConfig& config);

}  // namespace armplan::server
