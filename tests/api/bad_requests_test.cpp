// The bad-request corpus (bad_requests.json): every case gives its code AND its field, a documented
// error body, and neither a crash nor an exception.

#include <gtest/gtest.h>

#include <cctype>
#include <set>

#include "armplan/api/api.hpp"
#include "test_util.hpp"

namespace armplan::api::test {
namespace {

class BadRequest : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadRequest, GivesItsCodeAndField) {
  const BadCase& c = GetParam();
  const Expected<PlanRequest> r = parse_plan_request(c.body);
  ASSERT_FALSE(r.has_value()) << c.name << " was accepted: " << c.body;
  const ApiError& e = r.error();
  EXPECT_EQ(to_string(e.code), c.code) << e.message;
  EXPECT_EQ(e.field, c.field) << e.message;
  ASSERT_TRUE(e.details.is_object());
  EXPECT_FALSE(e.message.empty());
  if (e.code == ErrorCode::invalid_request) {
    // The rule is named in details and the field in the message.
    ASSERT_TRUE(e.details.contains("rule")) << e.message;
    EXPECT_TRUE(e.details.at("rule").is_string());
    if (!e.field.empty()) {
      EXPECT_EQ(e.message.rfind(e.field, 0), 0u) << e.message;
    }
  }
  if (e.code == ErrorCode::invalid_json) {
    EXPECT_TRUE(e.details.at("byte").is_number_unsigned()) << e.details.dump();
  }
  // And the body the server would send reads back to the same error.
  const std::optional<ApiError> back = parse_error_body(error_body(e));
  ASSERT_TRUE(back.has_value()) << error_body(e).dump();
  EXPECT_EQ(back->code, e.code);
  EXPECT_EQ(back->field, e.field);
  EXPECT_EQ(back->details, e.details);
}

std::string test_name(const ::testing::TestParamInfo<BadCase>& info) {
  std::string name;
  for (const char ch : info.param.name) name += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadRequest, ::testing::ValuesIn(load_bad_requests()), test_name);

TEST(BadRequestCorpus, IsLargeAndNamesAreUnique) {
  const std::vector<BadCase> cases = load_bad_requests();
  EXPECT_GE(cases.size(), 40u);
  std::set<std::string> names;
  for (const auto& c : cases) EXPECT_TRUE(names.insert(test_name({c, 0})).second) << "duplicate name " << c.name;
}

// The base the corpus patches is itself valid: each case fails for its own reason only.
TEST(BadRequestCorpus, BaseAndChainAreValid) {
  const nlohmann::json doc = nlohmann::json::parse(read_text(std::string(ARMPLAN_API_TEST_DIR) + "/bad_requests.json"));
  const Expected<PlanRequest> base = parse_plan_request(doc.at("base").dump());
  EXPECT_TRUE(base.has_value()) << (base ? "" : base.error().message);
  nlohmann::json chain = doc.at("base");
  chain["arm"] = doc.at("chain");
  chain["start"] = {0.3, -0.2};
  chain["target"] = {0.5, 0.5, 0.0};
  chain["obstacles"] = nlohmann::json::array();
  const Expected<PlanRequest> with_chain = parse_plan_request(chain.dump());
  EXPECT_TRUE(with_chain.has_value()) << (with_chain ? "" : with_chain.error().message);
  // With the base's obstacles too: the chain brings its collision spheres.
  chain["obstacles"] = doc.at("base").at("obstacles");
  const Expected<PlanRequest> with_obstacles = parse_plan_request(chain.dump());
  EXPECT_TRUE(with_obstacles.has_value()) << (with_obstacles ? "" : with_obstacles.error().message);
}

// Whatever the bytes, parse_plan_request answers (no crash, no exception): every prefix of a full
// request and every single-byte corruption of it.
TEST(BadRequestCorpus, TruncatedAndCorruptedBodiesNeverThrow) {
  const std::string full = example("full-request.json");
  const std::size_t end = full.rfind('}');  // every shorter prefix is unfinished JSON
  for (std::size_t n = 0; n <= end; ++n) {
    const Expected<PlanRequest> r = parse_plan_request(std::string_view(full).substr(0, n));
    ASSERT_FALSE(r.has_value()) << "prefix of " << n << " bytes accepted";
    EXPECT_EQ(r.error().code, ErrorCode::invalid_json) << n << ": " << r.error().message;
  }
  const char replacements[] = {'\0', '"', '{', ']', ',', '9', '-', 'e', '\xff', ' '};
  for (std::size_t i = 0; i < full.size(); i += 3) {
    for (const char ch : replacements) {
      std::string body = full;
      body[i] = ch;
      const Expected<PlanRequest> r = parse_plan_request(body);
      if (!r) {
        EXPECT_NE(r.error().code, ErrorCode::internal_error) << r.error().message;
        EXPECT_TRUE(r.error().field.empty() || r.error().field[0] == '/');
      }
    }
  }
}

}  // namespace
}  // namespace armplan::api::test

namespace armplan::api::test {
namespace {

// An unknown member with a 900 KB name is named exactly once (the field), not echoed in the message.
TEST(BadRequestEcho, AHugeUnknownKeyIsEchoedOnce) {
  const std::string key(900 * 1024, 'k');
  const Expected<PlanRequest> r =
      parse_plan_request(R"({"method": "direct", "start": [0, 0, 0], "target": [0.5, 0, 0.5], ")" + key + R"(": 1})");
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().field, "/" + key);
  const std::string body = dump_json(error_body(r.error()));
  EXPECT_LT(body.size(), key.size() + 2048) << "the key appears more than once";
  EXPECT_NE(r.error().message.find("921600 characters"), std::string::npos) << r.error().message.substr(0, 200);
}

}  // namespace
}  // namespace armplan::api::test
