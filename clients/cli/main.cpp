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

#include <CLI/CLI.hpp>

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

constexpr const char* kExitCodes =
    "exit codes: 0 planned, 2 invalid request or usage, 3 planning failed, 4 time limit exceeded.\n"
    "On failure the error body {\"error\": {...}} is the last line on stderr and stdout is empty.";

constexpr const char* kPlanText =
    "Reads a POST /v1/plan request body from FILE (stdin for - or no FILE), plans it in-process (or\n"
    "sends it to the armplan-server at URL, retrying while it is overloaded or unreachable) and\n"
    "prints the response JSON on stdout (one line; indented with --pretty).\n"
    "exit codes: 0 planned, 2 invalid request, 3 planning failed (or the server could not be\n"
    "reached: transport_error, or answered outside the contract: invalid_response), 4 time limit\n"
    "exceeded.";

constexpr const char* kCompareText =
    "Plans each request file (in-process, or on the armplan-server at URL) and prints one table row\n"
    "per request: method, what the plan kept clear (the request's collision setting), status, steps,\n"
    "cost, final distance (m), min clearance under that setting (m), the clearance of every collision\n"
    "sphere of the arm along the whole executed motion (m; negative: the arm would hit an obstacle),\n"
    "Ipopt iterations, solve time (ms).\n"
    "exit code: 0 when every request planned, otherwise the highest exit code of the failures.";

constexpr const char* kPlotText =
    "Draws the plans in one or more response files (the 200 bodies of armplan plan or POST /v1/plan,\n"
    "e.g. the direct and the MPC plan of one request) as SVG figures in DIR, each plan in its own\n"
    "colour: path.svg (the arm and the end-effector path among the obstacles, three views),\n"
    "distance.svg, joints.svg and velocities.svg (with their limits), clearance.svg (along the\n"
    "motion, when there are obstacles or self-collision pairs) and mpc_steps.svg (MPC plans). Prints\n"
    "the files written, one per line. The plans must be of arms with the same number of joints.\n"
    "exit codes: 0 drawn, 2 a file is not a plan response (or usage), 3 DIR cannot be written.";

// Prints the error body as the last line on stderr; returns the exit code.
int report(const ApiError& error) {
  std::cerr << armplan::api::dump_json(armplan::api::error_body(error)) << '\n';
  return armplan::api::exit_code(error.code);
}

// A usage error: the help of the command given (`app` shows the selected subcommand's), then the
// error body, on stderr; exit 2.
int usage_error(const std::string& what, const CLI::App& app) {
  std::cerr << app.help() << '\n';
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

// A client for --server URL, or the usage error that URL is.
std::unique_ptr<armplan::Client> make_client(const std::string& url, const std::string& ca_cert, std::string& why) {
  armplan::ClientOptions options;
  options.base_url = url;
  options.ca_cert_file = ca_cert;
  options.request_id_prefix = "armplan-cli-";
  why = armplan::validate_options(options);
  if (!why.empty()) return nullptr;
  return std::make_unique<armplan::Client>(options);
}

struct PlanArgs {
  bool pretty = false;
  std::optional<std::string> server;
  std::string ca_cert;
  std::string file = "-";
};

int run_plan(const PlanArgs& args, const CLI::App& command) {
  std::unique_ptr<armplan::Client> client;
  if (args.server) {
    std::string why;
    client = make_client(*args.server, args.ca_cert, why);
    if (!client) return usage_error("--server: " + why, command);
  }
  const Expected<std::string> body = read_input(args.file);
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
  std::cout << armplan::api::dump_json(outcome.body, args.pretty ? 2 : -1) << '\n' << std::flush;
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

struct CompareArgs {
  std::optional<std::string> server;
  std::string ca_cert;
  std::vector<std::string> files;
};

int run_compare(const CompareArgs& args, const CLI::App& command) {
  std::unique_ptr<armplan::Client> client;
  if (args.server) {
    std::string why;
    client = make_client(*args.server, args.ca_cert, why);
    if (!client) return usage_error("--server: " + why, command);
  }

  std::vector<std::vector<std::string>> rows = {{"request", "method", "kept clear", "status", "steps", "cost",
                                                 "final distance m", "min clearance m", "whole arm, along motion m",
                                                 "iterations", "solve ms"}};
  // One planner reused across requests, as a server worker does; none when the server plans.
  std::unique_ptr<armplan::Planner> planner = client ? nullptr : std::make_unique<armplan::Planner>();
  int exit = 0;
  std::vector<std::string> failures;
  for (const std::string& file : args.files) {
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

struct PlotArgs {
  std::string dir;
  std::vector<std::string> files;
};

int run_plot(const PlotArgs& args) {
  const std::vector<std::string>& files = args.files;
  const std::string& dir = args.dir;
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
  CLI::App app("armplan: plans robot-arm motions around obstacles (in-process, or on an armplan-server).", "armplan");
  app.set_version_flag("--version", std::string("armplan ") + ARMPLAN_VERSION);
  app.require_subcommand(1);
  app.footer(kExitCodes);
  const char* ca_cert_help = "with an https --server: trust the certificate authorities in this PEM file instead of the system's";
  const char* server_help = "send the requests to the armplan-server at URL (e.g. http://127.0.0.1:8080) instead of planning in-process";

  PlanArgs plan_args;
  CLI::App* plan = app.add_subcommand("plan", "plan the request in FILE (or stdin) and print the response JSON");
  plan->add_flag("--pretty", plan_args.pretty, "indent the response");
  plan->add_option("--server", plan_args.server, server_help)->type_name("URL");
  plan->add_option("--ca-cert", plan_args.ca_cert, ca_cert_help)->type_name("FILE");
  plan->add_option("FILE", plan_args.file, "the request; - for stdin")->capture_default_str();
  plan->footer(kPlanText);

  CompareArgs compare_args;
  CLI::App* compare = app.add_subcommand("compare", "plan each request file and print a table of the outcomes");
  compare->add_option("--server", compare_args.server, server_help)->type_name("URL");
  compare->add_option("--ca-cert", compare_args.ca_cert, ca_cert_help)->type_name("FILE");
  compare->add_option("FILE", compare_args.files, "the requests")->required();
  compare->footer(kCompareText);

  PlotArgs plot_args;
  CLI::App* plot = app.add_subcommand("plot", "draw the plans in response files as SVG figures in DIR");
  plot->add_option("-o,--output", plot_args.dir, "the folder to write the figures in")->required()->type_name("DIR");
  plot->add_option("RESPONSE", plot_args.files, "the response files")->required();
  plot->footer(kPlotText);

  // `armplan help` reads as `armplan --help`, as people type it.
  if (argc == 2 && std::string(argv[1]) == "help") {
    std::cout << app.help() << '\n';
    return 0;
  }
  // CLI11 reads `--server=` (an empty value) as `--server` and takes the next argument for the URL.
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--server=") {
      try {
        app.parse(argc, argv);  // selects the subcommand, for its help
      } catch (const CLI::Error&) {
      }
      return usage_error("--server= needs a URL", app);
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help() << '\n';  // the selected command's, when one was given
    return 0;
  } catch (const CLI::Success&) {  // --version
    std::cout << app.version() << '\n';
    return 0;
  } catch (const CLI::ParseError& e) {
    return usage_error(e.what(), app);
  }
  if (plan->parsed()) return run_plan(plan_args, app);
  if (compare->parsed()) return run_compare(compare_args, app);
  return run_plot(plot_args);
}
