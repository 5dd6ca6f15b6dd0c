// armplan-server's options (CLI11 over ServerConfig): flags, their variables, bounds and defaults.
#include <gtest/gtest.h>

#include <cstdlib>
#include <regex>
#include <sstream>

#include "armplan/api/limits.hpp"
#include "armplan/server/config.hpp"

namespace armplan::server {
namespace {

// Sets a variable for one test and removes it after, so that tests stay independent.
struct ScopedEnv {
  const char* name;
  ScopedEnv(const char* n, const char* value) : name(n) { ::setenv(n, value, 1); }
  ~ScopedEnv() { ::unsetenv(name); }
};

std::optional<std::string> parse(const std::vector<std::string>& args, ServerConfig& c) {
  bool help = false;
  return parse_config(args, c, help);
}

TEST(Config, DefaultsAreServerConfigs) {
  ServerConfig c;
  ASSERT_EQ(parse({"--workers", "2"}, c), std::nullopt);
  const ServerConfig defaults;
  EXPECT_EQ(c.host, defaults.host);
  EXPECT_EQ(c.port, defaults.port);
  EXPECT_EQ(c.queue, defaults.queue);
  EXPECT_EQ(c.max_body_bytes, static_cast<long>(api::limits::kMaxBodyBytes));
  EXPECT_EQ(c.default_time_limit_ms, defaults.default_time_limit_ms);
  EXPECT_EQ(reserved_workers_of(c), 1);
  EXPECT_EQ(heavy_queue_of(c), 1);
}

TEST(Config, FlagsInBothFormsAndVariablesWithFlagsWinning) {
  ScopedEnv port("ARMPLAN_PORT", "9100");
  ScopedEnv queue("ARMPLAN_QUEUE", "7");
  ServerConfig c;
  ASSERT_EQ(parse({"--port=9200", "--log-format", "json", "--workers", "3"}, c), std::nullopt);
  EXPECT_EQ(c.port, 9200);  // the flag over the variable
  EXPECT_EQ(c.queue, 7);    // the variable over the default
  EXPECT_EQ(c.log_format, "json");
  EXPECT_EQ(c.workers, 3);
}

TEST(Config, RefusalsNameTheOption) {
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{"--port", "70000"},
                                             {"--workers", "zero"},
                                             {"--max-body-bytes", "1048577"},
                                             {"--max-time-limit-ms", "60001"},
                                             {"--log-level", "loud"},
                                             {"--worker-nice", "20"},
                                             {"--worker-nice", "-1"},
                                             {"--spare-after-ms", "-1"},
                                             {"--host", ""}}) {
    ServerConfig c;
    const auto why = parse(args, c);
    ASSERT_TRUE(why.has_value()) << args[0];
    EXPECT_NE(why->find(args[0]), std::string::npos) << *why;
  }
  ServerConfig c;
  const auto unknown = parse({"--frobnicate"}, c);
  ASSERT_TRUE(unknown.has_value());
  EXPECT_NE(unknown->find("--frobnicate"), std::string::npos) << *unknown;
  ScopedEnv bad("ARMPLAN_QUEUE", "-1");
  ServerConfig e;
  EXPECT_TRUE(parse({}, e).has_value()) << "a variable's bad value is refused like a flag's";
}

TEST(Config, RulesAcrossOptions) {
  ServerConfig c;
  EXPECT_TRUE(parse({"--workers", "2", "--reserved-workers", "2"}, c).has_value());
  ServerConfig d;
  EXPECT_TRUE(parse({"--default-time-limit-ms", "20000", "--max-time-limit-ms", "10000"}, d).has_value());
}

TEST(Config, HelpListsEveryOptionWithItsVariableAndDefault) {
  ServerConfig c;
  bool help = false;
  ASSERT_EQ(parse_config({"--help"}, c, help), std::nullopt);
  EXPECT_TRUE(help);
  const std::string text = usage_text();
  const std::regex line(R"(^  --([a-z-]+) .*\(Env:ARMPLAN_([A-Z_]+)\)$)");
  int options = 0;
  std::istringstream lines(text);
  for (std::string l; std::getline(lines, l);) {
    std::smatch m;
    if (!std::regex_match(l, m, line)) continue;
    ++options;
    std::string variable = m[1].str();
    for (char& ch : variable) ch = ch == '-' ? '_' : static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    EXPECT_EQ(variable, m[2].str()) << l;
  }
  EXPECT_EQ(options, 20) << text;
  EXPECT_NE(text.find("--port INT:INT in [0 - 65535]=8080 (Env:ARMPLAN_PORT)"), std::string::npos) << text;
}

}  // namespace
}  // namespace armplan::server
