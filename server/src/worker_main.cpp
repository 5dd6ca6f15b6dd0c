// armplan-worker: one planning process of the server's pool. It owns one Planner (its Ipopt
// application and NLP structures) and answers plan frames on fd 3 until the server closes it.
//
// Why a process and not a thread (docs/design.md): a process contains a crash -- the server
// answers that one request and respawns -- and Debian's MUMPS, the fallback linear solver, is not
// reentrant.
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "armplan/api/api.hpp"
#include "armplan/server/frame.hpp"
#include "armplan/solver/heap.hpp"

namespace {

constexpr int kChannelFd = 3;

}  // namespace

int main(int argc, char** argv) {
  // Die with the server, and leave SIGINT/SIGTERM to it: a Ctrl-C reaches the whole process group,
  // and the server drains its requests before it closes our channel.
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (argc > 1 && std::atol(argv[1]) != static_cast<long>(::getppid())) return 1;  // the server is already gone
  ::signal(SIGINT, SIG_IGN);
  ::signal(SIGTERM, SIG_IGN);
  ::signal(SIGPIPE, SIG_IGN);
  armplan::configure_process_heap();
  armplan::Planner planner;
  using armplan::server::FrameStatus;
  std::string meta_text, body;
  for (;;) {
    if (armplan::server::take_job(kChannelFd, meta_text, body) != FrameStatus::ok) return 0;
    const nlohmann::json meta = nlohmann::json::parse(meta_text, nullptr, false);
    armplan::api::PlanJsonOptions options;
    if (meta.is_object() && meta.contains("time_limit_ms") && meta["time_limit_ms"].is_number())
      options.time_limit_ms = meta["time_limit_ms"].get<double>();
    armplan::api::PlanJsonOutcome outcome = armplan::api::plan_json(body, planner, options);
    nlohmann::json answer_meta = {{"http_status", outcome.response.http_status}};
    if (outcome.response.error) answer_meta["code"] = armplan::api::to_string(*outcome.response.error);
    if (outcome.method) answer_meta["method"] = armplan::to_string(*outcome.method);
    if (outcome.result) {
      answer_meta["status"] = armplan::to_string(outcome.result->status);
      answer_meta["iterations"] = outcome.result->iterations;
      answer_meta["solve_ms"] = outcome.result->solve_ms;
      answer_meta["total_ms"] = outcome.result->total_ms;
      answer_meta["linear_solver"] = armplan::to_string(outcome.result->linear_solver);
      answer_meta["linear_solver_fallbacks"] = outcome.result->linear_solver_fallbacks;
    }
    nlohmann::json& response = outcome.response.body;
    if (meta.is_object()) {
      if (meta.contains("request_id")) response["request_id"] = meta["request_id"];
      if (outcome.response.http_status == 200 && meta.contains("queue_ms")) response["timing"]["queue_ms"] = meta["queue_ms"];
    }
    if (armplan::server::send_answer(kChannelFd, answer_meta.dump(), armplan::api::dump_json(response)) !=
        FrameStatus::ok)
      return 0;
  }
}
