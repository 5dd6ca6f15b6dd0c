// armplan-server: the HTTP/JSON planning service.
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "armplan/server/config.hpp"
#include "armplan/server/http_server.hpp"
#include "armplan/server/log.hpp"
#include "armplan/solver/planner.hpp"

#include <spdlog/spdlog.h>

namespace {

std::string beside_this_executable(const std::string& name) {
  char path[4096];
  const ssize_t n = ::readlink("/proc/self/exe", path, sizeof path - 1);
  if (n <= 0) return name;
  std::string self(path, static_cast<size_t>(n));
  return self.substr(0, self.rfind('/') + 1) + name;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace armplan::server;
  ServerConfig config;
  bool help = false;
  if (auto why = parse_config(std::vector<std::string>(argv + 1, argv + argc), config, help)) {
    std::cerr << "armplan-server: " << *why << "\n" << usage_text();
    return 2;
  }
  if (help) {
    std::cout << usage_text();
    return 0;
  }
  if (config.worker_executable.empty()) config.worker_executable = beside_this_executable("armplan-worker");
  setup_logging(config.log_level, config.log_format);
  // Up to 1024 connections are served, a descriptor each beside the workers' channels and the
  // files of a plan; the soft limit is often 1024 (systemd, a login shell, some container
  // runtimes), under which accept() would fail before the connection limit answers 429. Raised
  // to the hard limit (at most 65536); below what is needed, said at start.
  if (rlimit files{}; ::getrlimit(RLIMIT_NOFILE, &files) == 0) {
    const rlim_t wanted = std::min<rlim_t>(files.rlim_max, 65536);
    if (files.rlim_cur < wanted) {
      files.rlim_cur = wanted;
      (void)::setrlimit(RLIMIT_NOFILE, &files);
    }
    if (::getrlimit(RLIMIT_NOFILE, &files) == 0 && files.rlim_cur < 1024 + 64)
      spdlog::warn("the open-files limit is {}: fewer connections than 1024 can be served", static_cast<long long>(files.rlim_cur));
  }

  // Signals are taken synchronously by this thread; every other thread inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  ::signal(SIGPIPE, SIG_IGN);

  PlanServer server(config);
  std::string error;
  if (!server.start(error)) {
    log_event(true, "start_failed", {{"error", error}});
    return 1;
  }
  // The listening line is printed whatever the log level: with --port 0 it is how callers learn the port.
  spdlog::level::level_enum configured_level = spdlog::get_level();
  if (configured_level > spdlog::level::info) spdlog::set_level(spdlog::level::info);
  const std::string& ldl_unavailable = armplan::armplan_ldl_unavailable_reason();
  log_event(false, "listening",
            {{"host", config.host},
             {"port", server.port()},
             {"workers", config.workers},
             {"queue", config.queue},
             {"reserved_workers", reserved_workers_of(config)},
             {"heavy_queue", heavy_queue_of(config)},
             {"spare_after_ms", config.spare_after_ms},
             {"heavy_work", config.heavy_work},
             {"time_limit_grace_ms", config.time_limit_grace_ms},
             {"worker_memory_mib", config.worker_memory_mib},
             {"max_body_bytes", config.max_body_bytes},
             {"default_time_limit_ms", config.default_time_limit_ms},
             {"max_time_limit_ms", config.max_time_limit_ms},
             {"drain_timeout_ms", config.drain_timeout_ms},
             {"worker_executable", config.worker_executable},
             // Workers find libhsl.so the way this executable does (same directory, same rpath).
             {"linear_solver", ldl_unavailable.empty() ? std::string("armplan_ldl") : "mumps (" + ldl_unavailable + ")"}});
  spdlog::set_level(configured_level);
  int received = 0;
  sigwait(&signals, &received);
  log_event(false, "draining", {{"signal", received == SIGTERM ? "SIGTERM" : "SIGINT"}});
  const bool drained = server.shutdown();
  log_event(!drained, "stopped", {{"drained", drained}});
  return 0;
}
