// armplan_scaleout: N armplan-server replicas behind nginx (docker/nginx.conf) on loopback, driven
// through armplan::Client at a given concurrency; optionally one replica is killed with SIGKILL
// part of the way in. The same cluster and load as the scale-out test (tests/scaleout).
//
//   armplan_scaleout --server build/release/server/armplan-server --nginx-conf docker/nginx.conf
//                    --replicas 3 --concurrency 8 --requests 200 [--request examples/seed-direct.json]
//                    [--pool 48] [--warmup 6] [--workers 1] [--kill-after 0.33] [--max-attempts 4]
//                    [--row LABEL]
//
// Every answer is checked (plan_violations, and equal to the plan computed in this process). One
// line: a table row with --row, JSON otherwise. Exit 0 when every request got its correct plan.
#include <CLI/CLI.hpp>
#include <signal.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "armplan/api/api.hpp"
#include "armplan/client/client.hpp"
#include "scaleout/cluster.hpp"
#include "scaleout/nginx_config.hpp"
#include "scaleout/workload.hpp"

using namespace armplan;
using namespace armplan::scaleout;

namespace {

struct Args {
  std::string server, nginx_conf, request;
  int replicas = 3, workers = 1, concurrency = 8, requests = 200, warmup = 6, pool = 48, max_attempts = 4;
  double kill_after = 0.0;  // fraction of the requests completed before the kill; 0 = no kill
  std::string row;
};

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app("armplan_scaleout: nginx in front of armplan-server replicas on loopback, under load, a replica killed "
               "on request.",
               "armplan_scaleout");
  app.add_option("--server", a.server, "armplan-server to run")->required()->check(CLI::ExistingFile);
  app.add_option("--nginx-conf", a.nginx_conf, "the nginx configuration to render (docker/nginx.conf)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--replicas", a.replicas, "server processes")->capture_default_str()->check(CLI::Range(1, 64));
  app.add_option("--workers", a.workers, "workers per replica")->capture_default_str()->check(CLI::Range(1, 256));
  app.add_option("--concurrency", a.concurrency, "clients sending at once")->capture_default_str()->check(CLI::Range(1, 4096));
  app.add_option("--requests", a.requests, "requests measured")->capture_default_str()->check(CLI::Range(1, 10000000));
  app.add_option("--warmup", a.warmup, "requests sent first, not measured")->capture_default_str()->check(CLI::Range(0, 1000000));
  auto* request = app.add_option("--request", a.request, "send only this request")->check(CLI::ExistingFile);
  app.add_option("--pool", a.pool, "else: a pool of this many catalogue requests")->capture_default_str()->excludes(request);
  app.add_option("--kill-after", a.kill_after, "kill a replica once this fraction of the requests is done (0: never)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  app.add_option("--max-attempts", a.max_attempts, "the client's attempts per request")->capture_default_str()->check(CLI::Range(1, 100));
  app.add_option("--row", a.row, "print one row of bench/scaleout_table.sh's table, labelled LABEL");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // help: 0; a usage error: 2, as every armplan program
  }
  if (a.kill_after > 0 && a.replicas < 2) {
    std::fprintf(stderr, "armplan_scaleout: --kill-after needs at least two replicas\n");
    return 2;
  }

  std::vector<PoolEntry> pool;
  if (!a.request.empty()) {
    api::Expected<PlanRequest> parsed = api::parse_plan_request(read_text_file(a.request));
    if (!parsed) return std::fprintf(stderr, "armplan_scaleout: %s: %s\n", a.request.c_str(), parsed.error().message.c_str()), 2;
    PoolEntry e;
    e.name = a.request;
    e.request = *parsed;
    Planner planner;
    e.expected = planner.plan(e.request);
    if (!is_plan(e.expected.status)) return std::fprintf(stderr, "armplan_scaleout: the request gets no plan\n"), 2;
    pool.push_back(std::move(e));
  } else {
    pool = make_pool(2026, a.pool);
  }

  ClusterOptions co;
  co.server_path = a.server;
  co.nginx_conf = a.nginx_conf;
  co.replicas = a.replicas;
  co.workers = a.workers;
  Cluster cluster(co);
  try {
    cluster.start();
  } catch (const std::exception& e) {
    return std::fprintf(stderr, "armplan_scaleout: %s\n", e.what()), 1;
  }
  ClientOptions o;
  o.base_url = cluster.url();
  o.max_attempts = a.max_attempts;
  o.read_timeout_ms = 30000;
  Client client(o);
  for (int i = 0; i < a.warmup; ++i) (void)client.plan(pool[static_cast<size_t>(i) % pool.size()].request);

  LoadOptions lo;
  lo.concurrency = a.concurrency;
  lo.max_requests = a.requests;
  lo.seed = 3;
  lo.id_prefix = "bench-";
  LoadRun load(client, pool, lo);
  load.start();
  double t_kill = -1;
  if (a.kill_after > 0) {
    if (load.wait_completed(static_cast<int>(a.kill_after * a.requests), std::chrono::seconds(600))) {
      cluster.wait_replica_busy(0, std::chrono::seconds(10));  // so that the kill cuts requests off
      t_kill = load.since_start(Clock::now());
      cluster.signal_replica(0, SIGKILL);
      cluster.wait_replica(0, std::chrono::seconds(10));
    }
  }
  const bool finished = load.wait_done(Clock::now() + std::chrono::seconds(900));
  if (!finished) cluster.kill_all();
  load.join();
  cluster.stop();

  const std::vector<Outcome>& out = load.outcomes();
  const LoadSummary s = summarize(out);
  double first_start = 1e300, last_end = 0;
  for (const Outcome& x : out) {
    first_start = std::min(first_start, x.start_s);
    last_end = std::max(last_end, x.end_s);
  }
  const double throughput = s.correct / std::max(1e-9, last_end - first_start);
  int nginx_retried = 0;
  for (const nlohmann::json& line : cluster.access_log())
    if (line.value("uri", "") == "/v1/plan" && line.value("upstream_addr", "").find(',') != std::string::npos &&
        line.value("request_id", "").rfind("bench-", 0) == 0)
      ++nginx_retried;
  nlohmann::json j = {{"replicas", a.replicas},
                      {"workers", a.workers},
                      {"concurrency", a.concurrency},
                      {"requests", s.sent},
                      {"correct", s.correct},
                      {"bitwise", s.bitwise},
                      {"wrong", s.wrong},
                      {"lost", s.failed + s.unfinished},
                      {"client_retried", s.client_retried},
                      {"nginx_retried", nginx_retried},
                      {"throughput_rps", throughput},
                      {"p50_ms", latency_percentile_ms(out, 50)},
                      {"p99_ms", latency_percentile_ms(out, 99)},
                      {"max_ms", 1000.0 * s.max_latency_s}};
  if (t_kill >= 0) {
    // The requests the kill caught in flight, and the time until the last of them had its plan.
    int in_flight = 0;
    double recovered = 0;
    for (const Outcome& x : out)
      if (x.start_s <= t_kill && x.end_s >= t_kill) {
        ++in_flight;
        recovered = std::max(recovered, x.end_s - t_kill);
      }
    const double t_ramped = nth_completion_s(out, a.concurrency);
    const double t_ramp_down = nth_completion_s(out, s.sent - a.concurrency);
    j["kill_at_s"] = t_kill;
    j["cut_off_at_kill"] = cluster.nginx_cut_off_count();
    j["in_flight_at_kill"] = in_flight;
    j["recovery_s"] = recovered;
    j["rps_before_kill"] = rate_between(out, t_ramped, t_kill);
    j["rps_after_kill"] = rate_between(out, t_kill, t_ramp_down);
  }
  if (!a.row.empty() && t_kill < 0) {
    // | scenario | replicas | concurrency | plans/s | p50 ms | p99 ms | lost | wrong | nginx retried |
    std::printf("| %s | %d | %d | %.2f | %.0f | %.0f | %d | %d | %d |\n", a.row.c_str(), a.replicas, a.concurrency, throughput,
                j["p50_ms"].get<double>(), j["p99_ms"].get<double>(), j["lost"].get<int>(), s.wrong, nginx_retried);
  } else if (!a.row.empty()) {
    // | scenario | replicas | concurrency | client attempts | requests | lost | wrong | cut off by the kill |
    //   nginx retried | client retried | all in-flight answered within s | plans/s before | plans/s after |
    std::printf("| %s | %d | %d | %d | %d | %d | %d | %d | %d | %d | %.2f | %.2f | %.2f |\n", a.row.c_str(), a.replicas,
                a.concurrency, a.max_attempts, s.sent, j["lost"].get<int>(), s.wrong, j["cut_off_at_kill"].get<int>(),
                nginx_retried, s.client_retried, j["recovery_s"].get<double>(), j["rps_before_kill"].get<double>(),
                j["rps_after_kill"].get<double>());
  } else {
    std::printf("%s\n", j.dump().c_str());
  }
  for (const std::string& p : s.first_problems) std::fprintf(stderr, "  %s\n", p.c_str());
  return s.correct == s.sent && s.unfinished == 0 ? 0 : 1;
}
