// Plans a request file with the installed libraries (solver through api), checks the plan the way
// a user would, writes its response and figures, and makes a client (no server needed for that).
//
//   armplan_consumer REQUEST.json OUT_DIR
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "armplan/api/api.hpp"
#include "armplan/client/client.hpp"
#include "armplan/plot/figures.hpp"
#include "armplan/solver/planner.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: armplan_consumer REQUEST.json OUT_DIR\n");
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  const auto request = armplan::api::parse_plan_request(text.str());
  if (!request) {
    std::fprintf(stderr, "%s\n", armplan::api::dump_json(armplan::api::error_body(request.error())).c_str());
    return 2;
  }
  armplan::Planner planner;
  const armplan::PlanResult result = planner.plan(*request);
  std::printf("%s: %s, %d steps, linear solver %s\n", argv[1], armplan::to_string(result.status), result.steps,
              armplan::to_string(result.linear_solver));
  if (!armplan::is_plan(result.status)) return 3;
  if (result.linear_solver != armplan::LinearSolver::armplan_ldl) {
    std::fprintf(stderr, "the installed libhsl.so was not used: %s\n", armplan::armplan_ldl_unavailable_reason().c_str());
    return 3;
  }
  // Dynamics (Eq. 4) and velocity limits, from the plan itself.
  for (int k = 0; k < result.steps; ++k) {
    for (size_t j = 0; j < result.controls_rad_s[k].size(); ++j) {
      const double next = result.joints_rad[k][j] + result.dt_s * result.controls_rad_s[k][j];
      if (std::abs(next - result.joints_rad[k + 1][j]) > 1e-9) return 4;
      if (std::abs(result.controls_rad_s[k][j]) > 1.0 + 1e-9) return 4;
    }
  }
  const std::string response = armplan::api::dump_json(armplan::api::serialize_plan(result, request->problem));
  std::ofstream(std::string(argv[2]) + "/response.json") << response;
  armplan::api::PlannedSetting setting;
  const auto parsed = armplan::api::parse_plan_response_text(response, &setting);
  if (!parsed) return 5;
  const auto figures = armplan::plot::plan_figures({{"plan", *parsed, setting}});
  for (const auto& figure : figures) std::ofstream(std::string(argv[2]) + "/" + figure.file_name) << figure.svg;
  armplan::ClientOptions options;
  options.base_url = "http://127.0.0.1:1";
  if (!armplan::validate_options(options).empty()) return 6;
  armplan::Client client(options);
  std::printf("response %zu bytes, %zu figures, client for %s\n", response.size(), figures.size(),
              options.base_url.c_str());
  return 0;
}
