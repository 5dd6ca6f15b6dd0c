// armplan — command-line client of the planning contract.
//
//   armplan plan [--pretty] [FILE|-]   plan one request, print the response JSON
//   armplan compare FILE...            plan several requests, print a table
//
// Output discipline (scripts rely on it): stdout carries only the response; every failure prints
// its error body as ONE JSON line, the last line on stderr, and exits with the api/ table's code.

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "armplan/api/api.hpp"

namespace {

using armplan::api::ApiError;
using armplan::api::ErrorCode;
using armplan::api::Expected;
using armplan::api::JsonResponse;

constexpr const char* kUsage =
    "usage: armplan <command> [options]\n"
    "\n"
    "commands:\n"
    "  plan [--pretty] [FILE|-]   plan the request in FILE (or stdin for - or no FILE) and print the\n"
    "                             response JSON on stdout\n"
    "  compare FILE...            plan each request file and print a table of the outcomes\n"
    "\n"
    "options:\n"
    "  -h, --help                 print this help (or a command's: armplan plan --help)\n"
    "  --version                  print the version\n"
    "\n"
    "exit codes: 0 planned, 2 invalid request or usage, 3 planning failed, 4 time limit exceeded.\n"
    "On failure the error body {\"error\": {...}} is the last line on stderr and stdout is empty.\n";

constexpr const char* kPlanUsage =
    "usage: armplan plan [--pretty] [FILE|-]\n"
    "\n"
    "Reads a POST /v1/plan request body from FILE (stdin for - or no FILE), plans it in-process and\n"
    "prints the response JSON on stdout (one line; indented with --pretty).\n"
    "exit codes: 0 planned, 2 invalid request, 3 planning failed, 4 time limit exceeded.\n";

constexpr const char* kCompareUsage =
    "usage: armplan compare FILE...\n"
    "\n"
    "Plans each request file and prints one table row per request: method, status, steps, cost,\n"
    "final distance (m), min clearance (m), Ipopt iterations, solve time (ms).\n"
    "exit code: 0 when every request planned, otherwise the highest exit code of the failures.\n";

// Prints the error body as the last line on stderr; returns the exit code.
int report(const ApiError& error) {
  std::cerr << armplan::api::dump_json(armplan::api::error_body(error)) << '\n';
  return armplan::api::exit_code(error.code);
}

int usage_error(const std::string& what, const char* usage) {
  std::cerr << usage << '\n';
  return report(armplan::api::make_error(ErrorCode::invalid_request, what, {}, {{"rule", "usage"}}));
}

// The whole input, bounded like the server's body; files and stdin alike.
Expected<std::string> read_input(const std::string& path) {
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
  constexpr std::size_t limit = armplan::api::limits::kMaxBodyBytes;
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

int run_plan(const std::vector<std::string>& args) {
  bool pretty = false;
  std::vector<std::string> files;
  for (const std::string& a : args) {
    if (a == "-h" || a == "--help") {
      std::cout << kPlanUsage;
      return 0;
    }
    if (a == "--pretty") {
      pretty = true;
    } else if (a.size() > 1 && a[0] == '-') {
      return usage_error("unknown option " + a + " for plan", kPlanUsage);
    } else {
      files.push_back(a);
    }
  }
  if (files.size() > 1) return usage_error("plan takes at most one FILE", kPlanUsage);
  const Expected<std::string> body = read_input(files.empty() ? "-" : files[0]);
  if (!body) return report(body.error());

  armplan::Planner planner;
  const JsonResponse response = armplan::api::plan_json(*body, planner);
  if (response.error) {
    std::cerr << armplan::api::dump_json(response.body) << '\n';
    return armplan::api::exit_code(*response.error);
  }
  std::cout << armplan::api::dump_json(response.body, pretty ? 2 : -1) << '\n' << std::flush;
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

std::vector<std::string> row_of(const std::string& file, const JsonResponse& response) {
  const nlohmann::json& b = response.body;
  if (response.error) {
    return {file, "-", std::string(armplan::api::to_string(*response.error)), "-", "-", "-", "-", "-", "-"};
  }
  const nlohmann::json& clearance = b.at("min_clearance");
  return {file,
          b.at("method").get<std::string>(),
          b.at("status").get<std::string>(),
          std::to_string(b.at("steps").get<int>()),
          format("%.6g", b.at("cost").get<double>()),
          format("%.3e", b.at("final_distance").get<double>()),
          clearance.is_null() ? "-" : format("%.4f", clearance.get<double>()),
          std::to_string(b.at("solver").at("iterations").get<int>()),
          format("%.1f", b.at("timing").at("solve_ms").get<double>())};
}

void print_table(const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> width(rows.front().size(), 0);
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  }
  for (const auto& row : rows) {
    std::string line;
    for (std::size_t c = 0; c < row.size(); ++c) {
      // Text columns (request, method, status) left-aligned, figures right-aligned.
      const std::string pad(width[c] - row[c].size(), ' ');
      line += c < 3 ? row[c] + pad : pad + row[c];
      if (c + 1 < row.size()) line += "  ";
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    std::cout << line << '\n';
  }
}

int run_compare(const std::vector<std::string>& args) {
  std::vector<std::string> files;
  for (const std::string& a : args) {
    if (a == "-h" || a == "--help") {
      std::cout << kCompareUsage;
      return 0;
    }
    if (a.size() > 1 && a[0] == '-') return usage_error("unknown option " + a + " for compare", kCompareUsage);
    files.push_back(a);
  }
  if (files.empty()) return usage_error("compare needs at least one FILE", kCompareUsage);

  std::vector<std::vector<std::string>> rows = {{"request", "method", "status", "steps", "cost", "final distance m",
                                                 "min clearance m", "iterations", "solve ms"}};
  armplan::Planner planner;  // one planner reused across requests, as a server worker does
  int exit = 0;
  std::vector<std::string> failures;
  for (const std::string& file : files) {
    const Expected<std::string> body = read_input(file);
    const JsonResponse response = body ? armplan::api::plan_json(*body, planner) : armplan::api::error_response(body.error());
    rows.push_back(row_of(file, response));
    if (response.error) {
      exit = std::max(exit, armplan::api::exit_code(*response.error));
      failures.push_back(armplan::api::dump_json(response.body));
    }
  }
  print_table(rows);
  std::cout << std::flush;
  for (const std::string& f : failures) std::cerr << f << '\n';
  return exit;
}

}  // namespace

int main(int argc, char** argv) {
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
  return usage_error("unknown command " + command, kUsage);
}
