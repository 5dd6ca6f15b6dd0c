// The server in-process on an ephemeral port, spoken to over real HTTP.
#include <gtest/gtest.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <map>
#include <future>
#include <sstream>
#include <thread>

#include "armplan/api/api.hpp"
#include "armplan/server/http_server.hpp"
#include "armplan/server/log.hpp"
#include "common/independent_checker.hpp"
#include "common/plan_checks.hpp"

#include <httplib.h>

namespace armplan::server {
namespace {

using nlohmann::json;

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Under the sanitizers every solve is ~30x slower: time budgets of tests that must plan scale up.
double slowdown() { return std::getenv("ARMPLAN_TEST_SANITIZED") ? 30.0 : 1.0; }

std::chrono::steady_clock::time_point seconds_from_now(double seconds) {
  return std::chrono::steady_clock::now() +
         std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(seconds));
}

json example(const std::string& name) {
  json j = json::parse(read_file(std::string(ARMPLAN_SOURCE_DIR) + "/examples/" + name));
  if (slowdown() > 1) j["solver"]["time_limit_ms"] = 60000;
  return j;
}

// A direct problem far too long to finish in a few milliseconds (K = 1000).
json long_direct(double time_limit_ms) {
  json j = example("seed-direct.json");
  j["direct"]["terminal_time"] = 199.8;
  j["solver"]["time_limit_ms"] = time_limit_ms;
  j["solver"]["starting_strategy"] = "zero_controls";
  return j;
}

// An MPC rollout that only a time limit ends (at most the contract's 60 s, however slow the build).
json endless_mpc(double time_limit_ms) {
  json j = example("seed-mpc.json");
  j["mpc"]["stop_distance"] = 1e-12;
  j["mpc"]["max_steps"] = 10000;
  // Every step must stay expensive once the arm is at rest (a warm step there is one Ipopt
  // iteration): 60 stages and 60 more spheres, ~2 ms a step in a release build, so 10000 steps
  // take ~20 s. Without the spheres they took 5.8 s, inside some tests' limits. The spheres lie
  // behind the arm, out of its way but within its reach (the planner drops the constraints of
  // obstacles no motion can come near), and the plan keeps the seed's formulation, the end effector
  // at the steps (the default, every collision sphere at sub-steps, would need 60 x 14 x 14 x 62
  // clearance rows, beyond the contract's bound).
  j["mpc"]["horizon"] = 60;
  for (int i = 0; i < 60; ++i)
    j["obstacles"].push_back({{"center", {-0.6 - 0.03 * (i % 10), -0.15 + 0.06 * (i / 10), 0.2}}, {"radius", 0.01}});
  j["collision"] = {{"model", "end_effector"}, {"continuous", false}};
  j["solver"]["starting_strategy"] = "zero_controls";
  j["solver"]["time_limit_ms"] = std::min(time_limit_ms, 60000.0);
  return j;
}

ServerConfig test_config(int workers, int queue) {
  ServerConfig c;
  c.host = "127.0.0.1";
  c.port = 0;
  c.workers = workers;
  c.queue = queue;
  c.worker_executable = ARMPLAN_WORKER_PATH;
  c.log_level = "off";
  c.drain_timeout_ms = 60000;
  // The sanitizers' shadow memory keeps every worker above any release threshold (each plan would
  // recycle its worker): release builds only.
  if (slowdown() > 1) c.worker_memory_mib = 0;
  return c;
}

class Running {
 public:
  explicit Running(ServerConfig c) : server(c) {
    setup_logging(c.log_level, c.log_format);
    std::string error;
    started = server.start(error);
    EXPECT_TRUE(started) << error;
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", server.port());
    c.set_read_timeout(300, 0);
    c.set_connection_timeout(5, 0);
    return c;
  }
  httplib::Result post(const json& body, const httplib::Headers& headers = {}) const {
    return client().Post("/v1/plan", headers, body.dump(), "application/json");
  }
  PlanServer server;
  bool started = false;
};

// Sends the request n times at once; the answers in the order sent.
std::vector<httplib::Result> post_at_once(const Running& s, const json& request, int n) {
  std::vector<std::future<httplib::Result>> pending;
  for (int i = 0; i < n; ++i) pending.push_back(std::async(std::launch::async, [&] { return s.post(request); }));
  std::vector<httplib::Result> answers;
  for (auto& f : pending) answers.push_back(f.get());
  return answers;
}

// Waits until n workers are planning: a fixed sleep is not enough under the sanitizers, where the
// listener may not have handed a request to a worker yet (then a later request could overtake it).
bool wait_until_busy(Running& s, int n) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (s.server.pool().busy() != n && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return s.server.pool().busy() == n;
}

// A plan POSTed on a socket bound to `source` (another loopback address is another client to the
// server): the status and the body (0 and "" when no answer came).
struct RawAnswer {
  int status = 0;
  std::string head, body;
};
RawAnswer post_from(const std::string& source, int port, const std::string& body) {
  RawAnswer out;
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in local{};
  local.sin_family = AF_INET;
  ::inet_pton(AF_INET, source.c_str(), &local.sin_addr);
  sockaddr_in server{};
  server.sin_family = AF_INET;
  server.sin_port = htons(static_cast<uint16_t>(port));
  ::inet_pton(AF_INET, "127.0.0.1", &server.sin_addr);
  const timeval wait{300, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof wait);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&local), sizeof local) != 0 ||
      ::connect(fd, reinterpret_cast<sockaddr*>(&server), sizeof server) != 0) {
    ::close(fd);
    return out;
  }
  const std::string request = "POST /v1/plan HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
                              "Connection: close\r\nContent-Length: " +
                              std::to_string(body.size()) + "\r\n\r\n" + body;
  for (size_t sent = 0; sent < request.size();) {
    const ssize_t n = ::send(fd, request.data() + sent, request.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) break;
    sent += static_cast<size_t>(n);
  }
  std::string answer;
  char buffer[65536];
  for (ssize_t n; (n = ::recv(fd, buffer, sizeof buffer, 0)) > 0;) answer.append(buffer, static_cast<size_t>(n));
  ::close(fd);
  const size_t head_end = answer.find("\r\n\r\n");
  if (answer.rfind("HTTP/1.1 ", 0) != 0 || head_end == std::string::npos) return out;
  out.status = std::atoi(answer.c_str() + 9);
  out.head = answer.substr(0, head_end);
  out.body = answer.substr(head_end + 4);
  return out;
}

// Starts n copies of `slow`, each once the ones before are planning (the k-th waits for k busy
// workers). `s` and `slow` must outlive the answers.
void start_slow_plans(Running& s, const json& slow, int n, std::vector<std::future<httplib::Result>>& slows) {
  for (int i = 0; i < n; ++i) {
    slows.push_back(std::async(std::launch::async, [&s, &slow] { return s.post(slow); }));
    ASSERT_TRUE(wait_until_busy(s, i + 1)) << "slow plan " << i << " is not running";
  }
}

// Each of these plans was answered 504: its time limit ended it.
void expect_each_timed_out(std::vector<std::future<httplib::Result>>& answers) {
  for (auto& f : answers) {
    const httplib::Result h = f.get();
    ASSERT_TRUE(h);
    EXPECT_EQ(h->status, 504) << h->body.substr(0, 200);
  }
}

// Waits until n plans are queued (at most 60 s).
bool wait_for_queue_depth(Running& s, int n) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (s.server.pool().queue_depth() != n && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return s.server.pool().queue_depth() == n;
}

json body_of(const httplib::Result& r) {
  EXPECT_TRUE(r) << "no response";
  if (!r) return json::object();
  const json j = json::parse(r->body, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << "not JSON: " << r->body.substr(0, 200);
  return j;
}

void expect_error(const httplib::Result& r, int status, const std::string& code, const std::string& field = "") {
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, status) << r->body.substr(0, 300);
  const json j = body_of(r);
  ASSERT_TRUE(j.contains("error")) << r->body.substr(0, 300);
  EXPECT_EQ(j["error"].value("code", ""), code) << r->body.substr(0, 300);
  EXPECT_TRUE(j["error"].contains("message"));
  if (!field.empty()) {
    EXPECT_EQ(j["error"].value("field", ""), field);
  }
  EXPECT_NE(r->get_header_value("Content-Type").find("application/json"), std::string::npos);
}

void expect_plan_holds(const json& request, const httplib::Result& r) {
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body.substr(0, 300);
  const json body = body_of(r);
  json plan = body;
  plan.erase("request_id");
  plan["timing"].erase("queue_ms");
  const api::Expected<PlanResult> result = api::parse_plan_response(plan);
  ASSERT_TRUE(result.has_value()) << result.error().message;
  const api::Expected<PlanRequest> req = api::plan_request_from_json(request);
  ASSERT_TRUE(req.has_value());
  for (const std::string& why : testing::plan_violations(*req, *result)) ADD_FAILURE() << why;
}

// The text of /metrics once every line in `wanted` is in it, or as it is after a few seconds: a
// request may be counted a moment after its client has the answer.
std::string metrics_with(Running& s, const std::vector<std::string>& wanted) {
  std::string text;
  for (int attempt = 0; attempt < 200; ++attempt) {
    const httplib::Result m = s.client().Get("/metrics");
    text = m ? m->body : std::string();
    if (std::all_of(wanted.begin(), wanted.end(),
                    [&](const std::string& w) { return text.find(w) != std::string::npos; }))
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return text;
}

// The value of one series in /metrics' text (-1 if it is not there).
long metric_value(const std::string& text, const std::string& series) {
  const size_t at = text.find("\n" + series + " ");
  return at == std::string::npos ? -1 : std::atol(text.c_str() + at + series.size() + 2);
}

// Whether a process with this id is there at all: a zombie (ended, not yet reaped) is.
bool process_exists(pid_t pid) {
  return static_cast<bool>(std::ifstream("/proc/" + std::to_string(pid) + "/stat"));
}

// Whether the process has ended (a zombie, or reaped).
bool process_ended(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string stat;
  std::getline(in, stat);
  const size_t paren = stat.rfind(')');
  return paren == std::string::npos || paren + 2 >= stat.size() || stat[paren + 2] == 'Z';
}

// A plan answer's Server-Timing header, item by item (name -> duration in ms); an item that is not
// "name;dur=ms" fails the test.
std::map<std::string, double> server_timing_of(const httplib::Result& r) {
  std::map<std::string, double> t;
  std::istringstream items(r->get_header_value("Server-Timing"));
  for (std::string item; std::getline(items, item, ',');) {
    const size_t at = item.find(";dur=");
    EXPECT_NE(at, std::string::npos) << item;
    if (at == std::string::npos) continue;
    const size_t name = item.find_first_not_of(' ');
    t[item.substr(name, at - name)] = std::stod(item.substr(at + 5));
  }
  return t;
}

TEST(Server, PlansTheSeedWithBothMethods) {
  Running s(test_config(2, 8));
  for (const char* name : {"seed-direct.json", "seed-mpc.json"}) {
    const json request = example(name);
    const httplib::Result r = s.post(request, {{"X-Request-Id", "seed-test-1"}});
    expect_plan_holds(request, r);
    EXPECT_EQ(r->get_header_value("X-Request-Id"), "seed-test-1");
    const json body = body_of(r);
    EXPECT_EQ(body.value("request_id", ""), "seed-test-1");
    EXPECT_GE(body["timing"].value("queue_ms", -1.0), 0.0);
    EXPECT_GT(body["timing"].value("solve_ms", 0.0), 0.0);
    // Server-Timing takes the round trip apart; its parts nest and agree with the body's timing.
    std::map<std::string, double> t = server_timing_of(r);
    for (const char* part : {"validate", "queue", "exchange", "worker", "plan", "handoff"}) EXPECT_TRUE(t.count(part)) << part;
    EXPECT_NEAR(t["plan"], body["timing"]["total_ms"].get<double>(), 1e-3);
    EXPECT_NEAR(t["queue"], body["timing"]["queue_ms"].get<double>(), 1e-3);
    EXPECT_GE(t["worker"], t["plan"]);
    EXPECT_GE(t["exchange"], t["worker"]);
    EXPECT_GE(t["validate"], 0.0);
    EXPECT_GE(t["handoff"], 0.0);
  }
}

// timing.queue_ms is the wait for a worker, from the request's admission; it used to run from the
// request's arrival and so held its validation too (which Server-Timing reports as validate, and
// which the edge, round trip - total_ms - queue_ms, then left out). With a worker idle there is no
// wait, while validating 100 obstacles takes a while.
TEST(Server, QueueMsIsTheWaitForAWorkerNotTheValidation) {
  Running s(test_config(2, 8));
  json request = example("seed-direct.json");
  request["obstacles"] = json::array();
  for (int i = 0; i < 100; ++i)
    request["obstacles"].push_back({{"center", {0.1 * i, 5.0, 10.0}}, {"radius", 0.05}});
  const httplib::Result r = s.post(request);
  expect_plan_holds(request, r);
  const std::map<std::string, double> t = server_timing_of(r);
  EXPECT_NEAR(t.at("queue"), body_of(r)["timing"]["queue_ms"].get<double>(), 1e-3);
  EXPECT_LT(t.at("queue"), t.at("validate")) << r->get_header_value("Server-Timing");
}

// Workers whose armplan_ldl fails every factorisation: each solve is repeated with MUMPS, the plan
// still holds and says so, and /metrics counts the fallbacks.
TEST(Server, LinearSolverFallbacksAreReportedAndCounted) {
  ServerConfig c = test_config(1, 4);
  c.worker_executable = ARMPLAN_FAILING_KKT_WORKER_PATH;
  Running s(c);
  json request = example("seed-direct.json");
  request["solver"]["max_starts"] = 2;
  const httplib::Result r = s.post(request);
  expect_plan_holds(request, r);
  const json body = body_of(r);
  EXPECT_EQ(body["solver"].value("linear_solver", ""), "armplan_ldl");
  const int solves = body["solver"].value("solves", -1);
  EXPECT_GE(solves, 2);  // two starts, and the re-solves of screening
  EXPECT_EQ(body["solver"].value("linear_solver_fallbacks", -1), solves);
  const httplib::Result m = s.client().Get("/metrics");
  ASSERT_TRUE(m);
  EXPECT_NE(m->body.find("\narmplan_linear_solver_fallbacks_total " + std::to_string(solves) + "\n"), std::string::npos)
      << m->body;
  EXPECT_NE(m->body.find("armplan_plans_by_linear_solver_total{linear_solver=\"armplan_ldl\"} 1\n"), std::string::npos);
}

// Over HTTP too, the seed plans hold under the independent checker of ../shared/tools.
TEST(Server, SeedPlansPassVerifyPlan) {
  ARMPLAN_NEED_INDEPENDENT_CHECKER();
  const std::string checker = testing::independent_checker();
  Running s(test_config(2, 8));
  for (const char* method : {"direct", "mpc"}) {
    const json request = example(std::string("seed-") + method + ".json");
    const httplib::Result r = s.post(request);
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 200);
    const std::string dir = ::testing::TempDir();
    const std::string req_path = dir + "/verify-request-" + method + ".json";
    const std::string resp_path = dir + "/verify-response-" + method + ".json";
    std::ofstream(req_path) << request.dump();
    std::ofstream(resp_path) << r->body;
    const std::string command = "/usr/bin/python3 '" + checker + "' '" + req_path + "' '" + resp_path + "' >/dev/null";
    EXPECT_EQ(std::system(command.c_str()), 0) << method;
  }
}

TEST(Server, GeneratesARequestIdWhenNoneIsGiven) {
  Running s(test_config(1, 4));
  const httplib::Result r = s.post(json{{"method", "direct"}});  // invalid: no worker needed
  ASSERT_TRUE(r);
  const std::string id = r->get_header_value("X-Request-Id");
  EXPECT_EQ(id.size(), 16u);
  EXPECT_EQ(body_of(r).value("request_id", ""), id);
}

TEST(Server, SameRequestSamePlanOverHttp) {
  Running s(test_config(2, 8));
  const json request = example("seed-direct.json");
  json a = body_of(s.post(request)), b = body_of(s.post(request));
  for (json* j : {&a, &b}) {
    j->erase("request_id");
    j->erase("timing");
    for (auto& start : (*j)["solver"]["starts"]) start.erase("solve_ms");
  }
  EXPECT_EQ(a.dump(), b.dump());
}

TEST(Server, RefusesBadRequestsWithJsonErrors) {
  ServerConfig c = test_config(1, 4);
  c.max_body_bytes = 4096;
  c.max_time_limit_ms = 20000;
  Running s(c);
  httplib::Client http = s.client();
  expect_error(http.Post("/v1/plan", "{not json", "application/json"), 400, "invalid_json");
  json bad = example("seed-direct.json");
  bad["obstacles"][1]["radius"] = -1;
  expect_error(s.post(bad), 400, "invalid_request", "/obstacles/1/radius");
  bad = example("seed-direct.json");
  bad["wobble"] = 1;
  expect_error(s.post(bad), 400, "invalid_request", "/wobble");
  bad = example("seed-direct.json");
  bad["solver"]["time_limit_ms"] = 30000;
  expect_error(s.post(bad), 400, "invalid_request", "/solver/time_limit_ms");
  bad = example("seed-direct.json");
  bad["start"][1] = 3.0;
  expect_error(s.post(bad), 422, "start_out_of_limits", "/start/1");
  expect_error(http.Post("/v1/plan", example("seed-direct.json").dump(), "text/plain"), 415, "unsupported_media_type");
  expect_error(http.Post("/v1/plan", std::string(10000, ' '), "application/json"), 413, "body_too_large");
  expect_error(http.Get("/v2/plan"), 404, "not_found");
  const httplib::Result wrong = http.Get("/v1/plan");
  expect_error(wrong, 405, "method_not_allowed");
  EXPECT_EQ(wrong->get_header_value("Allow"), "POST");
  expect_error(http.Delete("/healthz"), 405, "method_not_allowed");
}

TEST(Server, OperationalEndpoints) {
  Running s(test_config(2, 4));
  httplib::Client http = s.client();
  const httplib::Result health = http.Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  const httplib::Result ready = http.Get("/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200);
  EXPECT_EQ(body_of(ready).value("workers_alive", 0), 2);
  const httplib::Result presets = http.Get("/v1/presets");
  ASSERT_TRUE(presets);
  EXPECT_EQ(body_of(presets)["presets"][0].value("name", ""), "puma560");
  const httplib::Result spec = http.Get("/openapi.yaml");
  ASSERT_TRUE(spec);
  EXPECT_EQ(spec->body, read_file(std::string(ARMPLAN_SOURCE_DIR) + "/openapi.yaml"));
  s.post(example("seed-direct.json"));
  const std::vector<std::string> names = {
      "armplan_http_requests_total{route=\"/v1/plan\",status=\"200\"} 1", "armplan_plan_queue_seconds_bucket{method=\"direct\"",
      "armplan_plan_solve_seconds_count{method=\"direct\"} 1", "armplan_ipopt_iterations_sum{method=\"direct\"}",
      "armplan_queue_depth 0", "armplan_workers_busy 0", "armplan_workers_alive 2",
      "armplan_worker_restarts_total{reason=\"crashed\"} 0"};
  const std::string text = metrics_with(s, names);
  for (const std::string& name : names) EXPECT_NE(text.find(name), std::string::npos) << name;
}

// cpp-httplib's own listen backlog (5) overflowed when clients reconnected together, each dropped
// SYN costing a 1 s retransmission. A listening socket's TCP_INFO reports its backlog in
// tcpi_sacked (what `ss -ltn` shows as Send-Q).
TEST(Server, ListensWithALargeBacklog) {
  Running s(test_config(1, 4));
  ASSERT_TRUE(s.started);
  int backlog = -1;
  for (int fd = 0; fd < 4096 && backlog < 0; ++fd) {
    int accepting = 0;
    socklen_t len = sizeof accepting;
    if (::getsockopt(fd, SOL_SOCKET, SO_ACCEPTCONN, &accepting, &len) != 0 || !accepting) continue;
    sockaddr_in address{};
    socklen_t address_len = sizeof address;
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &address_len) != 0 || address.sin_family != AF_INET ||
        ntohs(address.sin_port) != s.server.port())
      continue;
    tcp_info info{};
    socklen_t info_len = sizeof info;
    ASSERT_EQ(::getsockopt(fd, IPPROTO_TCP, TCP_INFO, &info, &info_len), 0);
    backlog = static_cast<int>(info.tcpi_sacked);
  }
  int somaxconn = 4096;
  std::ifstream("/proc/sys/net/core/somaxconn") >> somaxconn;
  EXPECT_EQ(backlog, std::min(1024, somaxconn)) << "the listening socket's backlog";
  // And it serves.
  const httplib::Result r = s.client().Get("/healthz");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
}

TEST(Server, OverloadIsRefusedAtOnceAndNothingIsLost) {
  Running s(test_config(1, 1));
  constexpr int kRequests = 8;
  const json request = endless_mpc(1500 * slowdown());
  int ok_or_timeout = 0, refused = 0;
  for (const httplib::Result& r : post_at_once(s, request, kRequests)) {
    ASSERT_TRUE(r) << "a request was lost";
    const json body = body_of(r);
    if (r->status == 429) {
      ++refused;
      EXPECT_EQ(body["error"].value("code", ""), "overloaded");
      EXPECT_EQ(r->get_header_value("Retry-After"), "1");
    } else {
      // Each admitted rollout ends at its time limit: 504 by design, with the executed trajectory.
      EXPECT_EQ(r->status, 504) << r->body.substr(0, 200);
      ++ok_or_timeout;
    }
  }
  EXPECT_EQ(ok_or_timeout + refused, kRequests);
  EXPECT_GE(refused, kRequests - 3);  // one running, one waiting; the rest are refused at once
  EXPECT_GE(ok_or_timeout, 1);
}

TEST(Server, DeadlineInTheQueueIsAnswered504WithoutSolving) {
  Running s(test_config(1, 4));
  auto blocker = std::async(std::launch::async, [&] { return s.post(endless_mpc(2000 * slowdown())); });
  ASSERT_TRUE(wait_until_busy(s, 1));
  json quick = example("seed-direct.json");
  quick["solver"]["time_limit_ms"] = 300;
  const httplib::Result r = s.post(quick);
  expect_error(r, 504, "time_limit_exceeded");
  EXPECT_GE(body_of(r)["error"]["details"].value("queue_ms", 0.0), 250.0);
  blocker.get();
  const httplib::Result metrics = s.client().Get("/metrics");
  EXPECT_NE(metrics->body.find("armplan_queue_timeouts_total 1"), std::string::npos);
}

TEST(Server, DeadlineInTheSolveIsAnswered504) {
  Running s(test_config(1, 4));
  const httplib::Result r = s.post(long_direct(50));
  expect_error(r, 504, "time_limit_exceeded");
}

TEST(Server, AKilledWorkerCostsOnlyItsOwnRequest) {
  Running s(test_config(1, 4));
  auto victim = std::async(std::launch::async, [&] { return s.post(endless_mpc(20000 * slowdown())); });
  ASSERT_TRUE(wait_until_busy(s, 1));
  const pid_t pid = s.server.pool().worker_pids().at(0);
  ASSERT_GT(pid, 0);
  ::kill(pid, SIGKILL);
  const httplib::Result r = victim.get();
  expect_error(r, 500, "internal_error");
  EXPECT_NE(body_of(r)["error"]["message"].get<std::string>().find("signal 9"), std::string::npos);
  // The replacement serves the next request.
  const json request = example("seed-direct.json");
  expect_plan_holds(request, s.post(request));
  EXPECT_NE(s.server.pool().worker_pids().at(0), pid);
  const httplib::Result metrics = s.client().Get("/metrics");
  EXPECT_NE(metrics->body.find("armplan_worker_restarts_total{reason=\"crashed\"} 1"), std::string::npos);
}

// The answer comes within the grace (50 ms) of the deadline however the worker behaves: the
// grace was 2 s, and a plan's own overrun (the reported clearance of a K = 1000 plan, 2.1 s)
// went unbounded.
TEST(Server, AHungWorkerIsKilledAtItsDeadline) {
  Running s(test_config(1, 4));
  const auto t0 = std::chrono::steady_clock::now();
  auto victim = std::async(std::launch::async, [&] { return s.post(endless_mpc(500 * slowdown())); });
  ASSERT_TRUE(wait_until_busy(s, 1));
  const pid_t pid = s.server.pool().worker_pids().at(0);
  ::kill(pid, SIGSTOP);  // the worker stops answering, as if it hung
  const httplib::Result r = victim.get();
  const double elapsed_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  expect_error(r, 504, "time_limit_exceeded");
  EXPECT_LE(elapsed_ms, 500 * slowdown() + 50 + (slowdown() > 1 ? 500 : 40));
  const httplib::Result metrics = s.client().Get("/metrics");
  EXPECT_NE(metrics->body.find("armplan_worker_restarts_total{reason=\"hung\"} 1"), std::string::npos);
  expect_plan_holds(example("seed-direct.json"), s.post(example("seed-direct.json")));
}

// MUMPS's PORD ordering called exit() in the worker on the shortest problems (fixed velocities and
// one step; one joint and one step: solver/src/planner.cpp, kMinStepsForPord). Each such request

// Resident memory of a process, bytes (from /proc; 0 if it is gone).
long resident_bytes_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/statm");
  long total = 0, resident = 0;
  in >> total >> resident;
  return resident * ::sysconf(_SC_PAGESIZE);
}

// The niceness of a process (field 19 of /proc/PID/stat, after the parenthesised name).
int niceness_of(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));
  std::string field;
  for (int k = 3; k <= 19 && fields >> field; ++k) {
  }
  return std::stoi(field);
}

// A worker sets its niceness first thing, before it reads a job: what niceness_of says once it
// has, or after 5 s.
int settled_niceness_of(pid_t pid, int wanted) {
  int n = niceness_of(pid);
  for (int i = 0; i < 500 && n != wanted; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    n = niceness_of(pid);
  }
  return n;
}

// --worker-nice: every worker, the first ones and a replacement, plans at the server's niceness
// plus the increment, and plans as before; the server's own threads keep theirs.
TEST(WorkerNice, WorkersStartAtTheServersNicenessPlusTheIncrement) {
  const int own = niceness_of(::getpid());
  {
    Running t(test_config(1, 4));
    EXPECT_EQ(niceness_of(t.server.pool().worker_pids().at(0)), own) << "0 keeps the server's niceness";
  }
  ServerConfig c = test_config(2, 4);
  c.worker_nice = 3;
  Running s(c);
  std::vector<pid_t> pids = s.server.pool().worker_pids();
  ASSERT_EQ(pids.size(), 2u);
  for (pid_t pid : pids) EXPECT_EQ(settled_niceness_of(pid, std::min(19, own + 3)), std::min(19, own + 3)) << "worker " << pid;
  EXPECT_EQ(niceness_of(::getpid()), own);
  expect_plan_holds(example("seed-direct.json"), s.post(example("seed-direct.json")));
  ::kill(pids[0], SIGKILL);
  pid_t replacement = pids[0];
  for (int i = 0; i < 200 && (replacement == pids[0] || replacement <= 0); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    replacement = s.server.pool().worker_pids().at(0);
  }
  ASSERT_NE(replacement, pids[0]) << "the killed worker was not replaced";
  EXPECT_EQ(settled_niceness_of(replacement, std::min(19, own + 3)), std::min(19, own + 3));
}

// A direct plan that is large in memory: K = 1000, every collision sphere, 20 obstacles.
json large_direct() {
  json j = example("seed-direct.json");
  j["dt"] = 0.01;
  j["direct"]["terminal_time"] = 9.99;
  for (int i = 0; i < 20; ++i)
    j["obstacles"].push_back({{"center", {-0.6 - 0.03 * (i % 10), -0.15 + 0.06 * (i / 10), 0.2}}, {"radius", 0.01}});
  return j;
}

// Issue #13's memory ratchet: a K = 1000 plan left its worker at 210 MB, kept. Now a worker above
// --worker-memory-mib after a plan gives its planner's structures and free memory back, and keeps
// serving (no restart).
TEST(WorkerMemory, AWorkerGivesMemoryBackAfterALargePlan) {
  if (slowdown() > 1) GTEST_SKIP() << "resident memory under the sanitizers is their shadow memory";
  ServerConfig c = test_config(1, 4);
  c.worker_memory_mib = 32;
  Running s(c);
  const pid_t pid = s.server.pool().worker_pids().at(0);
  const long idle = resident_bytes_of(pid);
  const json request = large_direct();
  expect_plan_holds(request, s.post(request));
  EXPECT_EQ(s.server.pool().worker_pids().at(0), pid) << "released, not replaced";
  const long after = resident_bytes_of(pid);
  EXPECT_LT(after, 32L << 20) << "idle " << idle / 1024 << " KiB, after the plan " << after / 1024 << " KiB";
  // The fresh planner plans as well as the first.
  expect_plan_holds(example("seed-direct.json"), s.post(example("seed-direct.json")));
  const std::string m = metrics_with(s, {"armplan_worker_restarts_total{reason=\"recycled\"} 0"});
  EXPECT_NE(m.find("armplan_worker_restarts_total{reason=\"recycled\"} 0"), std::string::npos);
  EXPECT_NE(m.find("armplan_worker_restarts_total{reason=\"crashed\"} 0"), std::string::npos);
}

// A worker still above its limit after giving memory back ends after its answer and is replaced at
// once: counted as recycled, not as a crash, and no plan is lost.
TEST(WorkerMemory, AWorkerStillAboveItsLimitIsReplaced) {
  ServerConfig c = test_config(1, 4);
  c.worker_memory_mib = 1;  // below any worker's resident memory: every plan recycles its worker
  Running s(c);
  std::vector<pid_t> pids{s.server.pool().worker_pids().at(0)};
  for (int i = 0; i < 2; ++i) {
    expect_plan_holds(example("seed-direct.json"), s.post(example("seed-direct.json")));
    // The service stays ready across the recycle: the replacement keeps the worker's place.
    EXPECT_EQ(s.server.pool().alive(), 1);
    const httplib::Result ready = s.client().Get("/readyz");
    ASSERT_TRUE(ready);
    EXPECT_EQ(ready->status, 200) << ready->body;
    // The replacement is started just after the answer is out.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    pid_t now = s.server.pool().worker_pids().at(0);
    while ((now <= 0 || now == pids.back()) && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      now = s.server.pool().worker_pids().at(0);
    }
    EXPECT_GT(now, 0);
    EXPECT_NE(now, pids.back());
    pids.push_back(now);
  }
  const std::string m =
      metrics_with(s, {"armplan_worker_restarts_total{reason=\"recycled\"} 2", "armplan_workers_alive 1"});
  EXPECT_NE(m.find("armplan_worker_restarts_total{reason=\"recycled\"} 2"), std::string::npos) << m;
  EXPECT_NE(m.find("armplan_worker_restarts_total{reason=\"crashed\"} 0"), std::string::npos);
  EXPECT_NE(m.find("armplan_workers_alive 1"), std::string::npos);
}

// Issue #13 (12): `time_limit_ms: 1` was answered that the plan "waited for a worker", which it
// never did. A 1 ms limit on an idle server mostly reaches a worker, whose solver stops at the
// limit, and the answer says so; when the millisecond has gone before a worker could start (the
// thread was not scheduled in time, or the sanitizers' validation took it), the answer says that,
// queued for as long as details.queue_ms says.
TEST(Server, AOneMillisecondLimitSaysWhereTheTimeWent) {
  ServerConfig c = test_config(2, 4);
  c.time_limit_grace_ms = 5000;  // no worker killed past the limit: its own answer is the one checked
  Running s(c);
  json request = example("seed-direct.json");
  request["solver"]["time_limit_ms"] = 1;
  int reached_a_worker = 0;
  for (int i = 0; i < 10; ++i) {
    const httplib::Result r = s.post(request);
    expect_error(r, 504, "time_limit_exceeded");
    const json error = body_of(r)["error"];
    const std::string message = error.value("message", "");
    EXPECT_EQ(message.find("waited for a worker"), std::string::npos) << message;
    if (message.find("before a worker could start") != std::string::npos) {
      ASSERT_TRUE(error["details"].contains("queue_ms")) << r->body;
      EXPECT_NE(message.find("queued for " + std::to_string(static_cast<long>(error["details"]["queue_ms"].get<double>())) + " ms"),
                std::string::npos) << message;
    } else {
      EXPECT_EQ(message, "the time limit passed before a plan was found") << r->body;
      ++reached_a_worker;
    }
  }
  if (slowdown() == 1) {
    EXPECT_GT(reached_a_worker, 0) << "on an idle server a release build reaches a worker";
  }
}

// The lanes' size measure (plan_work: what an Ipopt iteration's time is linear in, summed over every
// NLP a plan may solve), on issue #13's own starving request (K = 1000, 100 obstacles, 16 starts,
// tolerance 1e-12; here in the seed's formulation, as with the whole arm along the motion the same
// request needs 1.4e6 clearance rows and is refused before it is queued). It grows as the work
// does: by the starts, the steps and the obstacles for a direct plan, and by the steps for MPC.
TEST(FairQueue, APlansSizeGrowsWithItsStartsStepsAndObstacles) {
  const auto starving = [](int starts, double terminal_time_s, int obstacles) {
    json r = example("seed-direct.json");
    r["dt"] = 0.02;
    r["direct"]["terminal_time"] = terminal_time_s;  // K = floor(T / dt) + 1
    r["obstacles"] = json::array();
    for (int i = 0; i < obstacles; ++i)  // far from the arm: only their number matters here
      r["obstacles"].push_back({{"center", {3.0 + 0.05 * (i % 10), 3.0 + 0.05 * (i / 10), 0.5}}, {"radius", 0.02}});
    r["solver"]["max_starts"] = starts;
    r["solver"]["tolerance"] = 1e-12;
    r["collision"] = {{"model", "end_effector"}, {"continuous", false}};
    return r;
  };
  const auto work = [](const json& request) {
    const api::Expected<PlanRequest> parsed = api::parse_plan_request(request.dump());
    EXPECT_TRUE(parsed) << parsed.error().message;
    return parsed ? plan_work(*parsed) : 0.0;
  };
  const json issue = starving(16, 19.98, 100);
  EXPECT_LT(issue.dump().size(), 12000u) << "a request of a few KB";
  const double w = work(issue);
  EXPECT_NEAR(work(starving(1, 19.98, 100)) * 16, w, 1e-9 * w) << "each start is an NLP of the same size";
  EXPECT_NEAR(work(starving(16, 9.98, 100)) * 2, w, 0.01 * w) << "K = 500 against 1000";
  // Per start: 6 variables a step (3 angles, 3 velocities) and a clearance row per step and obstacle.
  EXPECT_NEAR(work(starving(16, 19.98, 10)) * (6.0 * 1000 + 1000 * 100) / (6.0 * 1000 + 1000 * 10), w, 0.01 * w)
      << "variables plus a row per step and obstacle";
  json mpc = example("seed-mpc.json");
  const double m100 = (mpc["mpc"]["max_steps"] = 100, work(mpc));
  const double m1000 = (mpc["mpc"]["max_steps"] = 1000, work(mpc));
  EXPECT_NEAR(m1000, 10 * m100, 0.1 * m1000) << "an MPC plan may solve an NLP per step";
  EXPECT_GT(work(example("seed-mpc.json")), 10 * work(example("seed-direct.json")));
}

// Issue #13's starvation: two heavy plans held both workers for their whole time limit and a light
// plan behind them got 504. Heavy plans never take the reserved worker, so the light one is planned
// within its own limit; the second heavy plan waits in its lane.
TEST(FairQueue, ALightPlanBehindHeavyOnesIsAnsweredWithinItsOwnTimeLimit) {
  Running s(test_config(2, 8));
  const json heavy = endless_mpc(slowdown() > 1 ? 20000 : 3000);
  std::vector<std::future<httplib::Result>> heavies;
  for (int i = 0; i < 2; ++i) heavies.push_back(std::async(std::launch::async, [&] { return s.post(heavy); }));
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!(s.server.pool().busy() == 1 && s.server.pool().heavy_queue_depth() == 1) &&
         std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(s.server.pool().busy(), 1) << "one heavy plan runs, on the worker that is not reserved";
  ASSERT_EQ(s.server.pool().heavy_queue_depth(), 1);
  json light = example("seed-direct.json");
  light["solver"]["time_limit_ms"] = slowdown() > 1 ? 15000 : 1000;
  const httplib::Result r = s.post(light);
  expect_plan_holds(light, r);
  EXPECT_LT(body_of(r)["timing"].value("queue_ms", 1e9), 100.0 * slowdown());
  for (auto& f : heavies) {
    const httplib::Result h = f.get();
    ASSERT_TRUE(h);
    EXPECT_EQ(h->status, 504) << h->body.substr(0, 200);  // the rollout ends at its limit; the other never started
  }
}

// Light means small, not quick (found by an independent review of issue #13's fair queue): two
// small plans that ran their whole time limit held both workers, the reserved one included, and
// 9 of 10 light plans behind them got 504. Once the reserved worker's plan is overdue, a spare
// worker process takes the light plans while it runs.
TEST(FairQueue, ALightPlanBehindSmallButSlowOnesIsAnsweredWithinItsOwnTimeLimit) {
  ServerConfig c = test_config(2, 8);
  c.heavy_work = 1e15;  // every plan is light: the slow ones are as small as the queue can tell
  Running s(c);
  ASSERT_EQ(s.server.pool().spare_pids().size(), 1u);
  EXPECT_GT(s.server.pool().spare_pids().at(0), 0) << "the spare is started with the pool";
  const json slow = endless_mpc(slowdown() > 1 ? 40000 : 5000);
  std::vector<std::future<httplib::Result>> slows;
  for (int i = 0; i < 2; ++i) {
    slows.push_back(std::async(std::launch::async, [&] { return s.post(slow); }));
    ASSERT_TRUE(wait_until_busy(s, i + 1));
  }
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (s.server.pool().overdue() != 1 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(s.server.pool().overdue(), 1) << "the slow plan on the reserved worker is overdue";
  EXPECT_EQ(s.server.pool().queue_depth(), 0);
  json light = example("seed-direct.json");
  light["solver"]["time_limit_ms"] = slowdown() > 1 ? 20000 : 1000;
  for (int i = 0; i < 3; ++i) {
    const httplib::Result r = s.post(light);
    expect_plan_holds(light, r);
    EXPECT_LT(body_of(r)["timing"].value("queue_ms", 1e9), 100.0 * slowdown());
  }
  EXPECT_EQ(s.server.pool().overdue(), 1) << "the slow plans still run";
  for (auto& f : slows) {
    const httplib::Result h = f.get();
    ASSERT_TRUE(h);
    EXPECT_EQ(h->status, 504) << h->body.substr(0, 200);  // the rollouts end at their limit
  }
  EXPECT_EQ(s.server.pool().overdue(), 0);
  // (A slow plan's worker killed past its deadline, as under the sanitizers, is replaced just after.)
  const std::string m = metrics_with(s, {"armplan_plans_overdue_total ", "armplan_workers_alive 2\n"});
  EXPECT_EQ(m.find("armplan_plans_overdue_total 0\n"), std::string::npos) << m;
  EXPECT_NE(m.find("armplan_workers_alive 2\n"), std::string::npos) << "spares are not counted: " << m;
}

// The light queue holds --queue plans whatever the spares do. A spare planning counted against the
// queue's room (it is one more planning process than workers), so while a plan was overdue one
// place fewer was left: here 2 of 4 waiting plans were refused instead of 1.
TEST(FairQueue, ASparePlanningLeavesTheLightQueueItsWholeRoom) {
  ServerConfig c = test_config(2, 3);
  c.heavy_work = 1e15;  // every plan is light
  Running s(c);
  const json slow = endless_mpc(slowdown() > 1 ? 30000 : 6000);
  std::vector<std::future<httplib::Result>> slows;
  // The third runs on the spare, once the first (on the reserved worker) is overdue.
  ASSERT_NO_FATAL_FAILURE(start_slow_plans(s, slow, 3, slows));
  ASSERT_EQ(s.server.pool().queue_depth(), 0);
  const json waiting = endless_mpc(slowdown() > 1 ? 6000 : 1000);
  int refused = 0, timed_out = 0;
  for (const httplib::Result& r : post_at_once(s, waiting, c.queue + 1)) {
    ASSERT_TRUE(r) << "a request was lost";
    const json body = body_of(r);
    if (r->status == 429) {
      ++refused;
      EXPECT_EQ(body["error"]["details"].value("lane", ""), "light") << r->body;
    } else {
      EXPECT_EQ(r->status, 504) << r->body.substr(0, 200);  // waited in the queue to its time limit
      ++timed_out;
    }
  }
  EXPECT_EQ(refused, 1);
  EXPECT_EQ(timed_out, c.queue);
  expect_each_timed_out(slows);
}

// One client cannot keep the others out. With every worker busy and the light queue full of one
// client's plans, another client's plan was refused (429) like that client's; now it takes the
// place of the newest plan of the client with the most plans in the service (429, reason
// client_share, to that one) and waits its turn. The client that fills the queue is refused as before.
TEST(FairQueue, AFullQueueMakesRoomForAnotherClient) {
  ServerConfig c = test_config(2, 3);
  c.heavy_work = 1e15;   // every plan is light
  c.spare_after_ms = 0;  // no spare: the two workers are all there is
  Running s(c);
  const json slow = endless_mpc(slowdown() > 1 ? 20000 : 8000);
  std::vector<std::future<httplib::Result>> slows;
  ASSERT_NO_FATAL_FAILURE(start_slow_plans(s, slow, 2, slows));
  const json waiting = endless_mpc(slowdown() > 1 ? 10000 : 4000);
  std::vector<std::future<httplib::Result>> queued;
  for (int i = 0; i < c.queue; ++i) queued.push_back(std::async(std::launch::async, [&] { return s.post(waiting); }));
  ASSERT_TRUE(wait_for_queue_depth(s, c.queue)) << s.server.pool().queue_depth() << " queued";
  const httplib::Result again = s.post(waiting);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 429) << "the client filling the queue gets no more of it";
  EXPECT_FALSE(body_of(again)["error"]["details"].contains("reason")) << again->body;

  const RawAnswer other = post_from("127.0.0.2", s.server.port(), waiting.dump());
  EXPECT_EQ(other.status, 504) << "it waited for a worker to its time limit, not refused: " << other.body;
  int shared = 0, timed_out = 0;
  for (auto& f : queued) {
    const httplib::Result r = f.get();
    ASSERT_TRUE(r) << "a request was lost";
    if (r->status == 429) {
      ++shared;
      const json details = body_of(r)["error"]["details"];
      EXPECT_EQ(details.value("reason", ""), "client_share") << r->body;
      EXPECT_EQ(details.value("lane", ""), "light") << r->body;
      EXPECT_EQ(details.value("queue", 0), c.queue) << r->body;
      EXPECT_GT(details.value("queue_ms", 0.0), 0.0) << r->body;
      EXPECT_EQ(r->get_header_value("Retry-After"), "1");
    } else {
      EXPECT_EQ(r->status, 504) << r->body.substr(0, 200);
      ++timed_out;
    }
  }
  EXPECT_EQ(shared, 1);
  EXPECT_EQ(timed_out, c.queue - 1);
  expect_each_timed_out(slows);
}

// A worker that comes free takes the oldest plan of the client with the fewest plans in the
// service, not the oldest plan: another client's plan is not left behind the queue one client
// keeps full. In arrival order the other client's plan waited behind three plans that each hold the
// worker to their time limits and was answered 504 at its own.
TEST(FairQueue, AFreeWorkerTakesAnotherClientsPlanBeforeTheQueueOfOneThatHasMany) {
  ServerConfig c = test_config(1, 4);
  c.heavy_work = 1e15;   // every plan is light
  c.spare_after_ms = 0;  // one worker is all there is
  Running s(c);
  const double unit_ms = slowdown() > 1 ? 5000 : 1000;
  const json slow = endless_mpc(1.5 * unit_ms);
  std::vector<std::future<httplib::Result>> slows;
  ASSERT_NO_FATAL_FAILURE(start_slow_plans(s, slow, 1, slows));
  const json waiting = endless_mpc(4 * unit_ms);  // each would hold the worker to its time limit
  std::vector<std::future<httplib::Result>> queued;
  for (int i = 0; i < 3; ++i) queued.push_back(std::async(std::launch::async, [&] { return s.post(waiting); }));
  ASSERT_TRUE(wait_for_queue_depth(s, 3)) << s.server.pool().queue_depth() << " queued";
  json quick = example("seed-direct.json");
  quick["solver"]["time_limit_ms"] = 3 * unit_ms;
  const RawAnswer other = post_from("127.0.0.2", s.server.port(), quick.dump());
  EXPECT_EQ(other.status, 200) << "planned when the worker came free, not after the three plans waiting before it: "
                               << other.body.substr(0, 300);
  for (auto& f : queued) {
    const httplib::Result r = f.get();
    ASSERT_TRUE(r) << "a request was lost";
    EXPECT_EQ(r->status, 504) << r->body.substr(0, 200);  // the first planned to its limit, the others waited to it
  }
  expect_each_timed_out(slows);
}

// A client's running plans count towards its share too: one whose plans hold every worker gains
// no place in a full queue from a client with fewer plans in the service (found by an independent
// review: counting only the waiting plans, its next plan took one of the other client's places).
TEST(FairQueue, PlansRunningCountTowardsTheirClientsShare) {
  ServerConfig c = test_config(2, 2);
  c.heavy_work = 1e15;
  c.spare_after_ms = 0;
  Running s(c);
  const json slow = endless_mpc(slowdown() > 1 ? 20000 : 8000);
  std::vector<std::future<httplib::Result>> slows;
  ASSERT_NO_FATAL_FAILURE(start_slow_plans(s, slow, 2, slows));
  const json waiting = endless_mpc(slowdown() > 1 ? 10000 : 4000);
  std::vector<std::future<RawAnswer>> others;
  for (int i = 0; i < c.queue; ++i)
    others.push_back(std::async(std::launch::async, [&] { return post_from("127.0.0.2", s.server.port(), waiting.dump()); }));
  ASSERT_TRUE(wait_for_queue_depth(s, c.queue)) << s.server.pool().queue_depth() << " queued";
  const httplib::Result more = s.post(waiting);  // 2 running against the other client's 2 waiting
  ASSERT_TRUE(more);
  EXPECT_EQ(more->status, 429) << more->body.substr(0, 200);
  EXPECT_FALSE(body_of(more)["error"]["details"].contains("reason")) << more->body;
  for (auto& f : others) {
    const RawAnswer r = f.get();
    EXPECT_EQ(r.status, 504) << "its place was kept: " << r.body.substr(0, 200);
  }
  expect_each_timed_out(slows);
}

// Heavy plans beyond the ones their workers can take and their queue holds are refused at once
// (429, lane heavy), not left to wait for a worker they cannot get in time.
TEST(FairQueue, HeavyPlansBeyondTheirQueueAreRefusedAtOnce) {
  Running s(test_config(2, 8));  // one worker for heavy plans, one reserved; one heavy may wait
  const json heavy = endless_mpc(slowdown() > 1 ? 10000 : 1500);
  int refused = 0, timed_out = 0;
  for (const httplib::Result& r : post_at_once(s, heavy, 4)) {
    ASSERT_TRUE(r) << "a request was lost";
    const json body = body_of(r);
    if (r->status == 429) {
      ++refused;
      EXPECT_EQ(body["error"]["details"].value("lane", ""), "heavy");
      EXPECT_GT(body["error"]["details"].value("work", 0.0), body["error"]["details"].value("heavy_work", 1e300));
      EXPECT_EQ(r->get_header_value("Retry-After"), "1");
    } else {
      EXPECT_EQ(r->status, 504) << r->body.substr(0, 200);
      ++timed_out;
    }
  }
  EXPECT_EQ(refused, 2);
  EXPECT_EQ(timed_out, 2);
  // The reserved worker stayed free for light plans all along.
  const json light = example("seed-direct.json");
  expect_plan_holds(light, s.post(light));
}

// got a 500 and cost a worker; now each gets its plan, from the worker it went to.
TEST(Server, ShortestProblemsPlanWithMumpsAndKeepTheirWorker) {
  Running s(test_config(1, 4));
  const pid_t worker = s.server.pool().worker_pids().at(0);
  ASSERT_GT(worker, 0);
  const json fixed_velocities = {{"method", "direct"},
                                 {"start", {0, 0, 0}},
                                 {"target", {1, 1, 0.2}},
                                 {"arm", {{"velocity_min", {0, 0, 0}}, {"velocity_max", {0, 0, 0}}}},
                                 {"direct", {{"terminal_time", 0.1}}},
                                 {"solver", {{"linear_solver", "mumps"}}}};
  const json one_joint = {{"method", "direct"},
                          {"start", {0}},
                          {"target", {0.3, 0.3, 0.5}},
                          {"arm",
                           {{"chain",
                             {{{"type", "translation"}, {"axis", "z"}, {"value", 0.5}},
                              {{"type", "rotation"}, {"axis", "z"}, {"joint", 0}},
                              {{"type", "translation"}, {"axis", "x"}, {"value", 0.5}}}},
                            {"collision_spheres", {{{"frame", 3}, {"center", {0, 0, 0}}, {"radius", 0.05}}}},
                            {"joint_min", {-3}},
                            {"joint_max", {3}}}},
                          {"direct", {{"terminal_time", 0.1}}},
                          {"solver", {{"linear_solver", "mumps"}}}};
  for (const json& request : {fixed_velocities, one_joint}) {
    const httplib::Result r = s.post(request);
    expect_plan_holds(request, r);
    EXPECT_EQ(body_of(r)["solver"].value("linear_solver", ""), "mumps");
  }
  EXPECT_EQ(s.server.pool().worker_pids().at(0), worker);
  const std::string text =
      metrics_with(s, {"armplan_http_requests_total{route=\"/v1/plan\",status=\"200\"} 2"});
  EXPECT_NE(text.find("armplan_worker_restarts_total{reason=\"crashed\"} 0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("armplan_workers_alive 1\n"), std::string::npos) << text;
}

// A worker executable that cannot plan (it exits as it starts) used to be counted alive by
// /readyz, between each start and the idle check that reaped it: the service looked ready and
// answered every plan 500. A worker is alive once it has said it is ready; a server none of whose
// workers can start does not start.
TEST(Server, AServerWhoseWorkersCannotStartDoesNotStart) {
  ServerConfig c = test_config(2, 4);
  c.worker_executable = "/bin/true";
  PlanServer server(c);
  std::string error;
  EXPECT_FALSE(server.start(error));
  EXPECT_NE(error.find("did not start"), std::string::npos) << error;
  EXPECT_NE(error.find("exited with code 0"), std::string::npos) << error;
}

// A worker executable for tests: a shell script in a fresh directory that runs `prelude` and then
// becomes armplan-worker. In the prelude $here is that directory. Removed with it.
class ScriptedWorker {
 public:
  explicit ScriptedWorker(const std::string& prelude) {
    char dir_template[] = "/tmp/armplan-scripted-worker-XXXXXX";
    if (::mkdtemp(dir_template)) dir = dir_template;
    path = dir + "/worker";
    std::ofstream(path) << "#!/bin/sh\nhere='" << dir << "'\n" << prelude << "\nexec '" << ARMPLAN_WORKER_PATH
                        << "' \"$@\"\n";
    ::chmod(path.c_str(), 0755);
  }
  ~ScriptedWorker() { std::system(("rm -rf '" + dir + "'").c_str()); }
  std::string dir, path;
};

// A worker that fails to start (here the first one: killed as it built its planner, say) used to
// fail the server's start; the others serve, and its slot starts a worker at its next try.
TEST(Server, AWorkerThatFailsToStartDoesNotKeepTheOthersFromServing) {
  const ScriptedWorker script("mkdir \"$here/started\" 2>/dev/null && exit 4");  // the first start fails
  ServerConfig c = test_config(2, 4);
  c.worker_executable = script.path;
  Running s(c);
  ASSERT_TRUE(s.started);
  EXPECT_EQ(s.server.pool().alive(), 1);
  const json request = example("seed-direct.json");
  expect_plan_holds(request, s.post(request));
  const auto until = seconds_from_now(10 * slowdown());
  while (s.server.pool().alive() != 2 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(s.server.pool().alive(), 2) << "the failed slot started a worker at its next try";
}

// Workers that stop being able to start (their executable replaced by a broken one, a library
// gone) make the service unready until they can again, instead of a ready service whose every
// plan fails.
TEST(Server, WhileNoWorkerCanStartTheServiceIsNotReady) {
  const ScriptedWorker script("[ -e \"$here/gate\" ] || exit 3");
  const std::string gate = script.dir + "/gate";
  std::ofstream(gate).put('1');
  ServerConfig c = test_config(1, 4);
  c.worker_executable = script.path;
  Running s(c);
  ASSERT_TRUE(s.started);
  auto readiness = [&] {
    const httplib::Result r = s.client().Get("/readyz");
    return r ? r->status : 0;
  };
  EXPECT_EQ(readiness(), 200);

  ASSERT_EQ(std::remove(gate.c_str()), 0);
  ::kill(s.server.pool().worker_pids().at(0), SIGKILL);
  const auto until = seconds_from_now(5 * slowdown());
  while (readiness() != 503 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  // Not ready, and it stays so while starts fail (one a second, and one per plan).
  for (int i = 0; i < 30; ++i) {
    const httplib::Result r = s.client().Get("/readyz");
    ASSERT_TRUE(r);
    ASSERT_EQ(r->status, 503) << "poll " << i << ": " << r->body;
    EXPECT_EQ(body_of(r).value("workers_alive", -1), 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const json request = example("seed-direct.json");
  const httplib::Result refused = s.post(request);
  ASSERT_TRUE(refused);
  EXPECT_EQ(refused->status, 500);
  EXPECT_NE(body_of(refused)["error"].value("message", "").find("exited with code 3"), std::string::npos)
      << refused->body;
  EXPECT_GE(metric_value(metrics_with(s, {}), "armplan_worker_restarts_total{reason=\"spawn_failed\"}"), 1);

  // Once a worker can start again, the next idle check starts it.
  std::ofstream(gate).put('1');
  const auto back = seconds_from_now(10 * slowdown());
  while (readiness() != 200 && std::chrono::steady_clock::now() < back)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(readiness(), 200);
  expect_plan_holds(request, s.post(request));
}

// Found in a review of the pool: the first failed start of the replacement of a worker that died
// idle was not counted (only the dispatcher's retry was), so /metrics showed one failed start
// fewer than the service had made. Every start the workers' script fails is counted.
TEST(Server, EveryFailedWorkerStartIsCounted) {
  // Each start leaves a line; it fails without the gate.
  const ScriptedWorker script("echo start >> \"$here/starts\"; [ -e \"$here/gate\" ] || exit 3");
  const std::string gate = script.dir + "/gate", starts = script.dir + "/starts";
  std::ofstream(gate).put('1');
  ServerConfig c = test_config(1, 4);
  c.worker_executable = script.path;
  Running s(c);
  ASSERT_TRUE(s.started);
  const auto lines = [&] {
    std::ifstream in(starts);
    long n = 0;
    for (std::string line; std::getline(in, line);) ++n;
    return n;
  };
  ASSERT_EQ(lines(), 1);
  ASSERT_EQ(std::remove(gate.c_str()), 0);
  ::kill(s.server.pool().worker_pids().at(0), SIGKILL);
  // The idle check sees the death, and its replacement fails; later retries come once a second.
  const std::string series = "armplan_worker_restarts_total{reason=\"spawn_failed\"}";
  const auto until = seconds_from_now(10 * slowdown());
  while (lines() < 3 && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_GE(lines(), 3) << "a replacement and its retry were started";
  // Counted as each start ends: the same figure on both sides of reading the starts, or try again.
  long failed = -1, counted = -2;
  for (int attempt = 0; attempt < 50 && counted != failed; ++attempt) {
    const long before = metric_value(metrics_with(s, {}), series);
    failed = lines() - 1;  // the first start succeeded
    const long after = metric_value(metrics_with(s, {}), series);
    counted = before == after ? after : -2;
    if (counted != failed) std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
  EXPECT_EQ(counted, failed) << "every failed start is counted once";
  EXPECT_NE(metrics_with(s, {}).find("armplan_worker_restarts_total{reason=\"crashed\"} 1\n"), std::string::npos);
}

// The config of a one-worker server whose workers are `script`, with a 500 ms drain timeout.
ServerConfig scripted_config(const ScriptedWorker& script) {
  ServerConfig c = test_config(1, 4);
  c.worker_executable = script.path;
  c.drain_timeout_ms = 500;
  return c;
}

// Whether the file appears within 10 s (more under the sanitizers).
bool file_appears(const std::string& path) {
  const auto until = seconds_from_now(10 * slowdown());
  while (!std::ifstream(path) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  return static_cast<bool>(std::ifstream(path));
}

// Shuts the server down; how long it took, s, and whether it drained.
std::pair<double, bool> timed_shutdown(Running& s) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool drained = s.server.shutdown();
  return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), drained};
}

// Nothing is solved while a start hangs: the sanitizers' slowdown does not apply, and a bound past
// the start's timeout (10 s) could not tell.
double hung_start_shutdown_bound_s() { return std::min(0.5 + 2.0 * slowdown(), 5.0); }

// Noted in an earlier stop: a worker start that hung (a replacement that never says hello) held
// the server's shutdown for the whole start timeout (10 s). stop() ends such a start at once.
TEST(Server, AShutdownDoesNotWaitForAWorkerThatHangsAsItStarts) {
  const ScriptedWorker script("[ -e \"$here/gate\" ] || { : > \"$here/hanging\"; exec sleep 60; }");
  const std::string gate = script.dir + "/gate", hanging = script.dir + "/hanging";
  std::ofstream(gate).put('1');
  Running s(scripted_config(script));
  ASSERT_TRUE(s.started);
  ASSERT_EQ(std::remove(gate.c_str()), 0);
  ::kill(s.server.pool().worker_pids().at(0), SIGKILL);
  ASSERT_TRUE(file_appears(hanging)) << "the replacement is starting, and hangs";
  const auto [took_s, drained] = timed_shutdown(s);
  EXPECT_TRUE(drained) << "no plan was running";
  EXPECT_LT(took_s, hung_start_shutdown_bound_s()) << "the drain timeout is 500 ms; the start's timeout 10 s";
}

// The same with a plan waiting for that start: at the drain's end (abort_running) the start is
// killed and the plan answered 503 shutting_down, instead of both waiting for the start's timeout.
TEST(Server, APlanWaitingForAWorkerThatHangsAsItStartsIsAnsweredAtTheDrainsEnd) {
  // With the gate a worker starts; with "fail" it exits at once; otherwise it hangs.
  const ScriptedWorker script(
      "[ -e \"$here/gate\" ] || { [ -e \"$here/fail\" ] && exit 3; : > \"$here/hanging\"; exec sleep 60; }");
  const std::string gate = script.dir + "/gate", fail = script.dir + "/fail", hanging = script.dir + "/hanging";
  std::ofstream(gate).put('1');
  std::ofstream(fail).put('1');
  Running s(scripted_config(script));
  ASSERT_TRUE(s.started);
  ASSERT_EQ(std::remove(gate.c_str()), 0);
  ::kill(s.server.pool().worker_pids().at(0), SIGKILL);
  // Its replacement fails, and so does the immediate retry; the next one is a second away.
  const std::string failed_twice = "armplan_worker_restarts_total{reason=\"spawn_failed\"} 2\n";
  ASSERT_NE(metrics_with(s, {failed_twice}).find(failed_twice), std::string::npos);
  ASSERT_EQ(std::remove(fail.c_str()), 0);
  // The plan takes the empty slot, and its own start hangs.
  auto answer = std::async(std::launch::async, [&] { return s.post(example("seed-direct.json")); });
  ASSERT_TRUE(file_appears(hanging)) << "a start hangs";
  EXPECT_EQ(s.server.pool().queue_depth(), 0) << "the plan is not queued: it waits for its own start";
  const auto [took_s, drained] = timed_shutdown(s);
  EXPECT_FALSE(drained) << "not drained: the plan was stopped";
  EXPECT_LT(took_s, hung_start_shutdown_bound_s()) << "the drain timeout is 500 ms; the start's timeout 10 s";
  ASSERT_EQ(answer.wait_for(std::chrono::seconds(5)), std::future_status::ready);
  expect_error(answer.get(), 503, "shutting_down");
}

// A worker that died while idle used to stay a zombie that /readyz counted alive, and the next
// plan sent to it got a 500. Now it is reaped and replaced within a moment, and a plan sent right
// after such a death is planned by the replacement.
TEST(Server, AWorkerThatDiesIdleIsReplacedAndCostsNoRequest) {
  Running s(test_config(1, 4));
  const pid_t first = s.server.pool().worker_pids().at(0);
  ASSERT_GT(first, 0);
  ::kill(first, SIGKILL);
  // Nothing is sent: the pool notices by itself.
  const auto until = seconds_from_now(5 * slowdown());
  while ((process_exists(first) || s.server.pool().worker_pids().at(0) <= 0) &&
         std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_FALSE(process_exists(first)) << "the dead worker was not reaped";
  const pid_t second = s.server.pool().worker_pids().at(0);
  EXPECT_NE(second, first);
  ASSERT_GT(second, 0);
  EXPECT_FALSE(process_ended(second));
  const httplib::Result ready = s.client().Get("/readyz");
  ASSERT_TRUE(ready);
  EXPECT_EQ(ready->status, 200);
  EXPECT_EQ(body_of(ready).value("workers_alive", 0), 1);

  // A plan right after the next death: whether or not an idle check has seen it yet (the pool
  // test below makes sure none has), the plan is planned.
  ::kill(second, SIGKILL);
  const json request = example("seed-direct.json");
  expect_plan_holds(request, s.post(request));
  EXPECT_FALSE(process_exists(second));
  const std::string text = metrics_with(s, {"armplan_worker_restarts_total{reason=\"crashed\"} 2\n"});
  EXPECT_NE(text.find("armplan_worker_restarts_total{reason=\"crashed\"} 2\n"), std::string::npos) << text;
  EXPECT_NE(text.find("armplan_workers_alive 1\n"), std::string::npos) << text;
  EXPECT_EQ(text.find("status=\"500\""), std::string::npos) << text;
}

// The same at the pool, with idle checks out of the way: a job whose worker turns out dead before
// it took the job goes to the worker's replacement instead of being answered 500.
TEST(WorkerPool, AJobForAWorkerThatDiedBeforeItTookItGoesToItsReplacement) {
  PoolConfig config;
  config.worker_executable = ARMPLAN_WORKER_PATH;
  config.idle_check_interval = std::chrono::hours(1);
  // Not recycled after the plan (the sanitizers' shadow memory is above any limit), which would
  // leave the slot to its dispatcher to fill just after the answer.
  config.worker_memory_limit_bytes = 0;
  Metrics metrics;
  WorkerPool pool(config, metrics);
  std::string error;
  ASSERT_TRUE(pool.start(error)) << error;
  const pid_t dead = pool.worker_pids().at(0);
  ::kill(dead, SIGKILL);
  const auto until = seconds_from_now(5 * slowdown());
  while (!process_ended(dead) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(process_ended(dead));
  auto job = std::make_shared<PlanJob>();
  job->body = example("seed-direct.json").dump();
  job->request_id = "after-a-death";
  job->method = "direct";
  job->admitted_at = Clock::now();
  job->deadline = job->admitted_at + std::chrono::seconds(60);
  ASSERT_EQ(pool.submit(job), WorkerPool::Admission::accepted);
  const JobAnswer answer = pool.wait(job);
  EXPECT_EQ(answer.http_status, 200) << answer.body.substr(0, 300);
  EXPECT_TRUE(answer.reached_worker);
  EXPECT_NE(pool.worker_pids().at(0), dead);
  EXPECT_FALSE(process_exists(dead));
  EXPECT_EQ(pool.alive(), 1);
}

std::shared_ptr<PlanJob> pool_job(const json& request, const std::string& request_id) {
  auto job = std::make_shared<PlanJob>();
  job->body = request.dump();
  job->request_id = request_id;
  job->method = request.value("method", "");
  job->admitted_at = Clock::now();
  job->deadline = job->admitted_at + std::chrono::seconds(120);
  return job;
}

// A plan whose worker had died waits for its replacement's start, but only until its own time
// limit: a worker slow to say it is ready (10 s of start-up allowed) used to hold the answer for
// the whole start.
TEST(WorkerPool, AStartAPlanWaitsForEndsAtThePlansDeadline) {
  const ScriptedWorker script("[ -e \"$here/slow\" ] && sleep 5");
  PoolConfig config;
  config.worker_executable = script.path;
  config.idle_check_interval = std::chrono::hours(1);  // no idle check starts the replacement first
  Metrics metrics;
  WorkerPool pool(config, metrics);
  std::string error;
  ASSERT_TRUE(pool.start(error)) << error;
  std::ofstream(script.dir + "/slow").put('1');
  const pid_t dead = pool.worker_pids().at(0);
  ::kill(dead, SIGKILL);
  const auto until = seconds_from_now(5 * slowdown());
  while (!process_ended(dead) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  auto job = pool_job(example("seed-direct.json"), "behind-a-slow-start");
  job->deadline = job->admitted_at + std::chrono::seconds(1);
  const auto t0 = Clock::now();
  ASSERT_EQ(pool.submit(job), WorkerPool::Admission::accepted);
  const JobAnswer answer = pool.wait(job);
  const double elapsed_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  EXPECT_EQ(answer.http_status, 504) << answer.body.substr(0, 300);
  EXPECT_LE(elapsed_ms, 1000 + 50 + (slowdown() > 1 ? 500 : 100));
  pool.stop();
}

// A job that finds nothing waiting and a worker idle skips the queue and is planned on its
// submitter's thread; the others wait for a dispatcher. Many submitters at once mix the two: every
// job gets its own answer once, and the pool ends idle, with every slot given back.
TEST(WorkerPool, JobsThatSkipTheQueueAndJobsThatWaitAreEachAnsweredOnce) {
  PoolConfig config;
  config.worker_executable = ARMPLAN_WORKER_PATH;
  config.workers = 2;
  config.idle_check_interval = std::chrono::milliseconds(1);  // idle checks among the claims
  Metrics metrics;
  WorkerPool pool(config, metrics);
  std::string error;
  ASSERT_TRUE(pool.start(error)) << error;
  const json request = example("seed-direct.json");
  constexpr int kThreads = 5, kJobsEach = 3;
  std::vector<std::future<std::vector<std::pair<std::string, JobAnswer>>>> threads;
  // All submit their first job at once: two find a worker idle, the others wait in the queue.
  std::mutex start_mutex;
  std::condition_variable start_changed;
  int ready = 0;
  bool go = false;
  for (int t = 0; t < kThreads; ++t)
    threads.push_back(std::async(std::launch::async, [&, t] {
      {
        std::unique_lock<std::mutex> lock(start_mutex);
        ++ready;
        start_changed.notify_all();
        start_changed.wait(lock, [&] { return go; });
      }
      std::vector<std::pair<std::string, JobAnswer>> answers;
      for (int i = 0; i < kJobsEach; ++i) {
        const std::string id = "job-" + std::to_string(t) + "-" + std::to_string(i);
        auto job = pool_job(request, id);
        if (pool.submit(job) != WorkerPool::Admission::accepted) {
          answers.emplace_back(id, JobAnswer{});
          continue;
        }
        answers.emplace_back(id, pool.wait(job));
      }
      return answers;
    }));
  {
    std::unique_lock<std::mutex> lock(start_mutex);
    start_changed.wait(lock, [&] { return ready == kThreads; });
    go = true;
    start_changed.notify_all();
  }
  int answered = 0;
  for (auto& f : threads)
    for (const auto& [id, answer] : f.get()) {
      ++answered;
      EXPECT_EQ(answer.http_status, 200) << id << ": " << answer.body.substr(0, 300);
      EXPECT_TRUE(answer.reached_worker) << id;
      EXPECT_EQ(json::parse(answer.body).value("request_id", ""), id);
    }
  EXPECT_EQ(answered, kThreads * kJobsEach);
  const long skipped = pool.jobs_skipped_queue();
  EXPECT_GT(skipped, 0) << "no job skipped the queue";
  EXPECT_LT(skipped, kThreads * kJobsEach) << "no job went through a dispatcher";
  // Idle: every job given its slot back (a slot kept would keep its job counted running).
  EXPECT_TRUE(pool.wait_idle(seconds_from_now(5 * slowdown())));
  EXPECT_EQ(pool.busy(), 0);
  EXPECT_EQ(pool.queue_depth(), 0);
  EXPECT_EQ(pool.alive(), 2);
  // And two more at once, after all that.
  auto a = pool_job(request, "after-1"), b = pool_job(request, "after-2");
  ASSERT_EQ(pool.submit(a), WorkerPool::Admission::accepted);
  auto other = std::async(std::launch::async, [&] {
    EXPECT_EQ(pool.submit(b), WorkerPool::Admission::accepted);
    return pool.wait(b);
  });
  EXPECT_EQ(pool.wait(a).http_status, 200);
  EXPECT_EQ(other.get().http_status, 200);
}

// stop() while a job that skipped the queue is being planned on its submitter's thread waits for
// that plan, as it does for a dispatcher's (it used to close the worker's channel under it: a 500).
TEST(WorkerPool, StopWaitsForAJobPlannedOnItsSubmittersThread) {
  PoolConfig config;
  config.worker_executable = ARMPLAN_WORKER_PATH;
  Metrics metrics;
  WorkerPool pool(config, metrics);
  std::string error;
  ASSERT_TRUE(pool.start(error)) << error;
  auto job = pool_job(example("seed-mpc.json"), "in-flight");
  auto answer = std::async(std::launch::async, [&] {
    EXPECT_EQ(pool.submit(job), WorkerPool::Admission::accepted);
    return pool.wait(job);
  });
  const auto until = seconds_from_now(60);
  while (pool.busy() == 0 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_EQ(pool.busy(), 1) << "the worker never took the job";
  pool.stop();
  const JobAnswer a = answer.get();
  EXPECT_EQ(pool.jobs_skipped_queue(), 1) << "the job did not skip the queue";
  EXPECT_EQ(a.http_status, 200) << a.body.substr(0, 300);
  EXPECT_TRUE(a.reached_worker);
  EXPECT_EQ(pool.alive(), 0);
}

// Metadata from a worker with a member of the wrong type used to throw inside a dispatcher thread,
// which ended the whole server (std::terminate). Now a malformed answer is that worker's failure:
// its request gets a JSON 500, the worker is replaced, and the server goes on serving.
TEST(Server, AMalformedWorkerAnswerIsA500AndTheServerGoesOn) {
  ServerConfig c = test_config(1, 4);
  c.worker_executable = ARMPLAN_MALFORMED_WORKER_PATH;
  Running s(c);
  const json request = example("seed-direct.json");
  const std::vector<std::string> kinds = {"malformed-status-string", "malformed-code-number",
                                          "malformed-not-json"};
  // The replacement of a failed worker is started just after the answer (by the slot's dispatcher).
  auto worker_other_than = [&](pid_t old) {
    const auto until = seconds_from_now(10 * slowdown());
    pid_t now = s.server.pool().worker_pids().at(0);
    while ((now <= 0 || now == old) && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      now = s.server.pool().worker_pids().at(0);
    }
    return now;
  };
  for (const std::string& id : kinds) {
    const pid_t worker = worker_other_than(-1);
    const httplib::Result r = s.post(request, {{"X-Request-Id", id}});
    expect_error(r, 500, "internal_error");
    EXPECT_EQ(body_of(r).value("request_id", ""), id);
    EXPECT_NE(worker_other_than(worker), worker) << id << ": the broken worker was not replaced";
  }
  const httplib::Result fine = s.post(request, {{"X-Request-Id", "well-formed"}});
  ASSERT_TRUE(fine);
  EXPECT_EQ(fine->status, 200);
  EXPECT_TRUE(body_of(fine).value("fake_worker", false));
  const httplib::Result health = s.client().Get("/healthz");
  ASSERT_TRUE(health);
  EXPECT_EQ(health->status, 200);
  const std::string text = metrics_with(s, {"armplan_worker_restarts_total{reason=\"bad_answer\"} 3\n"});
  EXPECT_NE(text.find("armplan_worker_restarts_total{reason=\"bad_answer\"} 3\n"), std::string::npos) << text;
  EXPECT_NE(text.find("armplan_workers_alive 1\n"), std::string::npos) << text;
}

// Found by an independent review: a plan running at the drain's deadline held the shutdown until
// it ended (--drain-timeout-ms 1000, a 6 s plan: 5.6 s). It is stopped there and answered 503.
TEST(Server, ADrainEndsAtItsTimeoutStoppingThePlansStillRunning) {
  ServerConfig c = test_config(2, 8);
  c.drain_timeout_ms = 500;
  Running s(c);
  const json request = endless_mpc(60000);
  std::vector<std::future<httplib::Result>> answers;
  // A heavy plan: one runs (the other worker is reserved for light ones), one waits.
  for (int i = 0; i < 2; ++i) answers.push_back(std::async(std::launch::async, [&] { return s.post(request); }));
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!(s.server.pool().busy() == 1 && s.server.pool().queue_depth() == 1) && std::chrono::steady_clock::now() < until &&
         !std::any_of(answers.begin(), answers.end(), [](auto& f) { return f.wait_for(std::chrono::seconds(0)) == std::future_status::ready; }))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (s.server.pool().busy() != 1)
    for (auto& f : answers) {
      const httplib::Result r = f.get();
      ADD_FAILURE() << (r ? std::to_string(r->status) + " " + r->body.substr(0, 400) : std::string("no answer"));
    }
  ASSERT_EQ(s.server.pool().busy(), 1);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(s.server.shutdown()) << "not drained: plans were stopped";
  const double took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(took_s, 0.5 + 1.5 * slowdown()) << "the drain timeout is 500 ms";
  for (auto& f : answers) expect_error(f.get(), 503, "shutting_down");
}

// Found by an independent review: a client that wrote 66 plans and closed its sockets at once
// had 30 of them planned to completion while an honest client's 1 s plans got 504 for ~5 s. A
// queued plan whose client has gone is dropped before a worker takes it.
TEST(Server, PlansOfClientsThatLeftAreNotPlanned) {
  ServerConfig c = test_config(1, 16);
  c.reserved_workers = 0;
  c.heavy_work = 1e18;  // every plan light: one lane, one queue
  Running s(c);
  // The ten must all be queued before the running plan ends (the sanitizers parse slowly), and
  // outlast it there: without the drop, the honest plan would wait for the first of them.
  const double busy_ms = slowdown() > 1 ? 10000 : 2000, left_ms = busy_ms + (slowdown() > 1 ? 10000 : 6000);
  auto busy_plan = std::async(std::launch::async, [&] { return s.post(endless_mpc(busy_ms)); });
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (s.server.pool().busy() < 1 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(s.server.pool().busy(), 1);
  // Ten plans that only their time limit ends, their clients gone as soon as the server has them.
  const std::string body = endless_mpc(left_ms).dump();
  std::vector<int> left;
  for (int i = 0; i < 10; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_port = htons(static_cast<uint16_t>(s.server.port()));
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    const std::string request = "POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\nContent-Length: " +
                                std::to_string(body.size()) + "\r\n\r\n" + body;
    ASSERT_EQ(::send(fd, request.data(), request.size(), MSG_NOSIGNAL), static_cast<ssize_t>(request.size()));
    left.push_back(fd);
  }
  while (s.server.pool().queue_depth() < 10 && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(s.server.pool().queue_depth(), 10);
  for (const int fd : left) ::close(fd);
  // An honest plan behind them is answered once the running plan ends, not after ten more.
  const auto t0 = std::chrono::steady_clock::now();
  json honest = example("seed-direct.json");
  honest["solver"]["time_limit_ms"] = 30000;
  const httplib::Result answer = s.post(honest);
  const double waited_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  expect_plan_holds(honest, answer);
  EXPECT_LT(waited_s, busy_ms / 1000.0 + 3.0 * std::min(slowdown(), 2.0)) << "the honest plan waited behind plans nobody would read";
  busy_plan.get();
  const std::string m = metrics_with(s, {"armplan_plans_abandoned_total 10\n"});
  EXPECT_NE(m.find("armplan_plans_abandoned_total 10\n"), std::string::npos) << m;
}

TEST(Server, ShutdownDrainsWhatIsInFlight) {
  Running s(test_config(2, 8));
  const json request = example("seed-mpc.json");
  std::vector<std::future<httplib::Result>> answers;
  for (int i = 0; i < 4; ++i) answers.push_back(std::async(std::launch::async, [&] { return s.post(request); }));
  // Shut down once all four are in the server's hands (two solving, two queued): a fixed sleep is
  // not enough under the sanitizers, where the listener may not have accepted them yet.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (!(s.server.pool().busy() == 2 && s.server.pool().queue_depth() == 2) && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(s.server.pool().queue_depth(), 2);
  auto stopping = std::async(std::launch::async, [&] { return s.server.shutdown(); });
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_TRUE(s.server.draining());
  // The listener stays open while plans are in flight and until no request has arrived for the
  // accept quiet period (250 ms): both of these are answered, the plan refused cleanly.
  const httplib::Result ready = s.client().Get("/readyz");
  ASSERT_TRUE(ready) << "a drain closed the listener with plans in flight";
  EXPECT_EQ(ready->status, 503);
  EXPECT_EQ(body_of(ready).value("draining", false), true);
  const httplib::Result late = s.post(request);
  ASSERT_TRUE(late) << "a drain closed the listener within its quiet period";
  expect_error(late, 503, "shutting_down");
  EXPECT_EQ(late->get_header_value("Retry-After"), "1");
  for (auto& f : answers) expect_plan_holds(request, f.get());
  EXPECT_TRUE(stopping.get());
}

}  // namespace
}  // namespace armplan::server
