// The CLI from the outside: each test runs the armplan binary through the shell and checks its exit
// code, that stdout carries only the response and that a failure's error body is stderr's last line.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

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

fs::path example(const std::string& name) { return fs::path(ARMPLAN_SOURCE_DIR) / "examples" / name; }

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
    EXPECT_NE(r.out.find("usage: armplan"), std::string::npos) << args;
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
    EXPECT_NE(r.err.find("usage: armplan"), std::string::npos) << args;
    EXPECT_EQ(e.value("details", json::object()).value("rule", ""), "usage") << args;
  }
}

TEST_F(Cli, PlansAFile) {
  const json body = expect_plan(run("plan " + quote(example("seed-direct.json").string())));
  EXPECT_EQ(body.value("method", ""), "direct");
  const std::string status = body.value("status", "");
  EXPECT_TRUE(status == "optimal" || status == "acceptable") << status;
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

// The seed plans hold under the independent checker (its own forward kinematics, figures recomputed).
class VerifySeed : public Cli, public ::testing::WithParamInterface<const char*> {};

TEST_P(VerifySeed, PassesVerifyPlan) {
  const fs::path shared(ARMPLAN_SHARED_DIR);
  const fs::path checker = shared / "tools" / "verify_plan.py";
  if (!fs::exists(checker)) GTEST_SKIP() << "no " << checker << " (shared/ is not next to the repository)";
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 with numpy is required (apt-get install python3-numpy)";
  }
  const fs::path request = shared / "examples" / (std::string("seed-") + GetParam() + ".json");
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
