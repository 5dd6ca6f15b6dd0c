// The one table: code -> HTTP status and CLI exit code.

#include <gtest/gtest.h>

#include <set>

#include "armplan/api/api.hpp"
#include "armplan/api/service_bodies.hpp"

namespace armplan::api {
namespace {

TEST(ErrorTable, IsIndexedByTheEnumAndNamesAreUnique) {
  std::set<std::string_view> names;
  for (std::size_t i = 0; i < kErrorCodes.size(); ++i) {
    EXPECT_EQ(static_cast<std::size_t>(kErrorCodes[i].code), i);
    EXPECT_TRUE(names.insert(kErrorCodes[i].name).second) << kErrorCodes[i].name;
    EXPECT_EQ(error_code_from_string(kErrorCodes[i].name), kErrorCodes[i].code);
  }
  EXPECT_FALSE(error_code_from_string("nope").has_value());
  EXPECT_EQ(kErrorCodes.back().code, ErrorCode::internal_error);
}

TEST(ErrorTable, StatusesAndExitCodesAreTheContract) {
  struct Row {
    const char* name;
    int http;
    int exit;
  };
  const Row expected[] = {
      {"invalid_json", 400, 2},          {"invalid_request", 400, 2},       {"start_out_of_limits", 422, 2},
      {"start_in_collision", 422, 2},    {"target_in_collision", 422, 2},   {"infeasible", 422, 3},
      {"not_converged", 422, 3},         {"solver_failed", 422, 3},         {"time_limit_exceeded", 504, 4},
      {"body_too_large", 413, 3},        {"unsupported_media_type", 415, 3}, {"not_found", 404, 3},
      {"method_not_allowed", 405, 3},    {"overloaded", 429, 3},            {"shutting_down", 503, 3},
      {"request_timeout", 408, 3},       {"headers_too_large", 431, 3},     {"not_implemented", 501, 3},
      {"http_version_not_supported", 505, 3},                                {"internal_error", 500, 3},
  };
  ASSERT_EQ(std::size(expected), kErrorCodes.size());
  for (const Row& row : expected) {
    const std::optional<ErrorCode> code = error_code_from_string(row.name);
    ASSERT_TRUE(code.has_value()) << row.name;
    EXPECT_EQ(http_status(*code), row.http) << row.name;
    EXPECT_EQ(exit_code(*code), row.exit) << row.name;
  }
}

TEST(ErrorTable, DumpNeverThrowsOnBadUtf8) {
  const ApiError e = make_error(ErrorCode::invalid_request, "cannot read \xff\xfe.json");
  EXPECT_NO_THROW(dump_json(error_body(e)));
}

// armplan-server's log lines: JSON objects callers parse (the "listening" line gives the port),
// and the same fields as key=value text.
TEST(LogLines, JsonAndTextCarryTheSameFields) {
  const LogFields fields = {{"port", 8080}, {"host", "127.0.0.1"}, {"heavy_work", 2e6}, {"drained", true},
                            {"request_id", std::string("r-1")}};
  const nlohmann::json line = nlohmann::json::parse(json_log_line("listening", "info", 12.5, fields));
  EXPECT_EQ(line.at("event"), "listening");
  EXPECT_EQ(line.at("level"), "info");
  EXPECT_EQ(line.at("ts"), 12.5);
  EXPECT_EQ(line.at("port"), 8080);
  EXPECT_TRUE(line.at("port").is_number_integer());
  EXPECT_EQ(line.at("host"), "127.0.0.1");  // a literal is text, not a flag
  EXPECT_EQ(line.at("drained"), true);
  EXPECT_EQ(line.at("heavy_work"), 2e6);
  EXPECT_EQ(text_log_line("listening", fields),
            "listening drained=true heavy_work=2000000.0 host=127.0.0.1 port=8080 request_id=r-1");
}

}  // namespace
}  // namespace armplan::api
