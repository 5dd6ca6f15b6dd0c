// The CLI from the outside: each test runs the armplan binary through the shell and checks its exit
// code, that stdout carries only the response and that a failure's error body is stderr's last line.
// The --server tests run a scripted HTTP server (tests/client/scripted_server.hpp) in this process and
// point the CLI at its port.

#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "client/scripted_server.hpp"

#include "common/independent_checker.hpp"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

void write_text(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

std::string quote(const std::string& s) {
  std::string out = "'";
  for (const char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// Under the sanitizers the solver runs ~30x slower (every MUMPS workspace goes through the
// sanitizer's large-allocation path), so there a request that plans for real gets the largest time
// limit the contract allows instead of its own; elsewhere the file is used as it is.
fs::path timed(const fs::path& request) {
  if (std::getenv("ARMPLAN_TEST_SANITIZED") == nullptr) return request;
  json j = json::parse(read_text(request));
  j["solver"]["time_limit_ms"] = 60000;
  // In the build tree, and removed when the test process ends (one process per test under ctest:
  // a name per process keeps parallel tests apart).
  struct Copies {
    std::vector<fs::path> paths;
    ~Copies() {
      std::error_code ignored;
      for (const fs::path& p : paths) fs::remove(p, ignored);
    }
  };
  static Copies copies;
  fs::create_directories(ARMPLAN_CLI_TEST_TMP);
  const fs::path copy = fs::path(ARMPLAN_CLI_TEST_TMP) /
                        ("timed-" + std::to_string(::getpid()) + "-" + request.filename().string());
  write_text(copy, j.dump());
  if (std::find(copies.paths.begin(), copies.paths.end(), copy) == copies.paths.end()) copies.paths.push_back(copy);
  return copy;
}

fs::path example(const std::string& name) { return timed(fs::path(ARMPLAN_SOURCE_DIR) / "examples" / name); }

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

// Each test gets its own scratch directory (ctest may run them in parallel).
class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(ARMPLAN_CLI_TEST_TMP) / (std::string(info->test_suite_name()) + "." + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }

  fs::path file(const std::string& name) const { return dir_ / name; }

  fs::path request_file(const std::string& name, const json& request) const {
    write_text(file(name), request.dump());
    return file(name);
  }

  // `args` are already quoted; `stdin_file` empty means no input.
  Outcome run(const std::string& args, const fs::path& stdin_file = {}) const {
    const fs::path out = file("stdout");
    const fs::path err = file("stderr");
    const std::string in = stdin_file.empty() ? "/dev/null" : stdin_file.string();
    const std::string command = "timeout 300 " + quote(ARMPLAN_CLI) + " " + args + " <" + quote(in) + " >" +
                                quote(out.string()) + " 2>" + quote(err.string());
    const int status = std::system(command.c_str());
    Outcome r;
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_text(out);
    r.err = read_text(err);
    return r;
  }

  // As run() (no input), with the CLI started directly rather than through the shell, so that its
  // own peak resident memory can be read (wait4's ru_maxrss, KiB) into `max_rss_kib`.
  Outcome run_measured(const std::vector<std::string>& args, long& max_rss_kib) const {
    const std::string out = file("stdout").string();
    const std::string err = file("stderr").string();
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<std::string> argv_strings = {ARMPLAN_CLI};
    argv_strings.insert(argv_strings.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_strings) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = -1;
    const int spawned = posix_spawn(&pid, ARMPLAN_CLI, &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    Outcome r;
    max_rss_kib = -1;
    if (spawned != 0) {
      ADD_FAILURE() << "cannot start " << ARMPLAN_CLI;
      return r;
    }
    int status = 0;
    rusage usage{};
    if (::wait4(pid, &status, 0, &usage) == pid) {
      r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      max_rss_kib = usage.ru_maxrss;
    }
    r.out = read_text(out);
    r.err = read_text(err);
    return r;
  }

  fs::path dir_;
};

std::string last_line(const std::string& text) {
  std::string s = text;
  while (!s.empty() && s.back() == '\n') s.pop_back();
  const auto nl = s.rfind('\n');
  return nl == std::string::npos ? s : s.substr(nl + 1);
}

// A failure: nothing on stdout, the error body (one line) last on stderr; returns its "error".
json expect_failure(const Outcome& r, int exit_code, const std::string& code) {
  EXPECT_EQ(r.exit_code, exit_code) << r.err;
  EXPECT_EQ(r.out, "");
  const std::string line = last_line(r.err);
  const json body = json::parse(line, nullptr, false);
  EXPECT_FALSE(body.is_discarded()) << "last stderr line is not JSON: " << line;
  if (body.is_discarded() || !body.contains("error")) return json::object();
  EXPECT_EQ(body.at("error").at("code"), code) << line;
  EXPECT_TRUE(body.at("error").at("details").is_object());
  return body.at("error");
}

// A plan: the response alone on stdout (one line), nothing on stderr.
json expect_plan(const Outcome& r) {
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << "the response is one line";
  const json body = json::parse(r.out, nullptr, false);
  EXPECT_FALSE(body.is_discarded()) << r.out.substr(0, 200);
  return body.is_discarded() ? json::object() : body;
}

json seed(const std::string& method) { return json::parse(read_text(example("seed-" + method + ".json"))); }

TEST_F(Cli, HelpGoesToStdout) {
  for (const char* args : {"--help", "-h", "help", "plan --help", "plan -h", "compare --help"}) {
    const Outcome r = run(args);
    EXPECT_EQ(r.exit_code, 0) << args;
    EXPECT_NE(r.out.find("Usage: armplan"), std::string::npos) << args;
    EXPECT_EQ(r.err, "") << args;
  }
  const Outcome version = run("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.out.rfind("armplan ", 0), 0u);
}

TEST_F(Cli, UsageErrorsExitTwo) {
  for (const char* args : {"", "frobnicate", "--frobnicate", "plan --frobnicate", "plan a.json b.json", "compare"}) {
    const Outcome r = run(args);
    const json e = expect_failure(r, 2, "invalid_request");
    EXPECT_NE(r.err.find("Usage: armplan"), std::string::npos) << args;
    EXPECT_EQ(e.value("details", json::object()).value("rule", ""), "usage") << args;
  }
}

TEST_F(Cli, PlansAFile) {
  const json body = expect_plan(run("plan " + quote(example("seed-direct.json").string())));
  EXPECT_EQ(body.value("method", ""), "direct");
  const std::string status = body.value("status", "");
  EXPECT_TRUE(status == "optimal" || status == "acceptable") << status;
}

// armplan plot: the direct and MPC plans of the seed (an MPC response as the service sends it, with
// its request_id) drawn into a folder; what is drawn is tested in tests/plot.
TEST_F(Cli, PlotWritesTheFiguresOfResponses) {
  const Outcome direct = run("plan " + quote(example("seed-direct.json").string()));
  ASSERT_EQ(direct.exit_code, 0) << direct.err;
  write_text(file("direct.json"), direct.out);
  json mpc = expect_plan(run("plan " + quote(example("seed-mpc.json").string())));
  mpc["request_id"] = "from-the-service";
  write_text(file("mpc.json"), mpc.dump());
  const Outcome r = run("plot -o " + quote(file("figures").string()) + " " + quote(file("direct.json").string()) + " " +
                        quote(file("mpc.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  for (const char* name : {"path.svg", "distance.svg", "joints.svg", "velocities.svg", "clearance.svg", "mpc_steps.svg"}) {
    const fs::path svg = file("figures") / name;
    EXPECT_NE(r.out.find(svg.string()), std::string::npos) << name << " not listed: " << r.out;
    const std::string text = read_text(svg);
    EXPECT_EQ(text.rfind("<?xml", 0), 0U) << name;
    EXPECT_NE(text.find("data-plan=\"mpc (mpc)\""), std::string::npos) << name << ": labels are the files' names and methods";
  }
}

TEST_F(Cli, PlotRefusesWhatIsNotAPlanResponse) {
  const json request = seed("direct");
  const fs::path not_a_response = request_file("request.json", request);  // a request is not a response
  json e = expect_failure(run("plot -o " + quote(file("f").string()) + " " + quote(not_a_response.string())), 2, "invalid_request");
  EXPECT_NE(e.value("message", "").find("is not a plan response"), std::string::npos) << e.dump();
  write_text(file("text.json"), "not json");
  expect_failure(run("plot -o " + quote(file("f").string()) + " " + quote(file("text.json").string())), 2, "invalid_json");
  expect_failure(run("plot " + quote(not_a_response.string())), 2, "invalid_request");  // no -o
  // Plans of arms with different joint counts do not share joint panels.
  const Outcome seed_plan = run("plan " + quote(example("seed-direct.json").string()));
  write_text(file("seed.json"), seed_plan.out);
  const Outcome panda = run("plan " + quote(example("panda-direct.json").string()));
  ASSERT_EQ(panda.exit_code, 0) << panda.err;
  write_text(file("panda.json"), panda.out);
  e = expect_failure(run("plot -o " + quote(file("f").string()) + " " + quote(file("seed.json").string()) + " " +
                         quote(file("panda.json").string())),
                     2, "invalid_request");
  EXPECT_EQ(e.at("details").value("rule", ""), "same arm");
}

TEST_F(Cli, ReadsStdin) {
  const fs::path request = example("seed-direct.json");
  const json from_file = expect_plan(run("plan " + quote(request.string())));
  for (const char* args : {"plan -", "plan"}) {
    json from_stdin = expect_plan(run(args, request));
    // Timings differ between runs; the plan does not.
    json a = from_file;
    a.erase("timing");
    from_stdin.erase("timing");
    for (json* j : {&a, &from_stdin}) {
      if (!j->contains("solver")) continue;
      for (auto& s : (*j)["solver"]["starts"]) s.erase("solve_ms");
    }
    EXPECT_EQ(a, from_stdin) << args;
  }
}

TEST_F(Cli, PrettyIsStillOneDocument) {
  const Outcome r = run("plan --pretty " + quote(example("seed-direct.json").string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(std::count(r.out.begin(), r.out.end(), '\n'), 10);
  EXPECT_FALSE(json::parse(r.out, nullptr, false).is_discarded());
}

TEST_F(Cli, InvalidJsonExitsTwo) {
  write_text(file("bad.json"), "{\"method\": \"direct\",");
  const json e = expect_failure(run("plan " + quote(file("bad.json").string())), 2, "invalid_json");
  EXPECT_TRUE(e.value("details", json::object()).contains("byte"));
  expect_failure(run("plan -", file("bad.json")), 2, "invalid_json");
}

TEST_F(Cli, InvalidRequestNamesTheField) {
  json j = seed("direct");
  j["obstacles"][1]["radius"] = -1;
  const json e = expect_failure(run("plan " + quote(request_file("r.json", j).string())), 2, "invalid_request");
  EXPECT_EQ(e.value("field", ""), "/obstacles/1/radius");
}

TEST_F(Cli, UnreadableFileExitsTwo) {
  const json e = expect_failure(run("plan " + quote(file("missing.json").string())), 2, "invalid_request");
  EXPECT_EQ(e.at("details").value("rule", ""), "readable");
  expect_failure(run("plan " + quote(dir_.string())), 2, "invalid_request");  // a directory
}

TEST_F(Cli, OversizedInputIsRefused) {
  write_text(file("big.json"), std::string((1 << 20) + 1, ' '));
  expect_failure(run("plan " + quote(file("big.json").string())), 3, "body_too_large");
}

TEST_F(Cli, StartOutOfLimitsExitsTwo) {
  json j = seed("direct");
  j["start"][0] = 3.0;
  const json e = expect_failure(run("plan " + quote(request_file("r.json", j).string())), 2, "start_out_of_limits");
  EXPECT_EQ(e.value("field", ""), "/start/0");
}

TEST_F(Cli, TargetInCollisionExitsTwo) {
  json j = seed("mpc");
  j["obstacles"][0] = {{"center", j["target"]}, {"radius", 0.05}};
  const json e = expect_failure(run("plan " + quote(request_file("r.json", j).string())), 2, "target_in_collision");
  EXPECT_EQ(e.value("field", ""), "/obstacles/0");
}

TEST_F(Cli, IterationLimitExitsThree) {
  json j = seed("direct");
  j["solver"] = {{"max_iterations", 1}};
  const json e = expect_failure(run("plan " + quote(request_file("r.json", j).string())), 3, "not_converged");
  EXPECT_EQ(e.at("details").value("max_iterations", 0), 1);
  EXPECT_TRUE(e.at("details").contains("ipopt_status"));
}

TEST_F(Cli, TimeLimitExitsFour) {
  json j = seed("direct");
  j["direct"]["terminal_time"] = 199.8;  // K = 1000, far more than 1 ms of work
  j["solver"] = {{"time_limit_ms", 1}};
  const json e = expect_failure(run("plan " + quote(request_file("r.json", j).string())), 4, "time_limit_exceeded");
  EXPECT_EQ(e.at("details").value("time_limit_ms", 0.0), 1.0);
}

TEST_F(Cli, MpcFailureCarriesItsTrajectory) {
  json j = seed("mpc");
  j["solver"] = {{"time_limit_ms", 1}};
  const json e = expect_failure(run("plan " + quote(request_file("r.json", j).string())), 4, "time_limit_exceeded");
  const json details = e.value("details", json::object());
  ASSERT_TRUE(details.contains("trajectory")) << details.dump();
  const json& t = details.at("trajectory");
  EXPECT_EQ(t.at("joints").size(), t.at("steps").get<std::size_t>() + 1);
}

TEST_F(Cli, CompareTabulatesDirectAndMpc) {
  const Outcome r = run("compare " + quote(example("seed-direct.json").string()) + " " +
                    quote(example("seed-mpc.json").string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  std::istringstream lines(r.out);
  std::string header, direct, mpc, extra;
  std::getline(lines, header);
  std::getline(lines, direct);
  std::getline(lines, mpc);
  EXPECT_FALSE(std::getline(lines, extra)) << "unexpected line: " << extra;
  for (const char* column : {"method", "status", "steps", "cost", "final distance m", "min clearance m", "iterations",
                             "solve ms"}) {
    EXPECT_NE(header.find(column), std::string::npos) << column;
  }
  EXPECT_NE(direct.find(" direct "), std::string::npos) << direct;
  EXPECT_NE(mpc.find(" mpc "), std::string::npos) << mpc;
}

TEST_F(Cli, CompareReportsFailuresWithoutStopping) {
  const Outcome r = run("compare " + quote(file("missing.json").string()) + " " + quote(example("seed-direct.json").string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("invalid_request"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(" direct "), std::string::npos) << r.out;
  EXPECT_EQ(json::parse(last_line(r.err), nullptr, false).at("error").at("code"), "invalid_request");
}

// ---------------------------------------------------------------------------------------------
// --server: the same output and exit codes, the service doing the planning

using armplan::testing::Canned;
using armplan::testing::ScriptedServer;

Canned served(int status, json body, std::map<std::string, std::string> headers = {}) {
  Canned c;
  c.status = status;
  c.body = body.dump();
  c.headers = std::move(headers);
  return c;
}

json service_error(const std::string& code, const std::string& field = {}, json details = json::object()) {
  json e = {{"code", code}, {"message", "scripted " + code}, {"details", std::move(details)}};
  if (!field.empty()) e["field"] = field;
  return {{"error", e}, {"request_id", "srv-" + code}};
}

class CliServer : public Cli {
 protected:
  // A real plan of the seed (in-process), as the service would answer it.
  json service_plan() {
    json body = expect_plan(run("plan " + quote(example("seed-direct.json").string())));
    body["request_id"] = "srv-plan";
    body["timing"]["queue_ms"] = 0.5;
    return body;
  }
  std::string server_arg(const ScriptedServer& server) const { return "--server " + quote(server.url()) + " "; }
};

TEST_F(CliServer, PlanPrintsTheServiceBodyAndSendsTheFileAsItIs) {
  const json body = service_plan();
  ScriptedServer server({served(200, body)});
  const fs::path request = example("seed-direct.json");
  const json printed = expect_plan(run("plan " + server_arg(server) + quote(request.string())));
  EXPECT_EQ(printed, body);
  const auto got = server.received();
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].method, "POST");
  EXPECT_EQ(got[0].path, "/v1/plan");
  EXPECT_EQ(got[0].body, read_text(request));
  EXPECT_EQ(got[0].request_id.rfind("armplan-cli-", 0), 0u) << got[0].request_id;

  // stdin, --server=URL, and --pretty.
  const json from_stdin = expect_plan(run("plan --server=" + quote(server.url()) + " -", request));
  EXPECT_EQ(from_stdin, body);
  const Outcome pretty = run("plan --pretty " + server_arg(server) + quote(request.string()));
  EXPECT_EQ(pretty.exit_code, 0) << pretty.err;
  EXPECT_GT(std::count(pretty.out.begin(), pretty.out.end(), '\n'), 10);
  EXPECT_EQ(json::parse(pretty.out), body);
}

TEST_F(CliServer, ServiceErrorsGiveTheTableExitCodes) {
  struct Case {
    int status;
    const char* code;
    const char* field;
    int exit_code;
  };
  for (const Case& c : {Case{400, "invalid_request", "/obstacles/1/radius", 2}, Case{400, "invalid_json", "", 2},
                        Case{422, "start_out_of_limits", "/start/0", 2}, Case{422, "infeasible", "", 3},
                        Case{504, "time_limit_exceeded", "", 4}, Case{500, "internal_error", "", 3},
                        Case{413, "body_too_large", "", 3}}) {
    SCOPED_TRACE(c.code);
    const json body = service_error(c.code, c.field, {{"rule", "scripted"}});
    ScriptedServer server({served(c.status, body)});
    const Outcome r = run("plan " + server_arg(server) + quote(example("seed-direct.json").string()));
    const json e = expect_failure(r, c.exit_code, c.code);
    EXPECT_EQ(e.value("field", ""), c.field);
    // The service's body as it came, request_id included, as stderr's last line.
    EXPECT_EQ(json::parse(last_line(r.err)), body);
    EXPECT_EQ(server.count(), 1u) << "not retried";
  }
}

TEST_F(CliServer, OverloadIsRetriedThenPlans) {
  const json body = service_plan();
  ScriptedServer server({served(429, service_error("overloaded")), served(503, service_error("shutting_down")), served(200, body)});
  EXPECT_EQ(expect_plan(run("plan " + server_arg(server) + quote(example("seed-direct.json").string()))), body);
  EXPECT_EQ(server.count(), 3u);
  const auto got = server.received();
  EXPECT_EQ(got[0].request_id, got[2].request_id);
}

TEST_F(CliServer, PersistentOverloadExitsThree) {
  ScriptedServer server({served(429, service_error("overloaded"))});
  const Outcome r = run("plan " + server_arg(server) + quote(example("seed-direct.json").string()));
  expect_failure(r, 3, "overloaded");
  EXPECT_EQ(server.count(), 4u);  // the client's default max_attempts
}

TEST_F(CliServer, UnreachableServerIsATransportError) {
  const std::string url = "http://127.0.0.1:" + std::to_string(armplan::testing::unused_port());
  const Outcome r = run("plan --server " + quote(url) + " " + quote(example("seed-direct.json").string()));
  const json e = expect_failure(r, 3, "transport_error");
  EXPECT_EQ(e.at("details").value("reason", ""), "connection");
  const json line = json::parse(last_line(r.err));
  EXPECT_EQ(line.value("request_id", "").rfind("armplan-cli-", 0), 0u) << line.dump();
}

TEST_F(CliServer, AnAnswerOutsideTheContractIsAnInvalidResponse) {
  Canned html;
  html.status = 502;
  html.body = "<html>Bad Gateway</html>";
  html.content_type = "text/html";
  ScriptedServer server({html});
  const json e = expect_failure(run("plan " + server_arg(server) + quote(example("seed-direct.json").string())), 3,
                                "invalid_response");
  EXPECT_EQ(e.at("details").value("http_status", 0), 502);
  server.set_script({served(200, json::array({1, 2}))});
  expect_failure(run("plan " + server_arg(server) + quote(example("seed-direct.json").string())), 3, "invalid_response");
}

// A 200 the client cannot read as a plan (api's parse_plan_response) is invalid_response for both
// commands: nothing printed as a plan, no abort.
TEST_F(CliServer, A200ThatIsNotAPlanIsAnInvalidResponse) {
  const std::string plan = service_plan().dump();
  const std::vector<std::string> bodies = {"{}", R"({"status":"optimal"})", plan.substr(0, plan.size() / 2), "[1,2,3]"};
  for (const std::string& body : bodies) {
    SCOPED_TRACE(body.substr(0, 60));
    ScriptedServer server({armplan::testing::respond(200, body)});
    const std::string request = quote(example("seed-direct.json").string());

    const json e = expect_failure(run("plan " + server_arg(server) + request), 3, "invalid_response");
    EXPECT_EQ(e.value("details", json::object()).value("http_status", 0), 200);

    const Outcome compared = run("compare " + server_arg(server) + request);
    EXPECT_EQ(compared.exit_code, 3) << compared.err;
    std::istringstream lines(compared.out);
    std::string header, row, extra;
    std::getline(lines, header);
    std::getline(lines, row);
    EXPECT_NE(row.find("invalid_response"), std::string::npos) << compared.out;
    EXPECT_FALSE(std::getline(lines, extra)) << "unexpected line: " << extra;
    const json line = json::parse(last_line(compared.err), nullptr, false);
    ASSERT_TRUE(line.is_object()) << compared.err;
    EXPECT_EQ(line.at("error").at("code"), "invalid_response") << line.dump();
    EXPECT_EQ(server.count(), 2u) << "not retried";
  }
}

// A server whose status line never ends: the CLI crashed (SIGSEGV, exit 139: cpp-httplib matches
// the status line with std::regex, whose recursion overflowed the stack) before the byte count
// stopped it. It now reports invalid_response (exit 3) once the line passes 1 KiB.
TEST_F(CliServer, AStatusLineThatDoesNotEndIsAnInvalidResponse) {
  const std::string flood(64 * 1024, 'A');
  armplan::testing::RawServer server("HTTP/1.1 200 ", [&](int fd) {
    pollfd p{fd, POLLOUT, 0};
    if (::poll(&p, 1, 100) <= 0) return true;
    return ::send(fd, flood.data(), flood.size(), MSG_NOSIGNAL | MSG_DONTWAIT) > 0 || errno == EAGAIN;
  });
  const Outcome r = run("plan --server " + quote(server.url()) + " " + quote(example("seed-direct.json").string()));
  const json e = expect_failure(r, 3, "invalid_response");
  EXPECT_EQ(e.value("details", json::object()).value("reason", ""), "response_too_large") << e.dump();
}

// A server that never stops sending (here 512 MiB, 64 times the client's limit): the CLI stops
// reading at the limit and reports invalid_response at once, its memory bounded.
TEST_F(CliServer, AnAnswerThatDoesNotEndIsAnInvalidResponse) {
  const std::string request = example("seed-direct.json").string();
  // The CLI's own footprint (which the sanitizers multiply), answering a small error body.
  ScriptedServer small({served(422, service_error("infeasible"))});
  long baseline_kib = -1;
  EXPECT_EQ(run_measured({"plan", "--server", small.url(), request}, baseline_kib).exit_code, 3);
  ASSERT_GT(baseline_kib, 0);

  Canned endless = armplan::testing::respond(200, "[0.12345678901234567," + std::string(1 << 16, ' '));
  endless.stream_bytes = std::size_t{512} << 20;
  ScriptedServer server({endless});
  for (const char* command : {"plan", "compare"}) {
    SCOPED_TRACE(command);
    long max_rss_kib = -1;
    const auto start = std::chrono::steady_clock::now();
    const Outcome r = run_measured({command, "--server", server.url(), request}, max_rss_kib);
    const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (std::string(command) == "plan") {
      const json e = expect_failure(r, 3, "invalid_response");
      EXPECT_EQ(e.value("details", json::object()).value("reason", ""), "response_too_large") << e.dump();
    } else {
      EXPECT_EQ(r.exit_code, 3) << r.err;
      EXPECT_NE(r.out.find("invalid_response"), std::string::npos) << r.out;
      EXPECT_EQ(json::parse(last_line(r.err), nullptr, false).value("error", json::object()).value("code", ""),
                "invalid_response");
    }
    // The 8 MiB the client holds at most, as the string grows to it, and the sockets' buffers. The
    // sanitizers shadow what is touched (TSan ~4x, measured 83 MiB here); unbounded, the 512 MiB
    // streamed would be far beyond either bound.
    const long allowed_kib = (std::getenv("ARMPLAN_TEST_SANITIZED") ? 256L : 64L) << 10;
    EXPECT_LT(max_rss_kib - baseline_kib, allowed_kib) << "peak RSS " << max_rss_kib << " KiB, " << baseline_kib
                                                       << " KiB answering a small error";
    EXPECT_LT(elapsed_s, 30.0);
    std::cout << "[ measured ] " << command << ": peak RSS " << max_rss_kib << " KiB (small error: " << baseline_kib
              << " KiB), " << elapsed_s << " s\n";
  }
  EXPECT_EQ(server.count(), 2u) << "not retried";
  EXPECT_LT(server.streamed_bytes(), std::size_t{128} << 20) << "the CLI read on";
}

TEST_F(CliServer, BadServerOptionsAreUsageErrors) {
  for (const char* args : {"plan --server", "plan --server 'ftp://host' x.json", "compare --server", "compare --server= a.json"}) {
    const Outcome r = run(args);
    const json e = expect_failure(r, 2, "invalid_request");
    EXPECT_EQ(e.value("details", json::object()).value("rule", ""), "usage") << args;
  }
}

TEST_F(CliServer, LocalInputErrorsNeverReachTheServer) {
  ScriptedServer server;
  const json e = expect_failure(run("plan " + server_arg(server) + quote(file("missing.json").string())), 2, "invalid_request");
  EXPECT_EQ(e.at("details").value("rule", ""), "readable");
  EXPECT_EQ(server.count(), 0u);
}

TEST_F(CliServer, OversizedInputIsRefusedAsInProcess) {
  ScriptedServer server;
  write_text(file("big.json"), std::string((1 << 20) + 1, ' '));
  const json e = expect_failure(run("plan " + server_arg(server) + quote(file("big.json").string())), 3, "body_too_large");
  EXPECT_EQ(e.at("details").value("limit_bytes", 0), 1 << 20);
  EXPECT_EQ(server.count(), 0u);
}

TEST_F(CliServer, CompareTabulatesWhatTheServiceAnswers) {
  ScriptedServer server({served(200, service_plan()), served(422, service_error("infeasible", "", {{"ipopt_status", "x"}}))});
  const Outcome r = run("compare " + server_arg(server) + quote(example("seed-direct.json").string()) + " " +
                        quote(example("seed-mpc.json").string()));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  std::istringstream lines(r.out);
  std::string header, direct, failed;
  std::getline(lines, header);
  std::getline(lines, direct);
  std::getline(lines, failed);
  EXPECT_NE(direct.find(" direct "), std::string::npos) << direct;
  EXPECT_NE(failed.find("infeasible"), std::string::npos) << failed;
  EXPECT_EQ(json::parse(last_line(r.err)).at("error").at("code"), "infeasible");
  EXPECT_EQ(server.count(), 2u);
}

// The seed plans hold under the independent checker (its own forward kinematics, figures recomputed).
class VerifySeed : public Cli, public ::testing::WithParamInterface<const char*> {};

TEST_P(VerifySeed, PassesVerifyPlan) {
  ARMPLAN_NEED_INDEPENDENT_CHECKER();
  const fs::path shared(armplan::testing::shared_dir());
  const fs::path checker = armplan::testing::independent_checker();
  const fs::path request = timed(shared / "examples" / (std::string("seed-") + GetParam() + ".json"));
  const Outcome r = run("plan " + quote(request.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  write_text(file("response.json"), r.out);
  const std::string command = "/usr/bin/python3 " + quote(checker.string()) + " " + quote(request.string()) + " " +
                              quote(file("response.json").string()) + " >" + quote(file("verify.txt").string()) + " 2>&1";
  const int status = std::system(command.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << read_text(file("verify.txt"));
}

INSTANTIATE_TEST_SUITE_P(Seed, VerifySeed, ::testing::Values("direct", "mpc"));

}  // namespace
