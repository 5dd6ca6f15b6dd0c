#include "armplan/server/http_server.hpp"

// Eigen (through api/) before httplib: httplib pulls in <resolv.h>, whose `_res` macro would
// rewrite parameter names inside Eigen's headers.
#include "armplan/api/api.hpp"
#include "armplan/api/presets.hpp"
#include "armplan/api/service_bodies.hpp"
#include "armplan/server/log.hpp"
#include "http_connection.hpp"
#include "web_assets.hpp"

#include <httplib.h>
#include <spdlog/spdlog.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cmath>

#include <nlohmann/json.hpp>
#include <cstdio>
#include <random>

namespace armplan::server {
namespace {

constexpr const char* kJson = "application/json";
constexpr int kRetryAfterSeconds = 1;
// cpp-httplib listens with a backlog of 5 (compiled into Debian's libcpp-httplib) and closes a
// keep-alive connection after 5 requests, so clients reconnect often and together; an accept
// queue of 5 then overflows, and each SYN dropped costs its client a 1 s retransmission timeout
// (the load table's p99 at concurrency 8 and 32). The kernel caps the backlog at
// net.core.somaxconn. The 5 requests per connection stay: cpp-httplib holds a pool thread for a
// connection's whole life, and closing often is what lets connections beyond the pool take turns.
constexpr int kListenBacklog = 1024;
// At shutdown, the listener stays open until no request has arrived for this long: connections a
// client opened before the signal (still in the accept backlog, or being read) are answered -- a
// plan, or a retriable 503 -- instead of being reset when the listening socket closes.
constexpr auto kAcceptQuietPeriod = std::chrono::milliseconds(250);

double ms_between(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
double ms_since(Clock::time_point t0) { return ms_between(t0, Clock::now()); }

// A caller's X-Request-Id is echoed when it is short and printable; otherwise one is made up.
std::string request_id_for(const std::string& given) {
  bool ok = !given.empty() && given.size() <= 128;
  for (char c : given) ok = ok && c > 0x20 && c < 0x7f && c != '"' && c != '\\';
  if (ok) return given;
  static std::mutex mutex;
  static std::mt19937_64 rng(std::random_device{}());
  std::lock_guard<std::mutex> lock(mutex);
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(rng()));
  return buf;
}

std::string request_id_for(const httplib::Request& req) { return request_id_for(req.get_header_value("X-Request-Id")); }

void send_json(httplib::Response& res, int status, const std::string& body) {
  res.status = status;
  res.set_content(body, kJson);
}

void send_error(httplib::Response& res, api::ErrorCode code, const std::string& message, const std::string& request_id,
                const std::string& field = {}, nlohmann::json details = nlohmann::json::object()) {
  send_json(res, api::http_status(code),
            api::service_error_text(api::make_error(code, message, field, std::move(details)), request_id));
}

bool is_json_content_type(const std::string& value) {
  std::string media = value.substr(0, value.find(';'));
  while (!media.empty() && media.back() == ' ') media.pop_back();
  for (char& c : media) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return media == "application/json";
}

// The route a path belongs to, as /metrics labels it: every viewer file is one route, so that
// the labels stay few whatever paths clients ask for.
const char* route_of(const std::string& path) {
  for (const char* known : {"/v1/plan", "/v1/presets", "/openapi.yaml", "/healthz", "/readyz", "/metrics", "/"})
    if (path == known) return known;
  if (path.rfind("/viewer/", 0) == 0) return "/viewer/";
  return "other";
}

// The one table of which method each route serves (HEAD goes with GET, as cpp-httplib routes it).
const char* allowed_methods(const std::string& route) { return route == "/v1/plan" ? "POST" : "GET"; }
bool method_allowed(const std::string& route, const std::string& method) {
  const std::string allowed = allowed_methods(route);
  return method == allowed || (allowed == "GET" && method == "HEAD");
}

// The Server-Timing header (W3C Server Timing) of a plan's answer: where its round trip went, in ms.
// validate: body to admission (parse, checks, size); queue: waiting for a worker; exchange: the
// frames to the worker and back with its work; worker: the worker's part of that (parse, plan,
// serialise); plan: the planner's timing.total_ms; handoff: from the answer's arrival to this thread.
std::string server_timing(double validate_ms, const JobAnswer& a, Clock::time_point now) {
  std::string out;
  auto add = [&](const char* name, double ms) {
    char item[64];
    std::snprintf(item, sizeof item, "%s%s;dur=%.3f", out.empty() ? "" : ", ", name, ms);
    out += item;
  };
  add("validate", validate_ms);
  add("queue", a.queue_ms);
  if (a.reached_worker) {
    add("exchange", a.exchange_ms);
    add("worker", a.worker_ms);
    add("plan", a.total_ms);
  }
  if (a.ready_at != Clock::time_point{}) add("handoff", ms_between(a.ready_at, now));
  return out;
}

EarlyAnswer error_answer(api::ErrorCode code, const std::string& message, const std::string& request_id,
                         nlohmann::json details = nlohmann::json::object()) {
  EarlyAnswer answer;
  answer.status = api::http_status(code);
  if (!request_id.empty()) answer.headers.emplace_back("X-Request-Id", request_id);
  answer.body = api::service_error_text(api::make_error(code, message, {}, std::move(details)), request_id);
  return answer;
}

api::ErrorCode code_of(Refusal why) {
  switch (why) {
    case Refusal::malformed: return api::ErrorCode::invalid_request;
    case Refusal::head_too_large: return api::ErrorCode::headers_too_large;
    case Refusal::body_too_large: return api::ErrorCode::body_too_large;
    case Refusal::version_unsupported: return api::ErrorCode::http_version_not_supported;
    case Refusal::coding_unsupported: return api::ErrorCode::not_implemented;
    case Refusal::timeout: return api::ErrorCode::request_timeout;
    case Refusal::overloaded: return api::ErrorCode::overloaded;
  }
  return api::ErrorCode::internal_error;
}

}  // namespace

PlanServer::PlanServer(ServerConfig config) : config_(std::move(config)) {}

PlanServer::~PlanServer() { shutdown(); }

bool PlanServer::start(std::string& error) {
  PoolConfig pool_config;
  pool_config.worker_executable = config_.worker_executable;
  pool_config.workers = config_.workers;
  pool_config.queue_capacity = config_.queue;
  pool_config.reserved_workers = std::max(0, std::min(reserved_workers_of(config_), config_.workers - 1));
  pool_config.heavy_queue_capacity = heavy_queue_of(config_);
  pool_config.spare_workers = config_.spare_after_ms > 0 ? pool_config.reserved_workers : 0;
  pool_config.spare_after = std::chrono::milliseconds(static_cast<long long>(std::ceil(config_.spare_after_ms)));
  pool_config.worker_memory_limit_bytes = static_cast<long>(config_.worker_memory_mib) << 20;
  pool_config.worker_nice = config_.worker_nice;
  pool_config.kill_grace = std::chrono::milliseconds(static_cast<long long>(config_.time_limit_grace_ms));
  pool_ = std::make_unique<WorkerPool>(pool_config, metrics_);
  // Workers first: they must not inherit the listening socket.
  if (!pool_->start(error)) return false;
  http_ = std::make_unique<HardenedServer>();
  // A thread per open connection (http_connection.hpp): a client that holds its connection holds
  // only its own thread; the bounded plan queue, not a thread pool, refuses excess plans.
  ConnectionLimits limits;
  limits.max_body_bytes = static_cast<size_t>(config_.max_body_bytes);
  limits.head_timeout = std::chrono::milliseconds(static_cast<long long>(config_.head_timeout_ms));
  limits.body_timeout = std::chrono::milliseconds(static_cast<long long>(config_.body_timeout_ms));
  const size_t threads = static_cast<size_t>(limits.max_connections) + 8;
  http_->new_task_queue = [threads] { return new ConnectionThreads(threads); };
  http_->set_connection_handling(
      limits, [this](const RequestHead& head) { return screen_head(head); },
      [this](Refusal why, const std::string& message, const RequestHead* head) {
        const std::string route = head ? route_of(head->path) : "other";
        // Every refusal carries a request id (the caller's when the head parsed and had one), as
        // every answer of POST /v1/plan does: which route it was for may not be known.
        const std::string request_id = request_id_for(head ? head->header("X-Request-Id") : std::string());
        nlohmann::json details = nlohmann::json::object();
        if (why == Refusal::malformed) details["rule"] = "http_framing";
        if (why == Refusal::body_too_large) {
          details["limit_bytes"] = config_.max_body_bytes;
          if (head && !head->chunked) details["actual_bytes"] = head->content_length;
        }
        EarlyAnswer answer = error_answer(code_of(why), message, request_id, std::move(details));
        if (why == Refusal::overloaded) answer.headers.emplace_back("Retry-After", std::to_string(kRetryAfterSeconds));
        metrics_.count_request(route, answer.status);
        return answer;
      });
  http_->set_payload_max_length(static_cast<size_t>(config_.max_body_bytes));
  // Without TCP_NODELAY a response written in pieces waits for the peer's delayed ACK (~40 ms).
  http_->set_tcp_nodelay(true);
  // Only the listening socket goes through these options (accepted sockets do not); its
  // descriptor is what the backlog is raised on once cpp-httplib has called listen().
  int listening_fd = -1;
  http_->set_socket_options([&listening_fd](socket_t fd) {
    httplib::default_socket_options(fd);
    listening_fd = fd;
  });
  install_routes();
  port_ = config_.port == 0 ? http_->bind_to_any_port(config_.host) : (http_->bind_to_port(config_.host, config_.port) ? config_.port : -1);
  http_->set_socket_options(httplib::default_socket_options);  // the lambda's reference dies here
  if (port_ < 0) {
    error = "cannot listen on " + config_.host + ":" + std::to_string(config_.port);
    pool_->stop();
    return false;
  }
  // listen() on a listening socket only changes its backlog (Linux). Should it fail, the server
  // still works, with cpp-httplib's backlog.
  if (listening_fd < 0 || ::listen(listening_fd, kListenBacklog) != 0)
    spdlog::warn("could not raise the listen backlog to {}; it stays at cpp-httplib's 5", kListenBacklog);
  auto listening_ended = std::make_shared<std::atomic<bool>>(false);
  listener_ = std::thread([this, listening_ended] {
    http_->listen_after_bind();
    *listening_ended = true;
  });
  // cpp-httplib's stop() does nothing until its accept loop has begun (is_running): a shutdown
  // right after start() (a SIGTERM at once, a test) would then wait forever for the listener.
  while (!http_->is_running() && !*listening_ended) std::this_thread::sleep_for(std::chrono::microseconds(100));
  return true;
}

// POST /v1/plan: the body, then its validation, then a worker; each step may refuse it. Every
// answer (plan or refusal) is logged once and carries the request's id.
void PlanServer::handle_plan(const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& read_body) {
  PlanRecord record;
  record.arrival = Clock::now();
  record.request_id = request_id_for(req);
  res.set_header("X-Request-Id", record.request_id);
  ++in_flight_;
  struct Leave {
    std::atomic<int>& n;
    ~Leave() { --n; }
  } leave{in_flight_};
  std::string body;
  if (std::optional<PlanRefusal> refusal = take_plan_body(req, read_body, body)) {
    refuse(res, *refusal, record);
  } else {
    dispatch_plan(std::move(body), res, record);
  }
  log_request(record.request_id, record.method, res.status, record.plan_status, record.queue_ms, record.solve_ms,
              record.iterations, ms_since(record.arrival));
}

// The body whole and within the limit, as JSON, while the server takes plans; else why not. The
// connection layer has read the whole body within its limit already (http_connection.hpp): the
// limit is checked again so that the handler does not depend on it.
std::optional<PlanServer::PlanRefusal> PlanServer::take_plan_body(const httplib::Request& req,
                                                                 const httplib::ContentReader& read_body,
                                                                 std::string& body) const {
  const size_t limit = static_cast<size_t>(config_.max_body_bytes);
  size_t received = 0;
  const bool read_whole = read_body([&](const char* data, size_t length) {
    received += length;
    if (received > limit) return false;
    body.append(data, length);
    return true;
  });
  if (draining_.load()) return shutting_down_refusal();
  if (received > limit) {
    return PlanRefusal{api::make_error(api::ErrorCode::body_too_large,
                                       "the body has more than " + std::to_string(config_.max_body_bytes) +
                                           " bytes (the limit)",
                                       {}, {{"limit_bytes", config_.max_body_bytes}, {"actual_bytes", received}}),
                       true, false};  // the rest of the body is never read
  }
  if (!read_whole) {
    return PlanRefusal{api::make_error(api::ErrorCode::invalid_request, "the body could not be read whole"), true, false};
  }
  if (!is_json_content_type(req.get_header_value("Content-Type"))) {
    return PlanRefusal{api::make_error(api::ErrorCode::unsupported_media_type,
                                       "the body must be application/json (Content-Type was \"" +
                                           req.get_header_value("Content-Type") + "\")"),
                       false, false};
  }
  return std::nullopt;
}

PlanServer::PlanRefusal PlanServer::shutting_down_refusal() {
  return {api::make_error(api::ErrorCode::shutting_down, "the server is shutting down; retry on another replica"), false,
          true};
}

// Validated here, before a worker is involved (a bad request costs no queue slot), with the api's
// own parser, so that the document rules (nesting depth, duplicate members) hold as in the worker;
// then admitted to the pool and answered with what the worker said.
void PlanServer::dispatch_plan(std::string body, httplib::Response& res, PlanRecord& record) {
  api::Expected<api::ServiceRequest> parsed = api::parse_service_request(body);
  if (!parsed) {
    refuse(res, {parsed.error(), false, false}, record);
    return;
  }
  record.method = to_string(parsed->plan.method);
  const double limit_ms = parsed->time_limit_ms.value_or(config_.default_time_limit_ms);
  if (limit_ms > config_.max_time_limit_ms) {
    refuse(res,
           {api::make_error(api::ErrorCode::invalid_request,
                            "/solver/time_limit_ms: at most " + std::to_string(static_cast<long>(config_.max_time_limit_ms)) +
                                " ms on this server",
                            "/solver/time_limit_ms",
                            {{"rule", "maximum"}, {"limit", config_.max_time_limit_ms}, {"value", limit_ms}}),
            false, false},
           record);
    return;
  }
  auto job = std::make_shared<PlanJob>();
  job->client_fd = HardenedServer::current_client_fd();
  job->client = HardenedServer::current_client();
  job->body = std::move(body);
  job->request_id = record.request_id;
  job->method = record.method;
  const double work = plan_work(parsed->plan);
  job->heavy = work > config_.heavy_work;
  // The budget runs from the request's arrival; its wait for a worker (queue_ms) from here, once
  // it is validated (validation is the edge's, in Server-Timing's validate).
  job->deadline = record.arrival + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(limit_ms));
  const Clock::time_point validated_at = Clock::now();
  job->admitted_at = validated_at;
  const WorkerPool::Admission admission = pool_->submit(job);
  if (admission != WorkerPool::Admission::accepted) {
    refuse(res, admission_refusal(admission, record.request_id, work), record);
    return;
  }
  const JobAnswer answer = pool_->wait(job);
  if (answer.displaced) {
    // The lane's own 429 (its details, the overload counter and log), and why it came late.
    PlanRefusal refusal = admission_refusal(
        job->heavy ? WorkerPool::Admission::heavy_queue_full : WorkerPool::Admission::queue_full, record.request_id,
        work);
    refusal.error.message += " (this plan waited; its place went to another client's plan, as this client had the "
                             "most plans in the service)";
    refusal.error.details["reason"] = "client_share";
    refusal.error.details["queue_ms"] = answer.queue_ms;
    refuse(res, refusal, record);
    record.queue_ms = answer.queue_ms;
    return;
  }
  if (answer.http_status == kClientClosedStatus) http_->request_close_after_response();
  res.set_header("Server-Timing", server_timing(ms_between(record.arrival, validated_at), answer, Clock::now()));
  if (answer.http_status == 503) res.set_header("Retry-After", std::to_string(kRetryAfterSeconds));
  send_json(res, answer.http_status, answer.body);
  record.queue_ms = answer.queue_ms;
  record.solve_ms = answer.solve_ms;
  record.iterations = answer.iterations;
  record.plan_status = answer.code.empty() ? answer.plan_status : answer.code;
  if (answer.reached_worker) {
    metrics_.observe_plan(record.method, answer.queue_ms / 1000.0, answer.solve_ms / 1000.0, answer.iterations,
                          record.plan_status);
    metrics_.observe_linear_solver(answer.linear_solver, answer.linear_solver_fallbacks);
  }
}

// Why the pool did not take a plan: its lane's queue is full (429), or the server is draining (503).
PlanServer::PlanRefusal PlanServer::admission_refusal(WorkerPool::Admission admission, const std::string& request_id,
                                                      double work) {
  if (admission == WorkerPool::Admission::queue_full || admission == WorkerPool::Admission::heavy_queue_full) {
    metrics_.count_overload();
    log_overload(request_id, pool_->queue_depth(), pool_->busy());
  }
  if (admission == WorkerPool::Admission::queue_full) {
    return {api::make_error(api::ErrorCode::overloaded, "every worker is busy and the queue is full; retry later", {},
                            {{"queue", config_.queue}, {"workers", config_.workers}, {"lane", "light"}}),
            false, true};
  }
  if (admission == WorkerPool::Admission::heavy_queue_full) {
    return {api::make_error(api::ErrorCode::overloaded,
                            "the workers that take heavy plans are busy and their queue is full; retry later, or make "
                            "the plan smaller (fewer steps, starts, obstacles or MPC steps)",
                            {},
                            {{"queue", heavy_queue_of(config_)}, {"workers", config_.workers - reserved_workers_of(config_)},
                             {"lane", "heavy"}, {"work", work}, {"heavy_work", config_.heavy_work}}),
            false, true};
  }
  return shutting_down_refusal();
}

void PlanServer::refuse(httplib::Response& res, const PlanRefusal& refusal, PlanRecord& record) {
  if (refusal.retry_after) res.set_header("Retry-After", std::to_string(kRetryAfterSeconds));
  if (refusal.close_connection) res.set_header("Connection", "close");
  send_json(res, api::http_status(refusal.error.code), api::service_error_text(refusal.error, record.request_id));
  record.plan_status = std::string(api::to_string(refusal.error.code));
}

void PlanServer::install_routes() {
  httplib::Server& s = *http_;

  s.set_pre_routing_handler([this](const httplib::Request&, httplib::Response&) {
    last_arrival_ns_ = Clock::now().time_since_epoch().count();
    return httplib::Server::HandlerResponse::Unhandled;
  });

  s.Post("/v1/plan", [this](const httplib::Request& req, httplib::Response& res, const httplib::ContentReader& read_body) {
    handle_plan(req, res, read_body);
  });

  s.Get("/v1/presets", [](const httplib::Request&, httplib::Response& res) {
    send_json(res, 200, api::dump_json(api::presets_json()));
  });
  s.Get("/openapi.yaml", [](const httplib::Request&, httplib::Response& res) {
    res.status = 200;
    const WebAsset* contract = find_web_asset("/openapi.yaml");
    res.set_content(contract->body.data(), contract->body.size(), std::string(contract->content_type).c_str());
  });
  s.Get("/healthz", [](const httplib::Request&, httplib::Response& res) { send_json(res, 200, api::health_text()); });
  // The browser viewer: the page at / and its files under /viewer/, all compiled in.
  auto serve_viewer_file = [](const httplib::Request& req, httplib::Response& res) {
    const WebAsset* asset = find_web_asset(req.path);
    if (!asset) {
      send_error(res, api::ErrorCode::not_found, "no such viewer file: " + req.path, {});
      return;
    }
    res.status = 200;
    res.set_content(asset->body.data(), asset->body.size(), std::string(asset->content_type).c_str());
    // Revalidated on every load, so that a page never outlives the server it was built with.
    res.set_header("Cache-Control", "no-cache");
    res.set_header("X-Content-Type-Options", "nosniff");
    res.set_header("Content-Security-Policy",
                   "default-src 'self'; img-src 'self' data: blob:; style-src 'self' 'unsafe-inline'; frame-ancestors 'none'");
  };
  s.Get("/", serve_viewer_file);
  s.Get("/viewer/.*", serve_viewer_file);
  s.Get("/readyz", [this](const httplib::Request&, httplib::Response& res) {
    const int alive = pool_->alive();
    const bool ready = !draining_.load() && alive > 0;
    send_json(res, ready ? 200 : 503, api::readiness_text({ready, alive, pool_->configured(), draining_.load()}));
  });
  s.Get("/metrics", [this](const httplib::Request&, httplib::Response& res) {
    Gauges g;
    g.queue_depth = pool_->queue_depth();
    g.workers_busy = pool_->busy();
    g.workers_alive = pool_->alive();
    g.workers_configured = pool_->configured();
    g.draining = draining_.load();
    res.status = 200;
    res.set_content(metrics_.render(g), "text/plain; version=0.0.4; charset=utf-8");
  });

  // Everything else: a known path with the wrong method is 405 (with Allow), the rest 404.
  auto fallback = [](const httplib::Request& req, httplib::Response& res) {
    const std::string route = route_of(req.path);
    if (route == "other") {
      send_error(res, api::ErrorCode::not_found, "no such endpoint: " + req.path, {});
      return;
    }
    const char* allow = allowed_methods(route);
    res.set_header("Allow", allow);
    send_error(res, api::ErrorCode::method_not_allowed, req.method + " is not allowed on " + req.path + " (allowed: " + allow + ")", {});
  };
  s.Get(".*", fallback);
  s.Post(".*", fallback);
  s.Put(".*", fallback);
  s.Patch(".*", fallback);
  s.Delete(".*", fallback);
  s.Options(".*", fallback);

  s.set_exception_handler([](const httplib::Request&, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "unknown exception";
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    spdlog::error("unhandled exception in a request handler: {}", what);
    send_error(res, api::ErrorCode::internal_error, "internal error", {});
  });
  // httplib's own refusals (a malformed request line, a chunked body over the limit, ...) come
  // with no body: give every one a JSON error.
  s.set_error_handler(httplib::Server::HandlerWithResponse([](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    api::ErrorCode code = api::ErrorCode::invalid_request;
    if (res.status == 413) code = api::ErrorCode::body_too_large;
    else if (res.status == 404) code = api::ErrorCode::not_found;
    else if (res.status == 405) code = api::ErrorCode::method_not_allowed;
    else if (res.status >= 500) code = api::ErrorCode::internal_error;
    const int status = res.status;
    const std::string request_id = request_id_for(req);
    res.set_header("X-Request-Id", request_id);
    send_error(res, code, "the request was refused (HTTP " + std::to_string(status) + ")", request_id);
    res.status = status;
    return httplib::Server::HandlerResponse::Handled;
  }));
  // Counted just before the response is written (not in the logger, which runs after it), so that
  // a client that has its answer already sees it counted in /metrics.
  s.set_post_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    metrics_.count_request(route_of(req.path), res.status);
    if (res.get_header_value("Connection") == "close") HardenedServer::request_close_after_response();
  });
}

std::optional<EarlyAnswer> PlanServer::screen_head(const RequestHead& head) {
  const std::string route = route_of(head.path);
  std::optional<EarlyAnswer> answer;
  if (route == "other") {
    answer = error_answer(api::ErrorCode::not_found, "no such endpoint: " + head.path, {});
  } else if (!method_allowed(route, head.method)) {
    const char* allow = allowed_methods(route);
    answer = error_answer(api::ErrorCode::method_not_allowed,
                          head.method + " is not allowed on " + head.path + " (allowed: " + allow + ")", {});
    answer->headers.emplace_back("Allow", allow);
  }
  if (answer) metrics_.count_request(route, answer->status);
  return answer;
}

bool PlanServer::shutdown() {
  if (stopped_.exchange(true)) return true;
  bool drained = true;
  if (pool_ && http_) {
    draining_ = true;
    http_->begin_closing();
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double, std::milli>(config_.drain_timeout_ms));
    drained = pool_->wait_idle(deadline);
    // Handlers that got their answer are still writing it, and late arrivals get their 503: give
    // them until the deadline.
    auto quiet = [&] {
      const Clock::time_point last{Clock::duration{static_cast<Clock::rep>(last_arrival_ns_.load())}};
      return in_flight_.load() == 0 && Clock::now() - last >= kAcceptQuietPeriod;
    };
    while (!quiet() && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    drained = drained && in_flight_.load() == 0 && pool_->queue_depth() == 0;
    // Plans still running at the deadline are stopped and answered 503, so that the process ends
    // within the drain timeout (a 6 s plan held a 1 s drain for 5.6 s).
    if (!drained) {
      const int stopped = pool_->abort_running();
      if (stopped > 0) spdlog::warn("drain timeout: {} running plan(s) stopped and answered 503", stopped);
    }
  }
  if (http_) {
    http_->stop_connections();
    http_->stop();
  }
  if (listener_.joinable()) listener_.join();
  if (pool_) pool_->stop();
  return drained;
}

int PlanServer::open_connections() const { return http_ ? http_->open_connections() : 0; }

}  // namespace armplan::server
