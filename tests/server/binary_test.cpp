// armplan-server as the real binary: flags, the logged port, JSON logs, and SIGTERM with requests
// in flight (all answered, exit 0).
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <httplib.h>

extern char** environ;

namespace {

using nlohmann::json;

struct Child {
  pid_t pid = -1;
  FILE* log = nullptr;  // the server's stderr
  std::vector<json> lines;
  std::string other;  // what the server wrote that is not a JSON log line (a sanitizer's report, say)

  // The next log line (JSON), or a discarded value at EOF; other output is kept in `other`.
  json next_line() {
    char buf[8192];
    for (;;) {
      if (!std::fgets(buf, sizeof buf, log)) return json(json::value_t::discarded);
      json j = json::parse(buf, nullptr, false);
      if (!j.is_discarded()) {
        lines.push_back(j);
        return j;
      }
      other += buf;
    }
  }
};

// Kills a server the test did not stop (an assertion ended it early), so that nothing waits on it:
// neither ctest on its output pipe nor the test's requests on their read timeouts.
struct KillUnlessReaped {
  pid_t pid;
  ~KillUnlessReaped() {
    if (pid > 0 && ::waitpid(pid, nullptr, WNOHANG) == 0) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
    }
  }
};

Child start_server(const std::vector<std::string>& args) {
  int pipe_fds[2];
  EXPECT_EQ(::pipe(pipe_fds), 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 2);
  posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
  std::vector<std::string> all = {ARMPLAN_SERVER_PATH};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  Child c;
  EXPECT_EQ(::posix_spawn(&c.pid, ARMPLAN_SERVER_PATH, &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  ::close(pipe_fds[1]);
  c.log = ::fdopen(pipe_fds[0], "r");
  return c;
}

// Polls GET /metrics until it shows both samples (e.g. "armplan_workers_busy 2\n"); false after 120 s.
bool wait_for_metrics(int port, const std::string& a, const std::string& b) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  while (std::chrono::steady_clock::now() < until) {
    httplib::Client http("127.0.0.1", port);
    const httplib::Result m = http.Get("/metrics");
    if (m && m->body.find(a) != std::string::npos && m->body.find(b) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

json example(const std::string& name) {
  std::ifstream in(std::string(ARMPLAN_SOURCE_DIR) + "/examples/" + name);
  std::ostringstream s;
  s << in.rdbuf();
  json j = json::parse(s.str());
  if (std::getenv("ARMPLAN_TEST_SANITIZED")) j["solver"]["time_limit_ms"] = 60000;
  return j;
}

TEST(ServerBinary, HelpAndBadFlags) {
  EXPECT_EQ(std::system((std::string(ARMPLAN_SERVER_PATH) + " --help >/dev/null").c_str()), 0);
  const int bad = std::system((std::string(ARMPLAN_SERVER_PATH) + " --workers zero 2>/dev/null").c_str());
  EXPECT_TRUE(WIFEXITED(bad) && WEXITSTATUS(bad) == 2);
  const int unknown = std::system((std::string(ARMPLAN_SERVER_PATH) + " --frobnicate 2>/dev/null").c_str());
  EXPECT_TRUE(WIFEXITED(unknown) && WEXITSTATUS(unknown) == 2);
}

// A server may be stricter than the contract's limits, never looser: one source of truth
// (api/limits.hpp), so a flag cannot admit what every request would then be refused for.
TEST(ServerBinary, FlagsCannotExceedTheContractsLimits) {
  for (const char* flags : {"--max-body-bytes 1048577", "--max-time-limit-ms 60001", "--default-time-limit-ms 600000",
                            "--workers 2 --reserved-workers 2", "--heavy-work -1", "--time-limit-grace-ms 0"}) {
    const int rc = std::system((std::string(ARMPLAN_SERVER_PATH) + " " + flags + " 2>/dev/null").c_str());
    EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 2) << flags;
  }
}

TEST(ServerBinary, ServesAndDrainsOnSigterm) {
  Child c = start_server({"--port", "0", "--workers", "2", "--log-format", "json"});
  ASSERT_GT(c.pid, 0);
  int port = -1;
  for (json line = c.next_line(); !line.is_discarded(); line = c.next_line()) {
    if (line.value("event", "") == "listening") {
      port = line.value("port", -1);
      break;
    }
  }
  ASSERT_GT(port, 0) << "no listening line";
  // The seed's formulation: draining is under test, and three whole-arm rollouts under TSan take
  // longer than the 30 s drain timeout. At dt 0.1 s (841 steps, ~170 ms in a release build) so that
  // "two solving, one queued" lasts long enough for the polls below to see it: at the example's
  // 0.2 s (~36 ms) they sometimes missed it and waited out their two minutes.
  json request = example("seed-formulation-mpc.json");
  request["dt"] = 0.1;
  request["mpc"]["max_steps"] = 2000;
  std::vector<std::future<httplib::Result>> answers;
  for (int i = 0; i < 3; ++i) {
    answers.push_back(std::async(std::launch::async, [&, i] {
      httplib::Client http("127.0.0.1", port);
      http.set_read_timeout(300, 0);
      return http.Post("/v1/plan", {{"X-Request-Id", "drain-" + std::to_string(i)}}, request.dump(), "application/json");
    }));
  }
  const KillUnlessReaped guard{c.pid};  // after `answers`: destroyed, and the server killed, first
  // SIGTERM once all three are in the server's hands (two solving, one queued): under the
  // sanitizers the workers' start-up can keep the listener from accepting for longer than any
  // fixed sleep, and a request still in the accept backlog is not "in flight".
  ASSERT_TRUE(wait_for_metrics(port, "armplan_workers_busy 2\n", "armplan_queue_depth 1\n"));
  ASSERT_EQ(::kill(c.pid, SIGTERM), 0);
  for (auto& f : answers) {
    const httplib::Result r = f.get();
    EXPECT_TRUE(r) << "a request in flight was dropped: " << httplib::to_string(r.error());
    if (r) {
      EXPECT_EQ(r->status, 200) << r->body.substr(0, 200);
    }
  }
  int status = 0;
  ASSERT_EQ(::waitpid(c.pid, &status, 0), c.pid);
  while (!c.next_line().is_discarded()) {
  }
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "status " << status << "; the server's other output:\n" << c.other.substr(0, 20000);
  std::fclose(c.log);
  int plans = 0;
  bool drained = false;
  for (const json& line : c.lines) {
    if (line.value("event", "") == "plan" && line.value("request_id", "").rfind("drain-", 0) == 0) {
      ++plans;
      EXPECT_EQ(line.value("http_status", 0), 200);
      EXPECT_EQ(line.value("status", ""), "reached");
      EXPECT_GT(line.value("iterations", 0), 0);
    }
    if (line.value("event", "") == "stopped") drained = line.value("drained", false);
  }
  EXPECT_EQ(plans, 3);
  EXPECT_TRUE(drained);
}

}  // namespace
