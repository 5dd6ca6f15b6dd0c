#pragma once
// The HTTP front of armplan-server: route -> validate -> dispatch to the worker pool -> answer.
// Usable in-process (tests start it on an ephemeral port) and from main().

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "armplan/api/error.hpp"
#include "armplan/server/config.hpp"
#include "armplan/server/metrics.hpp"
#include "armplan/server/worker_pool.hpp"

namespace httplib {
struct Request;
struct Response;
class ContentReader;
}  // namespace httplib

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
  // Connections being served or refused now (each counted against its client first).
  int open_connections() const;
  const ServerConfig& config() const { return config_; }

 private:
  void install_routes();
  // POST /v1/plan, in its steps (http_server.cpp).
  struct PlanRecord {  // what one plan's log line says, filled as it goes
    std::string request_id, method = "unknown", plan_status;
    Clock::time_point arrival;
    int iterations = 0;
    double queue_ms = 0.0, solve_ms = 0.0;
  };
  struct PlanRefusal {
    api::ApiError error;
    bool close_connection = false;  // the rest of the request is not read
    bool retry_after = false;       // a transient refusal (429, 503)
  };
  void handle_plan(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& read_body);
  std::optional<PlanRefusal> take_plan_body(const httplib::Request& req, const httplib::ContentReader& read_body,
                                            std::string& body) const;
  void dispatch_plan(std::string body, httplib::Response& res, PlanRecord& record);
  PlanRefusal admission_refusal(WorkerPool::Admission admission, const std::string& request_id, double work);
  static PlanRefusal shutting_down_refusal();
  void refuse(httplib::Response& res, const PlanRefusal& refusal, PlanRecord& record);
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

}  // namespace armplan::server
