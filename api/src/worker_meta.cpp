#include "armplan/api/worker_meta.hpp"

#include "armplan/api/plan_json.hpp"
#include "json_read.hpp"

namespace armplan::api {

using namespace detail;

Expected<WorkerAnswerMeta> parse_worker_answer_meta(std::string_view text) {
  try {
    const json m = json::parse(text, nullptr, false);
    if (m.is_discarded())
      return make_error(ErrorCode::internal_error, "the worker's answer metadata is not JSON");
    require_object(m, "");
    WorkerAnswerMeta meta;
    meta.http_status = read_integer(required_member(m, "", "http_status"), "/http_status", 100, 599);
    auto text_of = [&](std::string_view key, std::string& out) {
      if (const json* v = find_member(m, key)) out = read_string(*v, child(std::string(), key));
    };
    auto count_of = [&](std::string_view key, int& out) {
      if (const json* v = find_member(m, key))
        out = read_integer(*v, child(std::string(), key), 0, 2147483647);
    };
    text_of("code", meta.code);
    text_of("method", meta.method);
    text_of("status", meta.status);
    text_of("linear_solver", meta.linear_solver);
    count_of("iterations", meta.iterations);
    count_of("linear_solver_fallbacks", meta.linear_solver_fallbacks);
    if (const json* v = find_member(m, "recycle")) meta.recycle = read_bool(*v, "/recycle");
    if (const json* v = find_member(m, "total_ms"))
      meta.total_ms = read_number(*v, "/total_ms", closed(0.0, 1e308));
    if (const json* v = find_member(m, "worker_ms"))
      meta.worker_ms = read_number(*v, "/worker_ms", closed(0.0, 1e308));
    if (const json* v = find_member(m, "solve_ms"))
      meta.solve_ms = read_number(*v, "/solve_ms", closed(0.0, 1e308));
    return meta;
  } catch (const ReadError& e) {
    ApiError error = e.error;
    error.code = ErrorCode::internal_error;
    error.field.clear();  // a member of the metadata, not of any request
    error.message = "the worker's answer metadata is malformed: " + error.message;
    return error;
  } catch (const std::exception& e) {
    return make_error(ErrorCode::internal_error,
                      std::string("the worker's answer metadata could not be read: ") + e.what());
  }
}

std::string worker_answer_meta_text(const WorkerAnswerMeta& meta) {
  json m = {{"http_status", meta.http_status}};
  if (!meta.code.empty()) m["code"] = meta.code;
  if (!meta.method.empty()) m["method"] = meta.method;
  if (!meta.status.empty()) {
    m["status"] = meta.status;
    m["iterations"] = meta.iterations;
    m["solve_ms"] = meta.solve_ms;
    m["total_ms"] = meta.total_ms;
    m["linear_solver"] = meta.linear_solver;
    m["linear_solver_fallbacks"] = meta.linear_solver_fallbacks;
  }
  m["worker_ms"] = meta.worker_ms;
  if (meta.recycle) m["recycle"] = true;
  return m.dump();
}

std::string worker_job_meta_text(const WorkerJobMeta& meta) {
  return json{{"request_id", meta.request_id}, {"time_limit_ms", meta.time_limit_ms}, {"queue_ms", meta.queue_ms}}.dump();
}

WorkerJobMeta parse_worker_job_meta(std::string_view text) noexcept {
  WorkerJobMeta meta;
  try {
    const json m = json::parse(text, nullptr, false);
    if (!m.is_object()) return meta;
    if (const json* v = find_member(m, "request_id"); v && v->is_string()) meta.request_id = v->get<std::string>();
    if (const json* v = find_member(m, "time_limit_ms"); v && v->is_number()) meta.time_limit_ms = v->get<double>();
    if (const json* v = find_member(m, "queue_ms"); v && v->is_number()) meta.queue_ms = v->get<double>();
  } catch (...) {
  }
  return meta;
}

WorkerAnswer answer_worker_job(std::string_view meta_text, std::string_view body, Planner& planner,
                               const std::function<void()>& on_planned) noexcept {
  const WorkerJobMeta job = parse_worker_job_meta(meta_text);
  WorkerAnswer answer;
  try {
    PlanJsonOptions options;
    if (job.time_limit_ms > 0.0) options.time_limit_ms = job.time_limit_ms;
    options.on_planned = on_planned;
    PlanJsonOutcome outcome = plan_json(body, planner, options);
    WorkerAnswerMeta& m = answer.meta;
    m.http_status = outcome.response.http_status;
    if (outcome.response.error) m.code = std::string(to_string(*outcome.response.error));
    if (outcome.method) m.method = armplan::to_string(*outcome.method);
    if (outcome.result) {
      m.status = armplan::to_string(outcome.result->status);
      m.iterations = outcome.result->iterations;
      m.solve_ms = outcome.result->solve_ms;
      m.total_ms = outcome.result->total_ms;
      m.linear_solver = armplan::to_string(outcome.result->linear_solver);
      m.linear_solver_fallbacks = outcome.result->linear_solver_fallbacks;
    }
    json& response = outcome.response.body;
    if (!job.request_id.empty()) response["request_id"] = job.request_id;
    if (outcome.response.http_status == 200) response["timing"]["queue_ms"] = job.queue_ms;
    answer.body = dump_json(response);
  } catch (...) {
    // Out of memory, most likely: an answer that needs no JSON library.
    answer.meta = WorkerAnswerMeta{};
    answer.meta.http_status = 500;
    answer.meta.code = "internal_error";
    static const char kBody[] = R"({"error":{"code":"internal_error","details":{},"message":"the answer could not be written"})";
    // A request id is printable ASCII without quotes or backslashes (the server makes it so). Should
    // even this throw, noexcept ends the worker, and the server answers 500 and replaces it.
    answer.body = std::string(kBody) + (job.request_id.empty() ? "" : ",\"request_id\":\"" + job.request_id + "\"") + "}";
  }
  return answer;
}

}  // namespace armplan::api
