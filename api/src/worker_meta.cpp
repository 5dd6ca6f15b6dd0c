#include "armplan/api/worker_meta.hpp"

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

}  // namespace armplan::api
