// The metadata a server worker sends with each answer: what armplan-worker writes reads back, and
// anything else is refused (the server then replaces that worker) instead of throwing.

#include "armplan/api/worker_meta.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "armplan/api/request.hpp"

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

TEST(WorkerAnswerMeta, WhatIsWrittenReadsBack) {
  WorkerAnswerMeta m;
  m.http_status = 200;
  m.method = "mpc";
  m.status = "reached";
  m.linear_solver = "armplan_ldl";
  m.iterations = 321;
  m.linear_solver_fallbacks = 2;
  m.solve_ms = 12.25;
  m.total_ms = 13.5;
  m.worker_ms = 14.75;
  m.recycle = true;
  const Expected<WorkerAnswerMeta> back = parse_worker_answer_meta(worker_answer_meta_text(m));
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(back->http_status, 200);
  EXPECT_EQ(back->method, "mpc");
  EXPECT_EQ(back->status, "reached");
  EXPECT_EQ(back->linear_solver, "armplan_ldl");
  EXPECT_EQ(back->iterations, 321);
  EXPECT_EQ(back->linear_solver_fallbacks, 2);
  EXPECT_DOUBLE_EQ(back->solve_ms, 12.25);
  EXPECT_DOUBLE_EQ(back->total_ms, 13.5);
  EXPECT_DOUBLE_EQ(back->worker_ms, 14.75);
  EXPECT_TRUE(back->recycle);
  m = WorkerAnswerMeta{};
  m.http_status = 400;
  m.code = "invalid_json";
  const Expected<WorkerAnswerMeta> refusal = parse_worker_answer_meta(worker_answer_meta_text(m));
  ASSERT_TRUE(refusal.has_value());
  EXPECT_EQ(refusal->code, "invalid_json");
  EXPECT_FALSE(refusal->recycle);
}

TEST(WorkerJobMeta, WhatIsWrittenReadsBackAndAnythingElseGivesDefaults) {
  const WorkerJobMeta m = parse_worker_job_meta(worker_job_meta_text({"req-7", 250.5, 3.25}));
  EXPECT_EQ(m.request_id, "req-7");
  EXPECT_DOUBLE_EQ(m.time_limit_ms, 250.5);
  EXPECT_DOUBLE_EQ(m.queue_ms, 3.25);
  for (const char* bad : {"", "[1]", "{\"request_id\": 5, \"time_limit_ms\": \"x\"}", "{\"queue_ms\""}) {
    const WorkerJobMeta d = parse_worker_job_meta(bad);
    EXPECT_TRUE(d.request_id.empty()) << bad;
    EXPECT_EQ(d.time_limit_ms, 0.0) << bad;
  }
}

std::string seed_direct_text() {
  std::ifstream in(std::string(ARMPLAN_SOURCE_DIR) + "/examples/seed-direct.json");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The service's envelope is added here, not in the worker: request_id always, timing.queue_ms on a
// plan; the job's time limit replaces the request's.
TEST(AnswerWorkerJob, AddsTheServiceEnvelopeAndAppliesTheTimeLimit) {
  Planner planner;
  const WorkerAnswer plan = answer_worker_job(worker_job_meta_text({"id-1", 60000, 1.5}), seed_direct_text(), planner);
  EXPECT_EQ(plan.meta.http_status, 200);
  EXPECT_EQ(plan.meta.status, "optimal");
  EXPECT_EQ(plan.meta.method, "direct");
  EXPECT_GT(plan.meta.iterations, 0);
  const nlohmann::json body = nlohmann::json::parse(plan.body);
  EXPECT_EQ(body["request_id"], "id-1");
  EXPECT_EQ(body["timing"]["queue_ms"], 1.5);

  const WorkerAnswer bad = answer_worker_job(worker_job_meta_text({"id-2", 60000, 0.0}), "{", planner);
  EXPECT_EQ(bad.meta.http_status, 400);
  EXPECT_EQ(bad.meta.code, "invalid_json");
  const nlohmann::json error = nlohmann::json::parse(bad.body);
  EXPECT_EQ(error["request_id"], "id-2");
  EXPECT_EQ(error["error"]["code"], "invalid_json");

  std::string slow = seed_direct_text();
  slow.replace(slow.find("5.0"), 3, "199.8");  // K = 1000: far more than a millisecond
  const WorkerAnswer late = answer_worker_job(worker_job_meta_text({"id-3", 1.0, 0.0}), slow, planner);
  EXPECT_EQ(late.meta.http_status, 504) << late.body.substr(0, 200);
  EXPECT_EQ(late.meta.code, "time_limit_exceeded");
}

TEST(ServiceRequest, SaysWhetherTheBodySetItsTimeLimit) {
  const Expected<ServiceRequest> without = parse_service_request(seed_direct_text());
  ASSERT_TRUE(without.has_value());
  EXPECT_FALSE(without->time_limit_ms.has_value());
  nlohmann::json j = nlohmann::json::parse(seed_direct_text());
  j["solver"]["time_limit_ms"] = 1234;
  const Expected<ServiceRequest> with = parse_service_request(j.dump());
  ASSERT_TRUE(with.has_value());
  EXPECT_EQ(with->time_limit_ms, 1234.0);
  EXPECT_EQ(with->plan.solver.time_limit_ms, 1234.0);
  j["solver"]["time_limit_ms"] = 0;
  const Expected<ServiceRequest> refused = parse_service_request(j.dump());
  ASSERT_FALSE(refused.has_value());
  EXPECT_EQ(refused.error().field, "/solver/time_limit_ms");
}

}  // namespace
}  // namespace armplan::api
