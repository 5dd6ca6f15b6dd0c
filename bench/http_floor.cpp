// armplan_http_floor: the edge of a bare cpp-httplib service on this machine, for comparison with
// armplan-server's (bench/load_generator.cpp). No armplan code is involved: a stock httplib::Server
// on loopback whose one handler computes (busy, as a planner does) for --work-ms and answers a
// prebuilt body of --body-bytes; C client threads (httplib::Client, keep-alive, as armplan_load)
// post a body of --request-bytes and measure round trip minus the handler's own time. At most
// --planners handlers compute at once (as armplan-server's workers); the wait for one is left out
// of the edge, as armplan's queue_ms is.
//
//   armplan_http_floor --work-ms 15 --body-bytes 6000 --concurrency 1 --planners 2
//
// What it shows: the part of armplan's edge that no JSON, validation or worker process causes --
// the HTTP exchange itself and the wakeups of threads whose CPUs went idle while the handler worked.
#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <httplib.h>

#include "common/percentile.hpp"

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

}  // namespace

int main(int argc, char** argv) {
  double work_ms = 15.0;
  int body_bytes = 6000, request_bytes = 1000, concurrency = 1, requests = 300, warmup = 10, port = 18099, planners = 2;
  CLI::App app("armplan_http_floor: the edge of a bare cpp-httplib service (a busy handler, a fixed body).",
               "armplan_http_floor");
  app.add_option("--work-ms", work_ms, "the handler computes this long before it answers")->capture_default_str()->check(CLI::Range(0.0, 10000.0));
  app.add_option("--body-bytes", body_bytes, "the answer's size")->capture_default_str()->check(CLI::Range(0, 64 << 20));
  app.add_option("--request-bytes", request_bytes, "the request's size")->capture_default_str()->check(CLI::Range(0, 1 << 20));
  app.add_option("--concurrency", concurrency, "connections sending at once")->capture_default_str()->check(CLI::Range(1, 1024));
  app.add_option("--requests", requests, "requests measured")->capture_default_str()->check(CLI::Range(1, 10000000));
  app.add_option("--warmup", warmup, "requests sent first by each connection, not measured")->capture_default_str()->check(CLI::Range(0, 100000));
  app.add_option("--planners", planners, "handlers computing at once (the others wait, not counted)")->capture_default_str()->check(CLI::Range(1, 1024));
  app.add_option("--port", port, "loopback port of the server")->capture_default_str()->check(CLI::Range(1, 65535));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }

  const std::string body(static_cast<std::size_t>(body_bytes), 'x');
  httplib::Server server;
  server.set_tcp_nodelay(true);  // as armplan-server's one send per answer: no delayed ACK in the figure
  std::mutex planners_mutex;
  std::condition_variable planner_free;
  int computing = 0;
  server.Post("/work", [&](const httplib::Request&, httplib::Response& response) {
    const Clock::time_point arrived = Clock::now();
    {
      std::unique_lock<std::mutex> lock(planners_mutex);
      planner_free.wait(lock, [&] { return computing < planners; });
      ++computing;
    }
    const Clock::time_point t0 = Clock::now();
    volatile double sink = 0.0;
    while (ms_since(t0) < work_ms) sink = sink + 1.0;
    {
      std::lock_guard<std::mutex> lock(planners_mutex);
      --computing;
    }
    planner_free.notify_one();
    response.set_header("X-Handler-Ms", std::to_string(ms_since(arrived)));
    response.set_content(body, "application/json");
  });
  if (!server.bind_to_port("127.0.0.1", port)) return std::fprintf(stderr, "armplan_http_floor: port %d is taken\n", port), 2;
  std::thread listener([&] { server.listen_after_bind(); });

  const std::string request(static_cast<std::size_t>(request_bytes), ' ');
  std::atomic<int> issued{0}, failed{0};
  std::mutex mutex;
  std::vector<double> edge_ms;
  std::vector<std::thread> clients;
  for (int c = 0; c < concurrency; ++c) {
    clients.emplace_back([&] {
      httplib::Client http("127.0.0.1", port);
      http.set_keep_alive(true);
      http.set_tcp_nodelay(true);
      http.set_read_timeout(120, 0);
      for (int i = 0; i < warmup; ++i) (void)http.Post("/work", request, "application/json");
      while (issued.fetch_add(1) < requests) {
        const Clock::time_point t0 = Clock::now();
        const httplib::Result r = http.Post("/work", request, "application/json");
        const double round_trip_ms = ms_since(t0);
        if (!r || r->status != 200) {
          ++failed;
          continue;
        }
        const double handler_ms = std::atof(r->get_header_value("X-Handler-Ms").c_str());
        std::lock_guard<std::mutex> lock(mutex);
        edge_ms.push_back(round_trip_ms - handler_ms);
      }
    });
  }
  for (auto& t : clients) t.join();
  server.stop();
  listener.join();
  if (edge_ms.empty()) return std::fprintf(stderr, "armplan_http_floor: no answer\n"), 1;
  std::printf("work %.1f ms, request %d B, body %d B, concurrency %d, planners %d: %zu answers, %d failed; edge (round trip - handler) p50 %.3f p90 %.3f ms\n",
              work_ms, request_bytes, body_bytes, concurrency, planners, edge_ms.size(), failed.load(),
              armplan::testing::percentile(edge_ms, 50), armplan::testing::percentile(edge_ms, 90));
  return failed.load() == 0 ? 0 : 1;
}
