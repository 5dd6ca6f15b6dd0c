// The client end to end against the real armplan-server (skipped when it has not been built): the
// server is started on an ephemeral port (--port 0; the port is read from its "listening" log event)
// with one worker, planned against, and stopped with SIGTERM.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "armplan/api/api.hpp"
#include "armplan/client/client.hpp"
#include "common/catalogue.hpp"

extern char** environ;

namespace armplan {
namespace {

using nlohmann::json;

class RealServer : public ::testing::Test {
 protected:
  void SetUp() override {
    // ARMPLAN_TEST_SERVER points at another build's binary (this build need not have one).
    const char* override_path = std::getenv("ARMPLAN_TEST_SERVER");
    const std::string path = override_path != nullptr ? override_path : ARMPLAN_SERVER;
    if (path.empty() || !std::filesystem::exists(path)) GTEST_SKIP() << "armplan-server is not built (" << path << ")";
    // The log (stderr, one JSON object a line) goes to a file that is polled for the "listening"
    // event: no pipe that a lingering worker could hold open, no reader thread.
    log_path_ = std::filesystem::temp_directory_path() / ("armplan-e2e-" + std::to_string(::getpid()) + ".log");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, log_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    const char* argv[] = {path.c_str(), "--port", "0", "--workers", "1", "--log-format", "json", nullptr};
    const int spawned = posix_spawn(&pid_, path.c_str(), &actions, nullptr, const_cast<char* const*>(argv), environ);
    posix_spawn_file_actions_destroy(&actions);
    ASSERT_EQ(spawned, 0);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (port_ == 0 && std::chrono::steady_clock::now() < deadline) {
      std::ifstream log(log_path_);
      std::string line;
      while (port_ == 0 && std::getline(log, line)) {
        const json event = json::parse(line, nullptr, false);
        if (event.is_object() && event.value("event", "") == "listening") port_ = event.value("port", 0);
      }
      if (port_ == 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_GT(port_, 0) << "armplan-server did not log its port within 60 s";
  }

  void TearDown() override {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
    std::error_code ignored;
    std::filesystem::remove(log_path_, ignored);
  }

  ClientOptions options() const {
    ClientOptions o;
    o.base_url = "http://127.0.0.1:" + std::to_string(port_);
    o.request_id_prefix = "e2e-";
    return o;
  }

  pid_t pid_ = 0;
  int port_ = 0;
  std::filesystem::path log_path_;
};

PlanRequest seed(Method method) {
  PlanRequest r = armplan::testing::seed_request(method);
  r.solver.time_limit_ms = std::min(r.solver.time_limit_ms, api::limits::kMaxTimeLimitMs);
  return r;
}

TEST_F(RealServer, PlansTheSeedWithBothMethods) {
  Client client(options());
  for (const Method method : {Method::direct, Method::mpc}) {
    const ClientResult<PlanReply> reply = client.plan(seed(method));
    ASSERT_TRUE(reply.has_value()) << client_error_body(reply.error()).dump();
    EXPECT_EQ(reply->http_status, 200);
    EXPECT_EQ(reply->result.method, method);
    EXPECT_TRUE(is_plan(reply->result.status));
    EXPECT_EQ(reply->request_id.rfind("e2e-", 0), 0u) << reply->request_id;
    EXPECT_GE(reply->queue_ms, 0.0);
  }
}

TEST_F(RealServer, RefusalsAreParsed) {
  Client client(options());
  PlanRequest r = seed(Method::direct);
  r.problem.start_rad[0] = 3.0;  // beyond the 160 degree limit
  const ClientResult<PlanReply> reply = client.plan(r);
  ASSERT_FALSE(reply.has_value());
  EXPECT_EQ(reply.error().code, "start_out_of_limits");
  EXPECT_EQ(reply.error().http_status, 422);
  EXPECT_EQ(reply.error().field, "/start/0");
  EXPECT_EQ(reply.error().attempts, 1);

  const ClientResult<RawReply> raw = client.plan_body("{\"method\": ");
  ASSERT_TRUE(raw.has_value());
  EXPECT_EQ(raw->http_status, 400);
  EXPECT_EQ(error_from_reply(*raw).code, "invalid_json");
}

TEST_F(RealServer, HealthAndConcurrentPlans) {
  Client client(options());
  const ClientResult<RawReply> health = client.get("/healthz");
  ASSERT_TRUE(health.has_value());
  EXPECT_EQ(health->http_status, 200);
  // More callers than the one worker: they queue (or are told to come back) and all plan.
  std::vector<std::thread> threads;
  std::vector<int> ok(4, 0);
  for (std::size_t t = 0; t < ok.size(); ++t) {
    threads.emplace_back([&, t] { ok[t] = client.plan(seed(Method::direct)).has_value() ? 1 : 0; });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(std::count(ok.begin(), ok.end(), 1), 4);
}

}  // namespace
}  // namespace armplan
