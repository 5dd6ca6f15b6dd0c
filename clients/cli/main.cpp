// armplan — command-line client of the planning contract.
//
//   armplan plan [--pretty] [--server URL] [FILE|-]   plan one request, print the response JSON
//   armplan compare [--server URL] FILE...            plan several requests, print a table
//   armplan plot -o DIR RESPONSE...                   draw plans as SVG figures
//
// Output discipline (scripts rely on it): stdout carries only the response; every failure prints
// its error body as ONE JSON line, the last line on stderr, and exits with the api/ table's code.
// With --server the request goes to an armplan-server (through armplan_client, with its retries)
// instead of an in-process planner, and the output and exit codes are the same: the service's body
// (which adds its request_id) as it came, the exit code from its error code. A failure to reach the
// service is the client-side code transport_error (exit 3), an answer outside the contract
// invalid_response (exit 3); both print the same error body shape.

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "armplan/api/api.hpp"
#include "armplan/client/client.hpp"
#include "armplan/plot/figures.hpp"
#include "armplan/solver/collision.hpp"
#include "armplan/solver/heap.hpp"

namespace {

using armplan::api::ApiError;
using armplan::api::ErrorCode;
using armplan::api::Expected;
using armplan::api::JsonResponse;
using nlohmann::json;

constexpr const char* kUsage =
    "usage: armplan <command> [options]\n"
    "\n"
    "commands:\n"
    "  plan [--pretty] [--server URL] [FILE|-]\n"
    "                             plan the request in FILE (or stdin for - or no FILE) and print the\n"
    "                             response JSON on stdout\n"
    "  compare [--server URL] FILE...\n"
    "                             plan each request file and print a table of the outcomes\n"
    "  plot -o DIR RESPONSE...    draw the plans in the response files as SVG figures in DIR\n"
    "\n"
    "options:\n"
    "  --server URL               send the requests to the armplan-server at URL (e.g.\n"
    "                             http://127.0.0.1:8080) instead of planning in-process\n"
    "  -h, --help                 print this help (or a command's: armplan plan --help)\n"
    "  --version                  print the version\n"
    "\n"
    "exit codes: 0 planned, 2 invalid request or usage, 3 planning failed, 4 time limit exceeded.\n"
    "On failure the error body {\"error\": {...}} is the last line on stderr and stdout is empty.\n";

constexpr const char* kPlanUsage =
    "usage: armplan plan [--pretty] [--server URL] [FILE|-]\n"
    "\n"
    "Reads a POST /v1/plan request body from FILE (stdin for - or no FILE), plans it in-process (or\n"
    "sends it to the armplan-server at URL, retrying while it is overloaded or unreachable) and\n"
    "prints the response JSON on stdout (one line; indented with --pretty).\n"
    "exit codes: 0 planned, 2 invalid request, 3 planning failed (or the server could not be\n"
    "reached: transport_error, or answered outside the contract: invalid_response), 4 time limit\n"
    "exceeded.\n";

constexpr const char* kCompareUsage =
    "usage: armplan compare [--server URL] FILE...\n"
    "\n"
    "Plans each request file (in-process, or on the armplan-server at URL) and prints one table row\n"
    "per request: method, what the plan kept clear (the request's collision setting), status, steps,\n"
    "cost, final distance (m), min clearance under that setting (m), the clearance of every collision\n"
    "sphere of the arm along the whole executed motion (m; negative: the arm would hit an obstacle),\n"
    "Ipopt iterations, solve time (ms).\n"
    "exit code: 0 when every request planned, otherwise the highest exit code of the failures.\n";

constexpr const char* kPlotUsage =
    "usage: armplan plot -o DIR RESPONSE...\n"
    "\n"
    "Draws the plans in one or more response files (the 200 bodies of armplan plan or POST /v1/plan,\n"
    "e.g. the direct and the MPC plan of one request) as SVG figures in DIR, each plan in its own\n"
    "colour: path.svg (the arm and the end-effector path among the obstacles, three views),\n"
    "distance.svg, joints.svg and velocities.svg (with their limits), clearance.svg (along the\n"
    "motion, when there are obstacles or self-collision pairs) and mpc_steps.svg (MPC plans). Prints\n"
    "the files written, one per line. The plans must be of arms with the same number of joints.\n"
    "exit codes: 0 drawn, 2 a file is not a plan response (or usage), 3 DIR cannot be written.\n";

// Prints the error body as the last line on stderr; returns the exit code.
int report(const ApiError& error) {
  std::cerr << armplan::api::dump_json(armplan::api::error_body(error)) << '\n';
  return armplan::api::exit_code(error.code);
}

int usage_error(const std::string& what, const char* usage) {
  std::cerr << usage << '\n';
  return report(armplan::api::make_error(ErrorCode::invalid_request, what, {}, {{"rule", "usage"}}));
}

// The whole input, bounded like the server's body (a response may be larger); files and stdin alike.
Expected<std::string> read_input(const std::string& path,
                                 std::size_t limit = armplan::api::limits::kMaxBodyBytes) {
  std::ifstream file;
  std::istream* in = &std::cin;
  if (path != "-") {
    file.open(path, std::ios::binary);
    if (!file) {
      const int err = errno;
      return armplan::api::make_error(ErrorCode::invalid_request, "cannot read " + path + ": " + std::strerror(err), {},
                                      {{"rule", "readable"}, {"path", path}});
    }
    in = &file;
  }
  std::string body(limit + 1, '\0');
  in->read(body.data(), static_cast<std::streamsize>(body.size()));
  body.resize(static_cast<std::size_t>(in->gcount()));
  if (in->bad()) {
    return armplan::api::make_error(ErrorCode::invalid_request, "cannot read " + path, {},
                                    {{"rule", "readable"}, {"path", path}});
  }
  // More than the limit is refused by parse_plan_request() with body_too_large: let it say so.
  return body;
}

// ---------------------------------------------------------------------------------------------
// --server: one outcome per request, whether planned in-process or by the service

// What a request came to: the body to print (a plan, or an error body) and, for a failure, its code
// (a wire code of api's table, or the client-side transport_error / invalid_response) and exit code.
// A plan carries its result as api reads it back, so that nothing here reads the body's JSON.
struct Outcome {
  json body;
  std::string error_code;  // empty for a plan
  int exit_code = 0;
  std::optional<armplan::PlanResult> plan;  // set exactly for a plan
};

Outcome local_outcome(const JsonResponse& response) {
  if (response.error) {
    return {response.body, std::string(armplan::api::to_string(*response.error)), armplan::api::exit_code(*response.error), {}};
  }
  Expected<armplan::PlanResult> plan = armplan::api::parse_plan_response(response.body);
  if (!plan) {
    // api's own 200 body that api cannot read back: a bug, said as one.
    const ApiError error = armplan::api::make_error(ErrorCode::internal_error,
                                                    "the plan does not read back: " + plan.error().message,
                                                    {}, {{"response_field", plan.error().field}});
    return local_outcome(armplan::api::error_response(error));
  }
  return {response.body, {}, 0, std::move(plan).value()};
}

Outcome client_failure(const armplan::ClientError& error) {
  return {armplan::client_error_body(error), error.code, armplan::exit_code(error), {}};
}

// The service's answer as it came (parsed only to print it as one line, or indented): a 200 that
// the client reads as a plan is the plan; an error body keeps its request_id; anything else
// (including a 200 that is not a plan) is invalid_response.
Outcome remote_outcome(const armplan::ClientResult<armplan::RawReply>& reply) {
  if (!reply) return client_failure(reply.error());
  armplan::ClientResult<armplan::PlanReply> plan = armplan::plan_from_reply(*reply);
  if (!plan) {
    const armplan::ClientError& error = plan.error();
    if (error.code == armplan::kInvalidResponse) return client_failure(error);
    return {json::parse(reply->body, nullptr, false), error.code, armplan::exit_code(error), {}};
  }
  // The client parsed the body already; printing it as it came (request_id and queue_ms included)
  // takes the document itself.
  return {json::parse(reply->body, nullptr, false), {}, 0, std::move(plan->result)};
}

// --server URL or --server=URL at args[i]; advances i past the value. Returns false when args[i] is
// not that option; sets `error` when it is but has no value.
bool take_server(const std::vector<std::string>& args, std::size_t& i, std::optional<std::string>& server, bool& error) {
  const std::string& a = args[i];
  if (a.rfind("--server=", 0) == 0) {
    server = a.substr(9);
    return true;
  }
  if (a != "--server") return false;
  if (i + 1 >= args.size()) {
    error = true;
    return true;
  }
  server = args[++i];
  return true;
}

// A client for --server URL, or the usage error that URL is.
std::unique_ptr<armplan::Client> make_client(const std::string& url, std::string& why) {
  armplan::ClientOptions options;
  options.base_url = url;
  options.request_id_prefix = "armplan-cli-";
  why = armplan::validate_options(options);
  if (!why.empty()) return nullptr;
  return std::make_unique<armplan::Client>(options);
}

int run_plan(const std::vector<std::string>& args) {
  bool pretty = false;
  std::optional<std::string> server;
  std::vector<std::string> files;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "-h" || a == "--help") {
      std::cout << kPlanUsage;
      return 0;
    }
    bool missing = false;
    if (take_server(args, i, server, missing)) {
      if (missing) return usage_error("--server needs a URL", kPlanUsage);
    } else if (a == "--pretty") {
      pretty = true;
    } else if (a.size() > 1 && a[0] == '-') {
      return usage_error("unknown option " + a + " for plan", kPlanUsage);
    } else {
      files.push_back(a);
    }
  }
  if (files.size() > 1) return usage_error("plan takes at most one FILE", kPlanUsage);
  std::unique_ptr<armplan::Client> client;
  if (server) {
    std::string why;
    client = make_client(*server, why);
    if (!client) return usage_error("--server: " + why, kPlanUsage);
  }
  const Expected<std::string> body = read_input(files.empty() ? "-" : files[0]);
  if (!body) return report(body.error());

  Outcome outcome;
  if (client) {
    outcome = remote_outcome(client->plan_body(*body));
  } else {
    armplan::Planner planner;
    outcome = local_outcome(armplan::api::plan_json(*body, planner));
  }
  if (!outcome.error_code.empty()) {
    std::cerr << armplan::api::dump_json(outcome.body) << '\n';
    return outcome.exit_code;
  }
  std::cout << armplan::api::dump_json(outcome.body, pretty ? 2 : -1) << '\n' << std::flush;
  if (!std::cout) {
    return report(armplan::api::make_error(ErrorCode::internal_error, "cannot write the response to stdout"));
  }
  return 0;
}

// ---------------------------------------------------------------------------------------------
// compare

std::string format(const char* spec, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, spec, value);
  return buffer;
}

// "arm, along the motion" or "end effector, at the steps": what the plan kept clear.
std::string formulation_of(const armplan::CollisionSettings& c) {
  return std::string(c.model == armplan::CollisionModel::arm ? "arm" : "end effector") +
         (c.continuous ? ", along the motion" : ", at the steps");
}

// The plan judged the way it is executed: every collision sphere of the arm, along the whole motion,
// whatever the request's own collision setting (so that the seed's formulation can be seen beside
// the default).
std::string whole_arm_clearance(const armplan::PlanRequest& request, const std::vector<std::vector<double>>& joints) {
  armplan::Problem judged = request.problem;
  judged.collision = armplan::CollisionSettings{};
  if (judged.arm.collision_spheres.empty()) return "-";
  const auto c = armplan::motion_clearance(judged, joints);
  return c ? format("%.4f", c->value_m) : "-";
}

std::vector<std::string> row_of(const std::string& file, const std::optional<armplan::PlanRequest>& request,
                                const Outcome& outcome) {
  const std::string formulation = request ? formulation_of(request->problem.collision) : "-";
  if (!outcome.plan) return {file, "-", formulation, outcome.error_code, "-", "-", "-", "-", "-", "-", "-"};
  const armplan::PlanResult& p = *outcome.plan;
  return {file,
          armplan::to_string(p.method),
          formulation,
          armplan::to_string(p.status),
          std::to_string(p.steps),
          format("%.6g", p.cost),
          format("%.3e", p.final_distance_m),
          p.min_clearance_m ? format("%.4f", *p.min_clearance_m) : "-",
          request ? whole_arm_clearance(*request, p.joints_rad) : "-",
          std::to_string(p.iterations),
          format("%.1f", p.solve_ms)};
}

void print_table(const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> width(rows.front().size(), 0);
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  }
  for (const auto& row : rows) {
    std::string line;
    for (std::size_t c = 0; c < row.size(); ++c) {
      // Text columns (request, method, formulation, status) left-aligned, figures right-aligned.
      const std::string pad(width[c] - row[c].size(), ' ');
      line += c < 4 ? row[c] + pad : pad + row[c];
      if (c + 1 < row.size()) line += "  ";
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    std::cout << line << '\n';
  }
}

int run_compare(const std::vector<std::string>& args) {
  std::optional<std::string> server;
  std::vector<std::string> files;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "-h" || a == "--help") {
      std::cout << kCompareUsage;
      return 0;
    }
    bool missing = false;
    if (take_server(args, i, server, missing)) {
      if (missing) return usage_error("--server needs a URL", kCompareUsage);
      continue;
    }
    if (a.size() > 1 && a[0] == '-') return usage_error("unknown option " + a + " for compare", kCompareUsage);
    files.push_back(a);
  }
  if (files.empty()) return usage_error("compare needs at least one FILE", kCompareUsage);
  std::unique_ptr<armplan::Client> client;
  if (server) {
    std::string why;
    client = make_client(*server, why);
    if (!client) return usage_error("--server: " + why, kCompareUsage);
  }

  std::vector<std::vector<std::string>> rows = {{"request", "method", "kept clear", "status", "steps", "cost",
                                                 "final distance m", "min clearance m", "whole arm, along motion m",
                                                 "iterations", "solve ms"}};
  // One planner reused across requests, as a server worker does; none when the server plans.
  std::unique_ptr<armplan::Planner> planner = client ? nullptr : std::make_unique<armplan::Planner>();
  int exit = 0;
  std::vector<std::string> failures;
  for (const std::string& file : files) {
    const Expected<std::string> body = read_input(file);
    const Outcome outcome = !body    ? local_outcome(armplan::api::error_response(body.error()))
                            : client ? remote_outcome(client->plan_body(*body))
                                     : local_outcome(armplan::api::plan_json(*body, *planner));
    std::optional<armplan::PlanRequest> request;
    if (body) {
      if (Expected<armplan::PlanRequest> parsed = armplan::api::parse_plan_request(*body)) request = std::move(*parsed);
    }
    rows.push_back(row_of(file, request, outcome));
    if (!outcome.error_code.empty()) {
      exit = std::max(exit, outcome.exit_code);
      failures.push_back(armplan::api::dump_json(outcome.body));
    }
  }
  print_table(rows);
  std::cout << std::flush;
  for (const std::string& f : failures) std::cerr << f << '\n';
  return exit;
}

// ---------------------------------------------------------------------------------------------
// plot

// A response of K = 1000 steps of 7 joints is ~0.5 MiB; this bounds what one file may hold.
constexpr std::size_t kMaxResponseBytes = 64u << 20;

int run_plot(const std::vector<std::string>& args) {
  std::string dir;
  std::vector<std::string> files;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "-h" || a == "--help") {
      std::cout << kPlotUsage;
      return 0;
    }
    if (a == "-o" || a == "--output") {
      if (i + 1 >= args.size()) return usage_error(a + " needs a directory", kPlotUsage);
      dir = args[++i];
    } else if (a.size() > 1 && a[0] == '-') {
      return usage_error("unknown option " + a + " for plot", kPlotUsage);
    } else {
      files.push_back(a);
    }
  }
  if (dir.empty()) return usage_error("plot needs -o DIR", kPlotUsage);
  if (files.empty()) return usage_error("plot needs at least one RESPONSE file", kPlotUsage);
  std::vector<armplan::plot::PlottedPlan> plans;
  for (const std::string& file : files) {
    const Expected<std::string> text = read_input(file, kMaxResponseBytes);
    if (!text) return report(text.error());
    if (text->size() > kMaxResponseBytes) {
      return report(armplan::api::make_error(ErrorCode::invalid_request, file + " is larger than a response may be", {},
                                             {{"rule", "maxLength"}, {"path", file}, {"limit_bytes", kMaxResponseBytes}}));
    }
    armplan::plot::PlottedPlan p;
    Expected<armplan::PlanResult> result = armplan::api::parse_plan_response_text(*text, &p.setting);
    if (!result) {
      ApiError e = result.error();
      e.message = file + " is not a plan response: " + e.message;
      e.details["path"] = file;
      return report(e);
    }
    p.result = std::move(*result);
    p.label = std::filesystem::path(file).stem().string() + " (" + armplan::to_string(p.result.method) + ")";
    if (!plans.empty() && p.setting.arm.joint_count() != plans.front().setting.arm.joint_count()) {
      return report(armplan::api::make_error(
          ErrorCode::invalid_request,
          file + " plans an arm of " + std::to_string(p.setting.arm.joint_count()) + " joints, " + files.front() + " one of " +
              std::to_string(plans.front().setting.arm.joint_count()) + ": plot plans of one arm together",
          {}, {{"rule", "same arm"}, {"path", file}}));
    }
    plans.push_back(std::move(p));
  }
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  for (const armplan::plot::Figure& f : armplan::plot::plan_figures(plans)) {
    const std::filesystem::path path = std::filesystem::path(dir) / f.file_name;
    std::ofstream out(path, std::ios::binary);
    out << f.svg;
    out.close();
    if (!out) {
      return report(armplan::api::make_error(ErrorCode::internal_error, "cannot write " + path.string(), {},
                                             {{"rule", "writable"}, {"path", path.string()}}));
    }
    std::cout << path.string() << '\n';
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  armplan::configure_process_heap();
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) return usage_error("a command is required", kUsage);
  const std::string& command = args[0];
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (command == "-h" || command == "--help" || command == "help") {
    std::cout << kUsage;
    return 0;
  }
  if (command == "--version") {
    std::cout << "armplan " << ARMPLAN_VERSION << '\n';
    return 0;
  }
  if (command == "plan") return run_plan(rest);
  if (command == "compare") return run_compare(rest);
  if (command == "plot") return run_plot(rest);
  return usage_error("unknown command " + command, kUsage);
}
