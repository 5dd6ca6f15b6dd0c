// A stand-in for armplan-worker that speaks its channel (frame.hpp) but answers every job with
// metadata chosen by the job's request id: a malformed kind for "malformed-status-string",
// "malformed-code-number" and "malformed-not-json", well-formed metadata (200) with a small body
// otherwise. For the server's handling of a broken worker.
#include <signal.h>
#include <sys/prctl.h>

#include <nlohmann/json.hpp>
#include <string>

#include "armplan/server/frame.hpp"

int main() {
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  ::signal(SIGPIPE, SIG_IGN);
  using armplan::server::FrameStatus;
  constexpr int kChannelFd = 3;
  std::string meta_text, body;
  if (armplan::server::send_hello(kChannelFd) != FrameStatus::ok) return 0;
  for (;;) {
    if (armplan::server::take_job(kChannelFd, meta_text, body) != FrameStatus::ok) return 0;
    const nlohmann::json meta = nlohmann::json::parse(meta_text, nullptr, false);
    const std::string id = meta.is_object() ? meta.value("request_id", "") : "";
    std::string answer_meta = R"({"http_status":200,"method":"direct","status":"optimal"})";
    if (id == "malformed-status-string") answer_meta = R"({"http_status":"200"})";
    if (id == "malformed-code-number") answer_meta = R"({"http_status":500,"code":7})";
    if (id == "malformed-not-json") answer_meta = "{not json";
    const nlohmann::json answer = {{"fake_worker", true}, {"request_id", id}};
    if (armplan::server::send_answer(kChannelFd, answer_meta, answer.dump()) != FrameStatus::ok) return 0;
  }
}
