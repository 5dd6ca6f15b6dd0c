#pragma once
// A loopback cluster for the scale-out test and benchmark: N armplan-server processes on 127.0.0.2,
// 127.0.0.3, ... (ephemeral ports, read from their JSON "listening" log line) behind nginx on
// 127.0.0.1, configured from the deployed docker/nginx.conf (nginx_config.hpp). Everything it writes
// (configs, logs, nginx's pid file and temp directories) is in one temporary directory. Works as root
// (nginx's workers then run as its default user; the directory is made traversable) and not.
//
// Children are started with fork + exec and PR_SET_PDEATHSIG, so that a test process killed by a
// timeout does not leave servers or nginx behind; the destructor stops whatever still runs.

#include <sys/types.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace armplan::scaleout {

using Clock = std::chrono::steady_clock;

struct ClusterOptions {
  std::string server_path;   // armplan-server (armplan-worker beside it)
  std::string nginx_path;    // empty: find_nginx()
  std::string nginx_conf;    // the deployed config the test config is made from (docker/nginx.conf)
  int replicas = 3;
  int workers = 1;           // per replica
  int queue = 64;            // per replica
  std::vector<std::string> extra_server_args;
  // No replica is started: nginx's upstreams are ports where nothing listens (its own errors).
  bool replicas_down = false;
};

struct Replica {
  std::string host;  // 127.0.0.(2 + index)
  int port = 0;
  pid_t pid = -1;    // -1 once reaped
  int incarnation = 0;
  std::string log_path;  // the current incarnation's stderr (JSON lines)
  std::string address() const { return host + ":" + std::to_string(port); }
};

// nginx: $ARMPLAN_NGINX, else /usr/sbin/nginx, else the first "nginx" on PATH; empty when none.
std::string find_nginx();

// A port that was free on 127.0.0.1 a moment ago (the kernel's choice for port 0); 0 on failure.
int free_loopback_port();

// waitpid with a deadline: the raw wait status, or nullopt when `pid` still runs at the deadline.
std::optional<int> wait_exit(pid_t pid, std::chrono::milliseconds timeout);

// "exit 0", "signal 9 (Killed)", ...
std::string describe_wait_status(int status);

// GET `path` at base_url ("http://host:port"), one attempt: the HTTP status, 0 without an answer.
int get_status(const std::string& base_url, const std::string& path);

class Cluster {
 public:
  explicit Cluster(ClusterOptions options);
  ~Cluster();
  Cluster(const Cluster&) = delete;
  Cluster& operator=(const Cluster&) = delete;

  // Starts the replicas, then nginx, and waits until each replica's /readyz and nginx's answer 200
  // (with replicas_down: only nginx, until it answers at all).
  // Throws std::runtime_error with the logs' tails on failure.
  void start();

  std::string url() const { return "http://127.0.0.1:" + std::to_string(nginx_port_); }
  int nginx_port() const { return nginx_port_; }
  int replica_count() const { return static_cast<int>(replicas_.size()); }
  const Replica& replica(int i) const { return replicas_.at(static_cast<size_t>(i)); }
  const std::string& dir() const { return dir_; }
  const std::string& nginx_config_path() const { return nginx_config_path_; }
  std::string access_log_path() const { return dir_ + "/nginx-access.log"; }
  std::string error_log_path() const { return dir_ + "/nginx-error.log"; }

  // Sends `signal` to replica i's server process.
  void signal_replica(int i, int signal);
  // Reaps replica i: its wait status, or nullopt if it still runs after `timeout`.
  std::optional<int> wait_replica(int i, std::chrono::milliseconds timeout);
  // Starts replica i again on the same host and port (it must have been reaped), waits for its
  // "listening" line. Retries for a few seconds while the port is still taken.
  void restart_replica(int i);
  // GET /readyz on replica i itself (not through nginx) until 200, up to `timeout`.
  bool wait_replica_ready(int i, std::chrono::milliseconds timeout) const;
  // A gauge or counter of replica i's own /metrics ("armplan_queue_depth"), or nullopt.
  std::optional<double> replica_metric(int i, const std::string& name) const;
  // Until replica i has a plan running and at least two waiting (its own gauges), up to `timeout`:
  // the moment to kill it so that the kill cuts requests off. False when that never happened.
  bool wait_replica_busy(int i, std::chrono::milliseconds timeout) const;
  // Requests nginx lost mid-way to a replica (the connection closed or reset before the response),
  // as its error log words them; a refused connect is not counted.
  int nginx_cut_off_count() const;
  // The JSON lines of replica i's current log.
  std::vector<nlohmann::json> replica_log(int i) const;
  // nginx's access log, one JSON object a line (docker/nginx.conf's log_format armplan).
  std::vector<nlohmann::json> access_log() const;

  // SIGTERM to nginx and every replica, wait (then SIGKILL what is left). Idempotent.
  void stop();
  // SIGKILL to every replica and SIGTERM to nginx at once: the watchdog's way to unblock callers.
  void kill_all();

  // The last `bytes` of a file (diagnostics).
  static std::string tail(const std::string& path, std::size_t bytes = 4000);

 private:
  void start_replica(Replica& r, bool fixed_port);
  void start_nginx();

  ClusterOptions options_;
  std::string dir_;
  std::vector<Replica> replicas_;
  pid_t nginx_pid_ = -1;
  int nginx_port_ = 0;
  std::string nginx_config_path_;
};

}  // namespace armplan::scaleout
