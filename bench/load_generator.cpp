// armplan_load: a closed-loop load generator for armplan-server.
//
//   armplan_load --url http://127.0.0.1:8080 --request examples/seed-direct.json
//                --concurrency 8 --requests 200 [--warmup 4]
//
// C threads each send the request, wait for the answer and send again, until R answers have come
// back. Reports throughput, client-side latency percentiles, the server's solve_ms and queue_ms
// percentiles, the HTTP + queue overhead at p50, and the count of each status (a request without
// an answer counts as lost). One line of JSON on stdout with --json.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>

#include "common/percentile.hpp"

namespace {

using Clock = std::chrono::steady_clock;

struct Sample {
  int status = 0;  // 0: no answer
  double client_ms = 0, solve_ms = 0, queue_ms = 0, total_ms = 0;
  std::map<std::string, double> server_timing;  // the answer's Server-Timing header, ms by name
};

// "a;dur=1.5, b;dur=2" -> {a: 1.5, b: 2}.
std::map<std::string, double> parse_server_timing(const std::string& header) {
  std::map<std::string, double> out;
  std::istringstream items(header);
  std::string item;
  while (std::getline(items, item, ',')) {
    const size_t start = item.find_first_not_of(' ');
    const size_t semicolon = item.find(";dur=");
    if (start == std::string::npos || semicolon == std::string::npos) continue;
    out[item.substr(start, semicolon - start)] = std::atof(item.c_str() + semicolon + 5);
  }
  return out;
}

using armplan::testing::percentile;

struct Args {
  std::string host = "127.0.0.1";
  int port = 8080;
  std::string request_path;
  int concurrency = 1, requests = 100, warmup = 2;
  bool json = false;
  std::string row_label;  // --row LABEL: one line of bench/load_table.sh's table
};

bool parse_url(const std::string& url, Args& a) {
  const std::string prefix = "http://";
  if (url.rfind(prefix, 0) != 0) return false;
  const std::string rest = url.substr(prefix.size());
  const size_t colon = rest.find(':');
  if (colon == std::string::npos) {
    a.host = rest;
    return true;
  }
  a.host = rest.substr(0, colon);
  a.port = std::atoi(rest.substr(colon + 1).c_str());
  return a.port > 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app("armplan_load: a load of one request against an armplan-server, client and server timings by part.",
               "armplan_load");
  std::string url = "http://127.0.0.1:8080";
  app.add_option("--url", url, "the server")->capture_default_str()->check([&](const std::string& v) {
    return parse_url(v, a) ? std::string() : std::string("must be http://HOST[:PORT]");
  });
  app.add_option("--request", a.request_path, "the request body (a JSON file)")->required()->check(CLI::ExistingFile);
  app.add_option("--concurrency", a.concurrency, "connections sending at once")->capture_default_str()->check(CLI::Range(1, 4096));
  app.add_option("--requests", a.requests, "requests measured")->capture_default_str()->check(CLI::Range(1, 10000000));
  app.add_option("--warmup", a.warmup, "requests sent first, not measured")->capture_default_str()->check(CLI::Range(0, 1000000));
  app.add_flag("--json", a.json, "one line of JSON on stdout");
  app.add_option("--row", a.row_label, "print one row of bench/load_table.sh's table, labelled LABEL");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // help: 0; a usage error: 2, as every armplan program
  }
  parse_url(url, a);  // the default, when --url was not given
  std::ifstream in(a.request_path);
  if (!in) return std::fprintf(stderr, "armplan_load: cannot read %s\n", a.request_path.c_str()), 2;
  std::ostringstream text;
  text << in.rdbuf();
  const std::string body = text.str();

  auto send = [&](httplib::Client& http) {
    Sample s;
    const Clock::time_point t0 = Clock::now();
    const httplib::Result r = http.Post("/v1/plan", body, "application/json");
    s.client_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    if (!r) return s;
    s.status = r->status;
    s.server_timing = parse_server_timing(r->get_header_value("Server-Timing"));
    if (r->status == 200) {
      const nlohmann::json j = nlohmann::json::parse(r->body, nullptr, false);
      if (!j.is_discarded() && j.contains("timing")) {
        s.solve_ms = j["timing"].value("solve_ms", 0.0);
        s.queue_ms = j["timing"].value("queue_ms", 0.0);
        s.total_ms = j["timing"].value("total_ms", 0.0);
      }
    }
    return s;
  };
  {
    httplib::Client http(a.host, a.port);
    http.set_read_timeout(120, 0);
    for (int i = 0; i < a.warmup; ++i) send(http);
  }
  std::atomic<int> issued{0};
  std::mutex mutex;
  std::vector<Sample> samples;
  const Clock::time_point start = Clock::now();
  std::vector<std::thread> threads;
  for (int t = 0; t < a.concurrency; ++t) {
    threads.emplace_back([&] {
      httplib::Client http(a.host, a.port);
      http.set_read_timeout(120, 0);
      http.set_keep_alive(true);
      http.set_tcp_nodelay(true);
      while (issued.fetch_add(1) < a.requests) {
        const Sample s = send(http);
        std::lock_guard<std::mutex> lock(mutex);
        samples.push_back(s);
      }
    });
  }
  for (auto& t : threads) t.join();
  const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();

  std::map<int, int> by_status;
  std::vector<double> client, solve, queue, overhead, edge;
  // The edge taken apart by the server's Server-Timing: validation; the frames to the worker and back
  // (exchange - worker); the worker's JSON (worker - plan); the hop back to the HTTP thread; and the
  // rest, outside the handler (HTTP reading and writing on both sides). queue_ms runs from admission,
  // after validation, so these parts add up to the edge.
  std::map<std::string, std::vector<double>> parts;
  for (const Sample& s : samples) {
    ++by_status[s.status];
    if (s.status != 200) continue;
    client.push_back(s.client_ms);
    solve.push_back(s.solve_ms);
    queue.push_back(s.queue_ms);
    overhead.push_back(s.client_ms - s.queue_ms - s.solve_ms);
    // The service's own cost: HTTP, validation, the pipe to a worker and back, serialisation.
    edge.push_back(s.client_ms - s.queue_ms - s.total_ms);
    const auto t = [&](const char* name) {
      const auto it = s.server_timing.find(name);
      return it == s.server_timing.end() ? 0.0 : it->second;
    };
    if (!s.server_timing.empty()) {
      parts["validate"].push_back(t("validate"));
      parts["frames"].push_back(t("exchange") - t("worker"));
      parts["worker_json"].push_back(t("worker") - t("plan"));
      parts["handoff"].push_back(t("handoff"));
      parts["outside_handler"].push_back(s.client_ms - t("validate") - t("queue") - t("exchange") - t("handoff"));
    }
  }
  const double p50_solve = percentile(solve, 50);
  nlohmann::json out = {{"concurrency", a.concurrency},
                        {"requests", static_cast<int>(samples.size())},
                        {"ok", by_status[200]},
                        {"lost", by_status[0]},
                        {"throughput_rps", static_cast<double>(by_status[200]) / wall_s},
                        {"client_ms", {{"p50", percentile(client, 50)}, {"p90", percentile(client, 90)}, {"p99", percentile(client, 99)}}},
                        {"solve_ms_p50", p50_solve},
                        {"queue_ms_p50", percentile(queue, 50)},
                        // What HTTP, JSON and the hop to the worker add to one plan, beyond waiting and solving.
                        {"overhead_ms_p50", percentile(overhead, 50)},
                        {"edge_ms_p50", percentile(edge, 50)},
                        {"edge_ms_p90", percentile(edge, 90)},
                        {"overhead_pct_of_solve_p50", p50_solve > 0 ? 100.0 * percentile(overhead, 50) / p50_solve : 0.0}};
  nlohmann::json edge_parts = nlohmann::json::object();
  for (const auto& [name, values] : parts) edge_parts[name] = percentile(values, 50);
  out["edge_parts_ms_p50"] = edge_parts;
  nlohmann::json statuses = nlohmann::json::object();
  for (const auto& [status, n] : by_status) statuses[std::to_string(status)] = n;
  out["statuses"] = statuses;
  if (!a.row_label.empty()) {
    std::printf("%-8s %-11d %9.2f %10.1f %10.1f %10.1f %10.1f %10.1f %11.2f %6d %s\n", a.row_label.c_str(), a.concurrency,
                out["throughput_rps"].get<double>(), percentile(client, 50), percentile(client, 90), percentile(client, 99),
                p50_solve, percentile(queue, 50), out["overhead_pct_of_solve_p50"].get<double>(), by_status[0],
                statuses.dump().c_str());
  } else if (a.json) {
    std::printf("%s\n", out.dump().c_str());
  } else {
    std::printf("concurrency %d: %d answers (%d ok, %d lost) in %.2f s: %.2f plans/s; client p50 %.1f p90 %.1f p99 %.1f ms; "
                "solve p50 %.1f ms; queue p50 %.3f ms; overhead p50 %.2f ms (%.2f%% of solve); "
                "edge (round trip - total_ms - queue_ms) p50 %.3f p90 %.3f ms\n",
                a.concurrency, static_cast<int>(samples.size()), by_status[200], by_status[0], wall_s,
                out["throughput_rps"].get<double>(), percentile(client, 50), percentile(client, 90),
                percentile(client, 99), p50_solve, percentile(queue, 50), percentile(overhead, 50),
                out["overhead_pct_of_solve_p50"].get<double>(), percentile(edge, 50), percentile(edge, 90));
    std::printf("edge p50 by part (ms): %s\n", edge_parts.dump().c_str());
  }
  return by_status[0] == 0 ? 0 : 1;
}
