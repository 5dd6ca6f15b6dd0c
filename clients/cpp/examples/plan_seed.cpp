// Plans examples/seed-direct.json against a running armplan-server and prints a summary.
//
//   armplan_client_example [BASE_URL] [REQUEST_FILE]     (defaults: http://127.0.0.1:8080, the seed)
//
// The request is read with api::parse_plan_request only to get a PlanRequest; a program that builds
// its PlanRequest in code passes it to Client::plan() just the same.

#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "armplan/api/api.hpp"
#include "armplan/client/client.hpp"

int main(int argc, char** argv) {
  armplan::ClientOptions options;
  if (argc > 1) options.base_url = argv[1];
  options.request_id_prefix = "plan-seed-";
  const std::string path = argc > 2 ? argv[2] : std::string(ARMPLAN_SOURCE_DIR) + "/examples/seed-direct.json";

  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  const armplan::api::Expected<armplan::PlanRequest> request = armplan::api::parse_plan_request(text.str());
  if (!request) {
    std::cerr << path << ": " << armplan::api::dump_json(armplan::api::error_body(request.error())) << '\n';
    return 2;
  }
  if (const std::string why = armplan::validate_options(options); !why.empty()) {
    std::cerr << why << '\n';
    return 2;
  }

  armplan::Client client(options);
  const armplan::ClientResult<armplan::PlanReply> reply = client.plan(*request);
  if (!reply) {
    const armplan::ClientError& e = reply.error();
    std::cerr << "failed after " << e.attempts << " attempt(s): HTTP " << e.http_status << ' ' << e.code << ": "
              << e.message << (e.field.empty() ? "" : " (" + e.field + ")") << "\n  request id " << e.request_id
              << '\n';
    return armplan::exit_code(e);
  }
  const armplan::PlanResult& r = reply->result;
  std::printf("request %s: %s %s, %d steps of %.3g s\n", reply->request_id.c_str(), armplan::to_string(r.method),
              armplan::to_string(r.status), r.steps, r.dt_s);
  std::printf("  cost %.6g, final distance %.3e m, min clearance %s\n", r.cost, r.final_distance_m,
              r.min_clearance_m ? (std::to_string(*r.min_clearance_m) + " m").c_str() : "-");
  std::printf("  %d Ipopt iterations, solve %.1f ms, plan %.1f ms, queue %.1f ms, round trip %.1f ms, %d attempt(s)\n",
              r.iterations, r.solve_ms, r.total_ms, reply->queue_ms, reply->round_trip_ms, reply->attempts);
  return 0;
}
