// The metadata a server worker sends with each answer: what armplan-worker writes reads back, and
// anything else is refused (the server then replaces that worker) instead of throwing.

#include "armplan/api/worker_meta.hpp"

#include <gtest/gtest.h>

namespace armplan::api {
namespace {

TEST(WorkerAnswerMeta, ReadsWhatTheWorkerWrites) {
  const Expected<WorkerAnswerMeta> m = parse_worker_answer_meta(
      R"({"http_status":200,"method":"direct","status":"optimal","iterations":13,"solve_ms":4.5,)"
      R"("total_ms":5.0,"linear_solver":"mumps","linear_solver_fallbacks":1})");
  ASSERT_TRUE(m.has_value()) << m.error().message;
  EXPECT_EQ(m->http_status, 200);
  EXPECT_EQ(m->method, "direct");
  EXPECT_EQ(m->status, "optimal");
  EXPECT_EQ(m->iterations, 13);
  EXPECT_DOUBLE_EQ(m->solve_ms, 4.5);
  EXPECT_EQ(m->linear_solver, "mumps");
  EXPECT_EQ(m->linear_solver_fallbacks, 1);
  EXPECT_TRUE(m->code.empty());

  const Expected<WorkerAnswerMeta> refusal =
      parse_worker_answer_meta(R"({"http_status":422,"code":"start_out_of_limits"})");
  ASSERT_TRUE(refusal.has_value());
  EXPECT_EQ(refusal->code, "start_out_of_limits");
  EXPECT_EQ(refusal->iterations, 0);
}

TEST(WorkerAnswerMeta, RefusesAnythingElseWithoutThrowing) {
  for (const char* text :
       {"", "{not json", "[]", "{}", R"({"http_status":"200"})", R"({"http_status":200.5})",
        R"({"http_status":99})", R"({"http_status":600})", R"({"http_status":500,"code":7})",
        R"({"http_status":200,"method":null})", R"({"http_status":200,"iterations":-1})",
        R"({"http_status":200,"iterations":"13"})", R"({"http_status":200,"solve_ms":"1"})",
        R"({"http_status":200,"linear_solver_fallbacks":1e30})"}) {
    const Expected<WorkerAnswerMeta> m = parse_worker_answer_meta(text);
    ASSERT_FALSE(m.has_value()) << text;
    EXPECT_EQ(m.error().code, ErrorCode::internal_error) << text;
    EXPECT_FALSE(m.error().message.empty()) << text;
  }
}

}  // namespace
}  // namespace armplan::api
