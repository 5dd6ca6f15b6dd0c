#pragma once
// The HTTP front of armplan-server: route -> validate -> dispatch to the worker pool -> answer.
// Usable in-process (tests start it on an ephemeral port) and from main().

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "armplan/server/config.hpp"
#include "armplan/server/metrics.hpp"
#include "armplan/server/worker_pool.hpp"

namespace armplan::server {

class HardenedServer;
struct RequestHead;
struct EarlyAnswer;

class PlanServer {
 public:
  explicit PlanServer(ServerConfig config);
  ~PlanServer();
  PlanServer(const PlanServer&) = delete;
  PlanServer& operator=(const PlanServer&) = delete;

  // Starts the workers, binds and serves on a background thread. False with a reason on failure.
  bool start(std::string& error);
  int port() const { return port_; }

  // Graceful shutdown: /readyz and new plans answer 503 from now on; then waits up to the drain
  // timeout for queued and running plans and until no request has arrived for 250 ms (so that
  // connections opened before the signal are answered, not reset), stops listening and stops the
  // workers. Returns whether everything in flight was answered within the timeout.
  bool shutdown();
  bool draining() const { return draining_.load(); }

  WorkerPool& pool() { return *pool_; }
  const ServerConfig& config() const { return config_; }

 private:
  void install_routes();
  // Before a body is read: 404 and 405 (with Allow), so that a body no route takes is never read.
  std::optional<EarlyAnswer> screen_head(const RequestHead& head);

  ServerConfig config_;
  Metrics metrics_;
  std::unique_ptr<WorkerPool> pool_;
  std::unique_ptr<HardenedServer> http_;
  std::thread listener_;
  int port_ = -1;
  std::atomic<bool> draining_{false};
  std::atomic<int> in_flight_{0};
  std::atomic<long long> last_arrival_ns_{0};  // steady clock, ns since its epoch
  std::atomic<bool> stopped_{false};
};

// The text of openapi.yaml, embedded at build time.
const std::string& embedded_openapi_yaml();

}  // namespace armplan::server
