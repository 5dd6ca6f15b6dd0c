// armplan::Client against a scripted cpp-httplib server on an ephemeral port: parsing of plans and
// error bodies, the retry policy (what is retried, how long it waits, when it gives up), request ids,
// timeouts and concurrent use.

#include <gtest/gtest.h>
#include <signal.h>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <functional>
#include <chrono>
#include <iostream>
#include <limits>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "armplan/api/api.hpp"
#include "armplan/client/client.hpp"
#include "attempt_watch.hpp"
#include "bounded_http.hpp"
#include "client/scripted_server.hpp"
#include "client/tls_server.hpp"
#include "common/process_memory.hpp"
#include "common/catalogue.hpp"

namespace armplan {
namespace {

using nlohmann::json;
using testing::Canned;
using testing::ScriptedServer;
using testing::RawServer;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

// A small but complete direct plan (2 steps, 3 joints), as the solver would report it.
PlanResult synthetic_plan() {
  PlanResult r;
  r.method = Method::direct;
  r.status = PlanStatus::optimal;
  r.ipopt_status = "Solve_Succeeded";
  r.steps = 2;
  r.dt_s = 0.2;
  r.controls_rad_s = {{0.1, 0.2, 0.3}, {0.0, -0.1, 0.05}};
  r.joints_rad = {{0.0, -0.5, -1.0}, {0.02, -0.46, -0.94}, {0.02, -0.48, -0.93}};
  r.end_effector_m = {{0.5, 0.0, 1.0}, {0.52, 0.01, 0.99}, {0.55, 0.05, 1.0}};
  r.distance_to_target_m = {0.05, 0.04, 0.001};
  r.final_distance_m = 0.001;
  r.min_clearance_m = 0.25;
  r.min_clearance_at = ClearanceLocation{1, 0.5, 3, 0};
  r.substeps = 4;
  r.cost = 1.2345;
  r.iterations = 17;
  r.solve_ms = 3.5;
  r.total_ms = 4.25;
  StartReport s;
  s.name = "zero_controls";
  s.status = PlanStatus::optimal;
  s.ipopt_status = "Solve_Succeeded";
  s.iterations = 17;
  s.cost = 1.2345;
  s.solve_ms = 3.5;
  r.starts = {s};
  r.chosen_start = 0;
  return r;
}

// The problem the synthetic plan answers: its arm and collision setting are part of the 200 body.
Problem synthetic_problem() {
  Problem p;
  p.arm = puma560_arm();
  return p;
}

// The service's 200 body: api's plus request_id and timing.queue_ms.
std::string plan_body(const std::string& request_id = "srv-1", double queue_ms = 12.5) {
  json body = api::serialize_plan(synthetic_plan(), synthetic_problem());
  body["request_id"] = request_id;
  body["timing"]["queue_ms"] = queue_ms;
  return body.dump();
}

std::string error_body(api::ErrorCode code, const std::string& field = {}, json details = json::object(),
                       const std::string& request_id = "srv-err", const std::string& message = "scripted") {
  json body = api::error_body(api::make_error(code, message, field, std::move(details)));
  if (!request_id.empty()) body["request_id"] = request_id;
  return body.dump();
}

Canned status(api::ErrorCode code, std::map<std::string, std::string> headers = {}, const std::string& message = "scripted") {
  Canned c;
  c.status = api::http_status(code);
  c.body = error_body(code, {}, json::object(), "srv-err", message);
  c.headers = std::move(headers);
  return c;
}

Canned ok() { return testing::respond(200, plan_body()); }

ClientOptions fast(const std::string& url) {
  ClientOptions o;
  o.base_url = url;
  o.backoff_initial_ms = 10;
  o.backoff_max_ms = 40;
  o.connect_timeout_ms = 500;
  o.read_timeout_ms = 5000;
  o.jitter_seed = 42;
  return o;
}

// The seed as a caller sends it: the catalogue's time limit is beyond the contract's (for sanitizer runs).
PlanRequest seed() {
  PlanRequest r = armplan::testing::seed_request(Method::direct);
  r.solver.time_limit_ms = std::min(r.solver.time_limit_ms, api::limits::kMaxTimeLimitMs);
  return r;
}

std::string seed_body() { return api::dump_json(api::serialize_plan_request(seed())); }

// ------------------------------------------------------------------------------------------ 200

TEST(Client, ParsesAPlanAndSendsTheSerialisedRequest) {
  ScriptedServer server({ok()});
  Client client(fast(server.url()));
  const PlanRequest request = seed();
  const ClientResult<PlanReply> reply = client.plan(request);
  ASSERT_TRUE(reply.has_value()) << client_error_body(reply.error()).dump();
  EXPECT_EQ(reply->http_status, 200);
  EXPECT_EQ(reply->attempts, 1);
  EXPECT_EQ(reply->request_id, "srv-1");  // the body's, over the header's
  EXPECT_EQ(reply->queue_ms, 12.5);
  EXPECT_GT(reply->round_trip_ms, 0.0);
  EXPECT_GE(reply->total_ms, reply->round_trip_ms);
  const PlanResult expected = synthetic_plan();
  EXPECT_EQ(reply->result.status, PlanStatus::optimal);
  EXPECT_EQ(reply->result.steps, 2);
  EXPECT_EQ(reply->result.joints_rad, expected.joints_rad);
  EXPECT_EQ(reply->result.cost, expected.cost);
  EXPECT_EQ(reply->result.min_clearance_m, expected.min_clearance_m);
  EXPECT_EQ(reply->result.starts.size(), 1u);
  EXPECT_EQ(api::serialize_plan(reply->result, synthetic_problem()), api::serialize_plan(expected, synthetic_problem()));

  const std::vector<testing::Received> got = server.received();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].method, "POST");
  EXPECT_EQ(got[0].path, "/v1/plan");
  EXPECT_EQ(got[0].content_type, "application/json");
  EXPECT_FALSE(got[0].request_id.empty());
  // What went over the wire is the request, exactly.
  const api::Expected<PlanRequest> sent = api::parse_plan_request(got[0].body);
  ASSERT_TRUE(sent.has_value()) << sent.error().message << " at " << sent.error().field << ": " << got[0].body;
  EXPECT_EQ(api::serialize_plan_request(*sent), api::serialize_plan_request(request));
}

TEST(Client, WithoutABodyIdTheHeaderIdIsReported) {
  json body = json::parse(plan_body());
  body.erase("request_id");
  body["timing"].erase("queue_ms");
  ScriptedServer server({testing::respond(200, body.dump())});
  Client client(fast(server.url()));
  const ClientResult<PlanReply> reply = client.plan(seed(), "caller-id-7");
  ASSERT_TRUE(reply.has_value()) << client_error_body(reply.error()).dump();
  EXPECT_EQ(reply->request_id, "caller-id-7");
  EXPECT_EQ(reply->queue_ms, 0.0);
  EXPECT_EQ(server.received().at(0).request_id, "caller-id-7");
}

TEST(Client, A200ThatIsNotAPlanIsAnInvalidResponse) {
  json extra = json::parse(plan_body());
  extra["colour"] = "blue";
  for (const std::string& body : {std::string("<html>hello</html>"), std::string("{}"), extra.dump()}) {
    ScriptedServer server({testing::respond(200, body)});
    Client client(fast(server.url()));
    const ClientResult<PlanReply> reply = client.plan(seed());
    ASSERT_FALSE(reply.has_value()) << body;
    EXPECT_EQ(reply.error().code, kInvalidResponse);
    EXPECT_EQ(reply.error().http_status, 200);
    EXPECT_EQ(reply.error().attempts, 1);
    EXPECT_FALSE(reply.error().retriable);
    EXPECT_EQ(exit_code(reply.error()), api::kExitFailed);
    EXPECT_EQ(server.count(), 1u);
  }
}

// ------------------------------------------------------------------------------------------ errors

TEST(Client, EveryErrorCodeIsParsedWithItsStatusAndField) {
  for (const api::ErrorCodeInfo& info : api::kErrorCodes) {
    SCOPED_TRACE(std::string(info.name));
    const json details = {{"rule", "scripted"}, {"limit", 3}};
    ScriptedServer server({testing::respond(info.http_status, error_body(info.code, "/obstacles/1/radius", details, "srv-e"))});
    ClientOptions options = fast(server.url());
    options.max_attempts = 1;  // 429 and 503 would be retried otherwise
    Client client(options);
    const ClientResult<PlanReply> reply = client.plan(seed());
    ASSERT_FALSE(reply.has_value());
    const ClientError& e = reply.error();
    EXPECT_EQ(e.code, info.name);
    EXPECT_EQ(e.http_status, info.http_status);
    EXPECT_EQ(e.field, "/obstacles/1/radius");
    EXPECT_EQ(e.message, "scripted");
    EXPECT_EQ(e.details, details);
    EXPECT_EQ(e.request_id, "srv-e");
    EXPECT_EQ(e.attempts, 1);
    EXPECT_EQ(e.retriable, info.http_status == 429 || info.http_status == 503);
    EXPECT_EQ(exit_code(e), info.exit_code);
  }
}

TEST(Client, AnErrorWithoutFieldOrRequestIdIsParsed) {
  ScriptedServer server({testing::respond(422, error_body(api::ErrorCode::infeasible, {}, {{"ipopt_status", "Infeasible_Problem_Detected"}}, ""))});
  Client client(fast(server.url()));
  const ClientResult<PlanReply> reply = client.plan(seed(), "mine");
  ASSERT_FALSE(reply.has_value());
  EXPECT_EQ(reply.error().code, "infeasible");
  EXPECT_EQ(reply.error().field, "");
  EXPECT_EQ(reply.error().request_id, "mine");  // from the echoed header
  EXPECT_EQ(reply.error().details.at("ipopt_status"), "Infeasible_Problem_Detected");
}

TEST(Client, ANonContractErrorBodyIsAnInvalidResponse) {
  ScriptedServer server({Canned{500, "<html>Internal Server Error</html>", {}, 0, true, "text/html"}});
  Client client(fast(server.url()));
  const ClientResult<PlanReply> reply = client.plan(seed());
  ASSERT_FALSE(reply.has_value());
  EXPECT_EQ(reply.error().code, kInvalidResponse);
  EXPECT_EQ(reply.error().http_status, 500);
  EXPECT_FALSE(reply.error().retriable);
  EXPECT_EQ(reply.error().details.at("body"), "<html>Internal Server Error</html>");
  EXPECT_EQ(server.count(), 1u);
}

// ------------------------------------------------------------------------------------------ retries

TEST(Client, RetryAfterIsHonouredThenThePlanArrives) {
  ScriptedServer server({status(api::ErrorCode::overloaded, {{"Retry-After", "1"}}), ok()});
  ClientOptions options = fast(server.url());
  options.backoff_max_ms = 5000;  // backoff_initial_ms 10: only Retry-After can explain a wait of 1 s
  Client patient(options);
  const Clock::time_point start = Clock::now();
  const ClientResult<PlanReply> reply = patient.plan(seed());
  const double elapsed = ms_since(start);
  ASSERT_TRUE(reply.has_value()) << client_error_body(reply.error()).dump();
  EXPECT_EQ(reply->attempts, 2);
  EXPECT_GE(elapsed, 990.0);
  EXPECT_GE(reply->total_ms, 990.0);
  EXPECT_LT(reply->round_trip_ms, 990.0);  // the successful attempt alone
  const auto got = server.received();
  ASSERT_EQ(got.size(), 2u);
  const double gap_ms = std::chrono::duration<double, std::milli>(got[1].at - got[0].at).count();
  EXPECT_GE(gap_ms, 990.0);
}

TEST(Client, RetryAfterBeyondTheBackoffCapGivesUpAtOnce) {
  ScriptedServer server({status(api::ErrorCode::overloaded, {{"Retry-After", "30"}}), ok()});
  Client client(fast(server.url()));  // backoff_max_ms 40
  const Clock::time_point start = Clock::now();
  const ClientResult<PlanReply> reply = client.plan(seed());
  ASSERT_FALSE(reply.has_value());
  EXPECT_LT(ms_since(start), 5000.0);
  EXPECT_EQ(reply.error().code, "overloaded");
  EXPECT_EQ(reply.error().http_status, 429);
  EXPECT_EQ(reply.error().attempts, 1);
  EXPECT_TRUE(reply.error().retriable);
  EXPECT_EQ(reply.error().retry_after_s, 30);
  EXPECT_EQ(server.count(), 1u);
}

TEST(Client, UnavailableGivesUpAfterMaxAttemptsWithTheLastError) {
  ScriptedServer server({status(api::ErrorCode::shutting_down, {}, "first"), status(api::ErrorCode::shutting_down, {}, "second"),
                         status(api::ErrorCode::shutting_down, {}, "third"), status(api::ErrorCode::shutting_down, {}, "fourth"),
                         ok()});
  Client client(fast(server.url()));
  const ClientResult<PlanReply> reply = client.plan(seed());
  ASSERT_FALSE(reply.has_value());
  EXPECT_EQ(reply.error().code, "shutting_down");
  EXPECT_EQ(reply.error().http_status, 503);
  EXPECT_EQ(reply.error().message, "fourth");
  EXPECT_EQ(reply.error().attempts, 4);
  EXPECT_TRUE(reply.error().retriable);
  EXPECT_EQ(server.count(), 4u);
}

// A proxy in front of the service (nginx) answers 502 with its own HTML when it reached no replica.
TEST(Client, AProxys502IsRetriedThenThePlanArrives) {
  Canned bad_gateway = testing::respond(502, "<html><body>502 Bad Gateway</body></html>");
  bad_gateway.content_type = "text/html";
  ScriptedServer server({bad_gateway, ok()});
  Client client(fast(server.url()));
  const ClientResult<PlanReply> reply = client.plan(seed());
  ASSERT_TRUE(reply.has_value()) << reply.error().message;
  EXPECT_EQ(reply.value().attempts, 2);
  EXPECT_EQ(server.count(), 2u);
}

TEST(Client, OtherStatusesAreNeverRetried) {
  for (const api::ErrorCode code : {api::ErrorCode::invalid_request, api::ErrorCode::invalid_json,
                                    api::ErrorCode::infeasible, api::ErrorCode::start_in_collision,
                                    api::ErrorCode::time_limit_exceeded, api::ErrorCode::internal_error,
                                    api::ErrorCode::body_too_large, api::ErrorCode::not_found}) {
    SCOPED_TRACE(std::string(api::to_string(code)));
    ScriptedServer server({status(code), ok()});
    Client client(fast(server.url()));
    const ClientResult<PlanReply> reply = client.plan(seed());
    ASSERT_FALSE(reply.has_value());
    EXPECT_EQ(reply.error().code, api::to_string(code));
    EXPECT_EQ(reply.error().attempts, 1);
    EXPECT_FALSE(reply.error().retriable);
    EXPECT_EQ(server.count(), 1u);
  }
}

TEST(Client, EveryAttemptCarriesTheSameRequestId) {
  ScriptedServer server({status(api::ErrorCode::overloaded), status(api::ErrorCode::shutting_down), ok()});
  ClientOptions options = fast(server.url());
  options.request_id_prefix = "load-";
  Client client(options);
  const ClientResult<PlanReply> reply = client.plan(seed());
  ASSERT_TRUE(reply.has_value()) << client_error_body(reply.error()).dump();
  EXPECT_EQ(reply->attempts, 3);
  const auto got = server.received();
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0].request_id.rfind("load-", 0), 0u) << got[0].request_id;
  EXPECT_EQ(got[0].request_id.size(), 5u + 16u);
  EXPECT_EQ(got[1].request_id, got[0].request_id);
  EXPECT_EQ(got[2].request_id, got[0].request_id);
  EXPECT_EQ(got[2].body, got[0].body);

  // The next call gets a new id.
  server.set_script({ok()});
  ASSERT_TRUE(client.plan(seed()).has_value());
  EXPECT_NE(server.received().back().request_id, got[0].request_id);
}

TEST(Client, ConnectionRefusedIsATransportErrorAfterMaxAttempts) {
  ClientOptions options = fast("http://127.0.0.1:" + std::to_string(testing::unused_port()));
  options.max_attempts = 3;
  Client client(options);
  const ClientResult<PlanReply> reply = client.plan(seed(), "refused-1");
  ASSERT_FALSE(reply.has_value());
  const ClientError& e = reply.error();
  EXPECT_EQ(e.code, kTransportError);
  EXPECT_EQ(e.http_status, 0);
  EXPECT_EQ(e.attempts, 3);
  EXPECT_TRUE(e.retriable);
  EXPECT_EQ(e.request_id, "refused-1");
  EXPECT_EQ(e.details.at("reason"), "connection") << e.details.dump();
  EXPECT_EQ(exit_code(e), api::kExitFailed);
  const json body = client_error_body(e);
  EXPECT_EQ(body.at("error").at("code"), "transport_error");
  EXPECT_EQ(body.at("request_id"), "refused-1");
}

TEST(Client, AHangUpWithoutResponseIsRetried) {
  testing::HangUpServer server;
  ClientOptions options = fast("http://127.0.0.1:" + std::to_string(server.port()));
  Client client(options);
  const ClientResult<PlanReply> reply = client.plan(seed());
  ASSERT_FALSE(reply.has_value());
  EXPECT_EQ(reply.error().code, kTransportError);
  EXPECT_EQ(reply.error().attempts, 4);
  EXPECT_TRUE(reply.error().retriable);
  EXPECT_EQ(server.hang_ups(), 4);
}

TEST(Client, AReadTimeoutIsReportedAndNotRetried) {
  Canned slow = ok();
  slow.delay_ms = 1500;
  ScriptedServer server({slow});
  ClientOptions options = fast(server.url());
  options.read_timeout_ms = 300;
  Client client(options);
  const Clock::time_point start = Clock::now();
  const ClientResult<PlanReply> reply = client.plan(seed());
  const double elapsed = ms_since(start);
  ASSERT_FALSE(reply.has_value());
  EXPECT_EQ(reply.error().code, kTransportError);
  EXPECT_EQ(reply.error().details.at("reason"), "read_timeout") << reply.error().details.dump();
  EXPECT_EQ(reply.error().attempts, 1);
  EXPECT_FALSE(reply.error().retriable);
  // It gave up at its read timeout, not when the answer came.
  EXPECT_GE(elapsed, 290.0);
  EXPECT_LT(elapsed, static_cast<double>(slow.delay_ms));
  EXPECT_EQ(server.count(), 1u);
}

TEST(Client, AnOversizedBodyIsRefusedBeforeSending) {
  ScriptedServer server({ok()});
  Client client(fast(server.url()));
  const std::string body((1 << 20) + 1, ' ');
  const ClientResult<RawReply> raw = client.plan_body(body, "big-1");
  ASSERT_FALSE(raw.has_value());
  EXPECT_EQ(raw.error().code, "body_too_large");
  EXPECT_EQ(raw.error().http_status, 0);
  EXPECT_EQ(raw.error().attempts, 0);
  EXPECT_FALSE(raw.error().retriable);
  EXPECT_EQ(raw.error().request_id, "big-1");
  EXPECT_EQ(raw.error().details.at("actual_bytes"), (1 << 20) + 1);
  EXPECT_EQ(exit_code(raw.error()), api::kExitFailed);
  EXPECT_EQ(server.count(), 0u);
  // Exactly the limit goes out.
  EXPECT_TRUE(client.plan_body(std::string(1 << 20, ' ')).has_value());
  EXPECT_EQ(server.count(), 1u);
}

// A server that closes while the body is still being written would raise SIGPIPE, whose default
// action kills the process: this test would not finish.
TEST(Client, AServerClosingMidBodyDoesNotRaiseSigpipe) {
  testing::HangUpServer server;
  ClientOptions options = fast("http://127.0.0.1:" + std::to_string(server.port()));
  options.max_body_bytes = 0;
  options.max_attempts = 2;
  Client client(options);
  const ClientResult<RawReply> raw = client.plan_body(std::string(32 << 20, ' '));
  ASSERT_FALSE(raw.has_value());
  EXPECT_EQ(raw.error().code, kTransportError);
  EXPECT_EQ(raw.error().attempts, 2);
  sigset_t pending;
  sigemptyset(&pending);
  sigpending(&pending);
  EXPECT_EQ(sigismember(&pending, SIGPIPE), 0) << "a SIGPIPE was left pending";
}

// ------------------------------------------------------------------------------------------ response size

// A number of a trajectory at its longest in JSON: 17 significant digits, a sign and a 3-digit exponent.
constexpr double kLongestNumber = -1.2345678901234567e-300;

// The largest 200 body the contract admits (client.hpp, kMaxResponseBytes): an MPC run of the most
// steps, of a 7-joint arm with the longest chain and the most collision spheres, every start
// reported, every number at its longest.
std::string largest_plan_body() {
  constexpr int kJoints = api::limits::kMaxJoints;
  constexpr int kSteps = api::limits::kMaxMpcSteps;
  Problem problem;
  Arm& arm = problem.arm;
  arm.name = "custom";
  for (std::size_t t = 0; t < api::limits::kMaxChainTransforms; ++t) {
    ElementaryTransform e;
    const int joint = static_cast<int>(t);
    e.kind = joint < kJoints ? ElementaryTransform::Kind::rotation : ElementaryTransform::Kind::translation;
    e.axis = Axis::y;
    e.value_m = kLongestNumber;
    e.offset_rad = kLongestNumber;
    e.joint = joint < kJoints ? joint : -1;
    e.sign = -1.0;
    arm.chain.transforms.push_back(e);
  }
  arm.chain.joint_count = kJoints;
  for (std::size_t i = 0; i < api::limits::kMaxCollisionSpheres; ++i) {
    arm.collision_spheres.push_back(
        {static_cast<int>(api::limits::kMaxChainTransforms), Eigen::Vector3d::Constant(kLongestNumber), 12.345678901234567});
  }
  const std::vector<double> n_numbers(kJoints, kLongestNumber);
  arm.joint_min_rad = arm.joint_max_rad = arm.velocity_min_rad_s = arm.velocity_max_rad_s = n_numbers;
  problem.collision.substeps = api::limits::kMaxSubsteps;

  PlanResult r = synthetic_plan();
  r.method = Method::mpc;
  r.status = PlanStatus::step_limit;
  r.steps = kSteps;
  r.dt_s = kLongestNumber;
  r.controls_rad_s.assign(kSteps, n_numbers);
  r.joints_rad.assign(kSteps + 1, n_numbers);
  r.end_effector_m.assign(kSteps + 1, Eigen::Vector3d::Constant(kLongestNumber));
  r.distance_to_target_m.assign(kSteps + 1, kLongestNumber);
  r.step_iterations.assign(kSteps, api::limits::kMaxIterations);
  r.step_solve_ms.assign(kSteps, kLongestNumber);
  r.iterations = std::numeric_limits<int>::max();
  r.min_clearance_m = kLongestNumber;
  r.min_clearance_at = ClearanceLocation{kSteps - 1, 0.12345678901234567, 63, static_cast<int>(api::limits::kMaxObstacles) - 1};
  r.substeps = api::limits::kMaxSubsteps;
  StartReport start = r.starts.front();
  start.name = "straight_to_inverse_kinematics_solution_99";
  start.cost = start.solve_ms = kLongestNumber;
  r.starts.assign(api::limits::kMaxStarts, start);
  r.cost = r.solve_ms = r.total_ms = r.final_distance_m = kLongestNumber;
  json body = api::serialize_plan(r, problem);
  body["request_id"] = std::string(128, 'x');  // the longest the service echoes
  body["timing"]["queue_ms"] = kLongestNumber;
  return body.dump();
}

TEST(Client, TheLargestPlanFitsTheResponseLimit) {
  const std::string body = largest_plan_body();
  std::cout << "[ size     ] largest plan body " << body.size() << " bytes, limit " << kMaxResponseBytes << "\n";
  EXPECT_LT(body.size(), kMaxResponseBytes);
  // And it comes through as a plan with the default options.
  ScriptedServer server({testing::respond(200, body)});
  Client client(fast(server.url()));
  const ClientResult<PlanReply> reply = client.plan(seed());
  ASSERT_TRUE(reply.has_value()) << client_error_body(reply.error()).dump().substr(0, 500);
  EXPECT_EQ(reply->result.steps, api::limits::kMaxMpcSteps);
}

// Found by an independent review: cpp-httplib's client reads a response head without limit (the
// CLI at 324 MB after 3 s of endless header lines, 670 MB of one endless line, for ever on endless
// "100 Continue"s) and applies read_timeout_ms to each read (a byte a second held it past 80 s
// against 70 s). Now the attempt is cut once it passes max_response_bytes + 64 KiB, or its deadline.
// An endless status line crashed the CLI (SIGSEGV: cpp-httplib matches it with std::regex, whose
// recursion overflowed the stack) before the byte count could stop it: now a status line is cut at
// 1 KiB and a header line at 8 KiB by the client's own stream, as every byte is read.
TEST(Client, AResponseHeadThatDoesNotEndIsCutAtTheLimit) {
  const std::string block = [] {
    std::string b;
    for (int i = 0; i < 1000; ++i) b += "X-Flood: " + std::string(60, 'a') + "\r\n";
    return b;
  }();
  const std::string one_line(64 * 1024, 'a');
  const std::string continues = [] {
    std::string b;
    for (int i = 0; i < 1000; ++i) b += "HTTP/1.1 100 Continue\r\n\r\n";
    return b;
  }();
  struct Flood {
    const char* name;
    std::string head;
    const std::string* more;
    int limit_bytes;
  };
  for (const Flood& flood : {Flood{"status line", "HTTP/1.1 200 ", &one_line, 1024},
                             Flood{"header lines", "HTTP/1.1 200 OK\r\n", &block, 64 << 10},
                             Flood{"one header line", "HTTP/1.1 200 OK\r\nX-Long: ", &one_line, 8 << 10},
                             Flood{"100 Continue", "", &continues, 64 << 10}}) {
    SCOPED_TRACE(flood.name);
    RawServer server(flood.head, [&](int fd) {
      // Never blocked in send(): a client that closed with a full receive window leaves the
      // connection open at zero window, and the server must still end with the test.
      pollfd p{fd, POLLOUT, 0};
      if (::poll(&p, 1, 100) <= 0) return true;
      return ::send(fd, flood.more->data(), flood.more->size(), MSG_NOSIGNAL | MSG_DONTWAIT) > 0 || errno == EAGAIN;
    });
    const long before = testing::resident_kib();
    Client client(fast(server.url()));
    const ClientResult<RawReply> raw = client.plan_body(seed_body(), "flood-1");
    ASSERT_FALSE(raw.has_value());
    EXPECT_EQ(raw.error().code, kInvalidResponse) << raw.error().message;
    EXPECT_EQ(raw.error().details.value("reason", ""), "response_too_large") << raw.error().details.dump();
    EXPECT_EQ(raw.error().details.value("limit_bytes", 0), flood.limit_bytes) << raw.error().details.dump();
    EXPECT_EQ(raw.error().attempts, 1) << "not retried";
    // Not under the sanitizers: their shadow memory and ASan's quarantine of freed blocks (each
    // 100 Continue's response is built and freed) are most of what they make resident.
    if (std::getenv("ARMPLAN_TEST_SANITIZED") == nullptr) {
      EXPECT_LT(testing::resident_kib() - before, 64L << 10) << "KiB of resident memory for one flood";
    }
  }
}

// The client's stream hands over what the budget admits, byte for byte: a head line up to its
// limit with its '\n', the head up to its limit, everything up to the total, and nothing beyond.
TEST(ResponseBudget, AdmitsExactlyUpToEachLimit) {
  using detail::ResponseBudget;
  ResponseBudget::Limits limits;
  limits.status_line_bytes = 4;
  limits.head_line_bytes = 8;
  limits.head_bytes = 20;
  limits.total_bytes = 30;
  {
    SCOPED_TRACE("status and header lines");
    ResponseBudget b(limits);
    EXPECT_EQ(b.admit("abc\n1234567\nabcdefgh", 20), 19u) << "a status line of 3, a header line of 7, 7 more";
    EXPECT_EQ(b.refusal(), ResponseBudget::Refusal::none);
    EXPECT_EQ(b.admit("h", 1), 0u);
    EXPECT_EQ(b.refusal(), ResponseBudget::Refusal::head_line);
  }
  {
    SCOPED_TRACE("a status line too long");
    ResponseBudget b(limits);
    EXPECT_EQ(b.admit("abcd", 4), 3u);
    EXPECT_EQ(b.admit("d", 1), 0u);
    EXPECT_EQ(b.refusal(), ResponseBudget::Refusal::status_line);
  }
  {
    SCOPED_TRACE("the status line after an interim head");
    ResponseBudget b(limits);
    EXPECT_EQ(b.admit("ab\n\r\nwxyz", 9), 8u);
    EXPECT_EQ(b.admit("z", 1), 0u);
    EXPECT_EQ(b.refusal(), ResponseBudget::Refusal::status_line);
  }
  {
    SCOPED_TRACE("the head");
    limits.status_line_bytes = 8;
    ResponseBudget b(limits);
    EXPECT_EQ(b.admit("1234\n1234\n1234\n1234\n1234\n", 25), 20u);
    EXPECT_EQ(b.admit("\n", 1), 0u);
    EXPECT_EQ(b.refusal(), ResponseBudget::Refusal::head);
  }
  {
    SCOPED_TRACE("the body");
    ResponseBudget b(limits);
    EXPECT_EQ(b.admit("12\n\n", 4), 4u);
    b.end_head();
    const std::string body(40, 'x');
    EXPECT_EQ(b.admit(body.data(), body.size()), 26u) << "the body has no line limit, only the total";
    EXPECT_EQ(b.refusal(), ResponseBudget::Refusal::none);
    EXPECT_EQ(b.admit(body.data(), 0), 0u) << "asking for nothing is no refusal";
    EXPECT_EQ(b.refusal(), ResponseBudget::Refusal::none);
    EXPECT_EQ(b.admit(body.data(), 1), 0u);
    EXPECT_EQ(b.refusal(), ResponseBudget::Refusal::total);
  }
}

// Found by an independent review: a server that reads the request slowly held the attempt as
// long as it liked (each blocking send() was bounded by SO_SNDTIMEO only, and it kept succeeding
// a little at a time). The request's sending ends at the attempt's deadline like its reading.
TEST(Client, ARequestReadSlowlyEndsAtTheDeadline) {
  RawServer server("", [](int fd) {
    static thread_local char drained[64 * 1024];
    [[maybe_unused]] const ssize_t n = ::recv(fd, drained, sizeof drained, MSG_DONTWAIT);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return true;  // ~6 MB/s: 32 MiB would take ~5 s, every send() making progress
  });
  ClientOptions o = fast(server.url());
  o.read_timeout_ms = 600;
  o.max_attempts = 1;
  o.max_body_bytes = 0;
  Client client(o);
  const Clock::time_point start = Clock::now();
  const ClientResult<RawReply> raw = client.plan_body(std::string(32u << 20, ' '), "slow-reader-1");
  const double elapsed = ms_since(start);
  ASSERT_FALSE(raw.has_value());
  EXPECT_EQ(raw.error().code, kTransportError) << raw.error().message;
  // At the deadline, or at the write timeout when a wait for room to send saw none for that long.
  const std::string reason = raw.error().details.value("reason", "");
  EXPECT_TRUE(reason == "read_timeout" || reason == "write") << raw.error().details.dump();
  EXPECT_LT(elapsed, 600 + 500 + 1500) << "connect + read timeouts, and slack";
}

// The host of an IPv6 literal goes to the socket without its brackets, and the plan comes back.
TEST(Client, AnIPv6LiteralHostIsReached) {
  std::unique_ptr<ScriptedServer> server;
  try {
    server = std::make_unique<ScriptedServer>(std::vector<Canned>{testing::respond(200, plan_body())}, "::1");
  } catch (const std::exception&) {
    GTEST_SKIP() << "no IPv6 loopback here";
  }
  const ClientResult<PlanReply> reply = Client(fast(server->url())).plan(seed());
  ASSERT_TRUE(reply.has_value()) << reply.error().message;
  EXPECT_EQ(server->count(), 1u);
}

// https is read through the same bounded stream (on the TLS connection cpp-httplib set up): a plan
// comes back from a server whose certificate ca_cert_file trusts, the certificate is verified (a
// tls error without it), and an endless status line ends at 1 KiB as over http (it crashed the CLI
// there too).
TEST(Client, HttpsIsReadThroughTheBoundedStreamToo) {
  const testing::SelfSigned identity = testing::make_self_signed();
  const std::string ca = (std::filesystem::temp_directory_path() /
                          ("armplan-client-test-ca-" + std::to_string(::getpid()) + ".pem"))
                             .string();
  std::ofstream(ca) << identity.certificate_pem;
  struct Remove {
    std::string path;
    ~Remove() { std::remove(path.c_str()); }
  } remove_ca{ca};
  const std::string body = plan_body();
  const std::string answer = "HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: " +
                             std::to_string(body.size()) + "\r\n\r\n" + body;
  {
    SCOPED_TRACE("trusted");
    testing::TlsRawServer server(identity, answer, "");
    ClientOptions o = fast(server.url());
    o.ca_cert_file = ca;
    o.max_attempts = 1;  // the server takes one connection
    const ClientResult<PlanReply> reply = Client(o).plan(seed());
    ASSERT_TRUE(reply.has_value()) << client_error_body(reply.error()).dump();
    EXPECT_EQ(reply->request_id, "srv-1");
  }
  {
    SCOPED_TRACE("not trusted");
    testing::TlsRawServer server(identity, answer, "");
    ClientOptions o = fast(server.url());
    o.max_attempts = 1;
    const ClientResult<RawReply> raw = Client(o).plan_body(seed_body());
    ASSERT_FALSE(raw.has_value());
    EXPECT_EQ(raw.error().code, kTransportError);
    EXPECT_EQ(raw.error().details.value("reason", ""), "tls") << raw.error().details.dump();
  }
  {
    SCOPED_TRACE("endless status line");
    testing::TlsRawServer server(identity, "HTTP/1.1 200 ", std::string(16384, 'A'));
    ClientOptions o = fast(server.url());
    o.ca_cert_file = ca;
    const ClientResult<RawReply> raw = Client(o).plan_body(seed_body(), "flood-tls");
    ASSERT_FALSE(raw.has_value());
    EXPECT_EQ(raw.error().code, kInvalidResponse) << raw.error().message;
    EXPECT_EQ(raw.error().details.value("reason", ""), "response_too_large");
    EXPECT_EQ(raw.error().details.value("limit_bytes", 0), 1024) << raw.error().details.dump();
    EXPECT_EQ(raw.error().attempts, 1);
  }
}

TEST(ClientOptions, ACaCertFileMustBeReadable) {
  ClientOptions o;
  o.base_url = "https://127.0.0.1:1";
  o.ca_cert_file = "/nonexistent/ca.pem";
  EXPECT_NE(validate_options(o).find("ca_cert_file"), std::string::npos) << validate_options(o);
  EXPECT_THROW(Client{o}, std::invalid_argument);
}

TEST(Client, ReadTimeoutBoundsTheWholeAttemptNotEachRead) {
  RawServer server("HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: 1000\r\n\r\n", [](int fd) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    return ::send(fd, " ", 1, MSG_NOSIGNAL) > 0;  // a byte every 100 ms: each read is quick
  });
  ClientOptions o = fast(server.url());
  o.read_timeout_ms = 600;
  o.max_attempts = 1;
  Client client(o);
  const Clock::time_point start = Clock::now();
  const ClientResult<RawReply> raw = client.plan_body(seed_body(), "trickle-1");
  const double elapsed = ms_since(start);
  ASSERT_FALSE(raw.has_value());
  EXPECT_EQ(raw.error().code, kTransportError) << raw.error().message;
  EXPECT_EQ(raw.error().details.value("reason", ""), "read_timeout") << raw.error().details.dump();
  EXPECT_LT(elapsed, 600 + 500 + 1500) << "connect + read timeouts, and slack";
}

// A server that never stops sending (here: 512 MiB, 64 times the limit, then it would stop) must
// not make the client buffer it: the read stops at max_response_bytes, the call fails at once with
// invalid_response and is not retried.
TEST(Client, AResponseThatDoesNotEndIsCutAtTheLimit) {
  for (const bool with_length : {false, true}) {
    SCOPED_TRACE(with_length ? "Content-Length" : "chunked");
    Canned endless = testing::respond(200, "[0.12345678901234567," + std::string(1 << 16, ' '));
    endless.stream_bytes = std::size_t{512} << 20;
    endless.stream_with_length = with_length;
    ScriptedServer server({endless});
    Client client(fast(server.url()));
    const Clock::time_point start = Clock::now();
    const ClientResult<RawReply> raw = client.plan_body(seed_body(), "endless-1");
    const double elapsed = ms_since(start);
    ASSERT_FALSE(raw.has_value()) << raw->body.size() << " bytes read";
    const ClientError& e = raw.error();
    EXPECT_EQ(e.code, kInvalidResponse);
    EXPECT_EQ(e.details.value("reason", ""), "response_too_large") << e.details.dump();
    EXPECT_EQ(e.details.value("limit_bytes", std::size_t{0}), kMaxResponseBytes);
    EXPECT_EQ(e.http_status, 200);
    EXPECT_EQ(e.request_id, "endless-1");
    EXPECT_FALSE(e.retriable);
    EXPECT_EQ(e.attempts, 1);
    EXPECT_EQ(exit_code(e), api::kExitFailed);
    EXPECT_EQ(server.count(), 1u);
    // What the server got rid of before the client hung up: the limit plus the sockets' buffers.
    EXPECT_LT(server.streamed_bytes(), std::size_t{64} << 20);
    EXPECT_LT(elapsed, 10000.0);
  }
}

TEST(Client, MaxResponseBytesIsTheLongestBodyRead) {
  const std::string body = plan_body();
  ScriptedServer server({testing::respond(200, body)});
  ClientOptions options = fast(server.url());
  options.max_response_bytes = body.size();
  EXPECT_TRUE(Client(options).plan(seed()).has_value());
  options.max_response_bytes = body.size() - 1;
  const ClientResult<PlanReply> cut = Client(options).plan(seed());
  ASSERT_FALSE(cut.has_value());
  EXPECT_EQ(cut.error().code, kInvalidResponse);
  EXPECT_EQ(cut.error().details.value("limit_bytes", std::size_t{0}), body.size() - 1);
  // Error bodies are bounded alike.
  server.set_script({status(api::ErrorCode::infeasible)});
  options.max_response_bytes = 16;
  const ClientResult<RawReply> raw = Client(options).plan_body(seed_body());
  ASSERT_FALSE(raw.has_value());
  EXPECT_EQ(raw.error().details.value("http_status", 0), 422);
}

// ------------------------------------------------------------------------------------------ concurrency

TEST(Client, ConcurrentCallsFromSixteenThreads) {
  ScriptedServer server;
  // Every third call is refused once with 429 (its retry then plans): retries interleave with first
  // attempts. The responder runs under the server's lock, so its state needs none of its own.
  std::set<std::string> refused;
  server.set_responder([&refused](const testing::Received& r, std::size_t index) {
    if (index % 3 == 0 && refused.insert(r.request_id).second) return status(api::ErrorCode::overloaded);
    return testing::respond(200, plan_body(r.request_id, 1.0));
  });
  Client client(fast(server.url()));
  constexpr int kThreads = 16;
  constexpr int kCalls = 6;
  std::vector<std::vector<std::string>> ids(kThreads);
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < kCalls; ++i) {
        const ClientResult<PlanReply> reply = client.plan(seed());
        if (!reply || reply->result.steps != 2) {
          ++failures;
          continue;
        }
        ids[static_cast<std::size_t>(t)].push_back(reply->request_id);
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failures.load(), 0);
  std::set<std::string> unique;
  for (const auto& v : ids) unique.insert(v.begin(), v.end());
  EXPECT_EQ(unique.size(), static_cast<std::size_t>(kThreads * kCalls));
  EXPECT_GE(server.count(), static_cast<std::size_t>(kThreads * kCalls));
}

// ------------------------------------------------------------------------------------------ the rest

TEST(Client, PlanBodyReturnsAnyStatusRaw) {
  ScriptedServer server({testing::respond(400, error_body(api::ErrorCode::invalid_json))});
  Client client(fast(server.url()));
  const ClientResult<RawReply> raw = client.plan_body("{not json", "raw-1");
  ASSERT_TRUE(raw.has_value());
  EXPECT_EQ(raw->http_status, 400);
  EXPECT_EQ(raw->body, error_body(api::ErrorCode::invalid_json));
  EXPECT_EQ(raw->request_id, "raw-1");
  EXPECT_EQ(raw->attempts, 1);
  EXPECT_EQ(server.received().at(0).body, "{not json");
  const ClientError e = error_from_reply(*raw);
  EXPECT_EQ(e.code, "invalid_json");
  EXPECT_EQ(exit_code(e), api::kExitInvalid);
}

TEST(Client, GetAndAPathPrefix) {
  ScriptedServer server({Canned{200, "ok", {}, 0, true, "text/plain"}});
  ClientOptions options = fast(server.url() + "/armplan/");
  Client client(options);
  const ClientResult<RawReply> health = client.get("/healthz");
  ASSERT_TRUE(health.has_value());
  EXPECT_EQ(health->http_status, 200);
  EXPECT_EQ(health->body, "ok");
  EXPECT_EQ(health->content_type, "text/plain");
  EXPECT_EQ(server.received().at(0).method, "GET");
  EXPECT_EQ(server.received().at(0).path, "/armplan/healthz");
}

TEST(ClientOptions, AreValidated) {
  EXPECT_EQ(validate_options(ClientOptions{}), "");
  for (const char* url : {"http://localhost:8080", "localhost", "https://example.org/a/b", "http://[::1]:80"}) {
    ClientOptions o;
    o.base_url = url;
    EXPECT_EQ(validate_options(o), "") << url;
  }
  for (const char* url : {"", "ftp://host", "http://", "http://host:99999", "http://ho st", "http://host/?q"}) {
    ClientOptions o;
    o.base_url = url;
    EXPECT_NE(validate_options(o), "") << url;
    EXPECT_THROW(Client{o}, std::invalid_argument) << url;
  }
  ClientOptions o;
  o.max_attempts = 0;
  EXPECT_NE(validate_options(o), "");
  o = ClientOptions{};
  o.backoff_max_ms = 10;
  o.backoff_initial_ms = 20;
  EXPECT_NE(validate_options(o), "");
  o = ClientOptions{};
  o.max_response_bytes = 0;
  EXPECT_NE(validate_options(o), "");
}

TEST(Backoff, DoublesUpToTheCap) {
  ClientOptions o;  // 100 ms, cap 5000 ms
  EXPECT_EQ(backoff_ceiling_ms(o, 1), 100);
  EXPECT_EQ(backoff_ceiling_ms(o, 2), 200);
  EXPECT_EQ(backoff_ceiling_ms(o, 3), 400);
  EXPECT_EQ(backoff_ceiling_ms(o, 6), 3200);
  EXPECT_EQ(backoff_ceiling_ms(o, 7), 5000);
  EXPECT_EQ(backoff_ceiling_ms(o, 1000), 5000);
}

TEST(Backoff, RetryAfterIsDeltaSeconds) {
  EXPECT_EQ(parse_retry_after("1"), 1);
  EXPECT_EQ(parse_retry_after(" 120 "), 120);
  EXPECT_EQ(parse_retry_after("0"), 0);
  EXPECT_EQ(parse_retry_after(""), std::nullopt);
  EXPECT_EQ(parse_retry_after("-1"), std::nullopt);
  EXPECT_EQ(parse_retry_after("1.5"), std::nullopt);
  EXPECT_EQ(parse_retry_after("Wed, 21 Oct 2015 07:28:00 GMT"), std::nullopt);
  EXPECT_EQ(parse_retry_after("99999999999"), std::nullopt);
}

TEST(RequestIds, AreUniqueAndFollowTheSeed) {
  ClientOptions o;
  o.jitter_seed = 7;
  o.request_id_prefix = "p-";
  Client a(o);
  Client b(o);
  const std::string first = a.make_request_id();
  EXPECT_EQ(first, b.make_request_id());
  EXPECT_NE(first, a.make_request_id());
  EXPECT_EQ(first.rfind("p-", 0), 0u);
}

// The watch's copy of the connection is close-on-exec like the client's own socket: a program
// that starts another while a request is in flight must not hand it the connection.
TEST(AttemptWatch, ItsCopyOfTheSocketIsNotInherited) {
  auto inheritable_fds = [] {
    int n = 0;
    for (int fd = 0; fd < 1024; ++fd) {
      const int flags = ::fcntl(fd, F_GETFD);
      n += flags >= 0 && (flags & FD_CLOEXEC) == 0;
    }
    return n;
  };
  const int socket_fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(socket_fd, 0);
  const int before = inheritable_fds();
  {
    detail::AttemptWatch watch(1 << 20, Clock::now() + std::chrono::seconds(5));
    watch.watch(socket_fd);
    EXPECT_EQ(inheritable_fds(), before);
  }
  ::close(socket_fd);
}

}  // namespace
}  // namespace armplan
