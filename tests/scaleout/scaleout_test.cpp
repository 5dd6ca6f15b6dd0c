// Scale-out (issue #5): nginx, configured from docker/nginx.conf, in front of three armplan-server
// processes on 127.0.0.2-4, loaded through armplan::Client at concurrency 16 with varied seed and
// holdout-like requests, every answer checked against the plan computed in this process.
//   - SurvivesLosingAReplicaUnderLoad: one replica is killed with SIGKILL a third of the way in, while
//     it holds requests; every request must still get its exact plan, nothing may hang, and the
//     throughput after the kill must be what two replicas give. nginx retries what the dead replica
//     held on another one, so the test also asserts that the client never had to retry (its retries
//     are the second line: ARMPLAN_SCALEOUT_NGINX_CONF below shows them at work).
//   - RollingRestartLosesNothing: each replica in turn is stopped with SIGTERM (it drains: /readyz and
//     new plans 503, plans admitted finish, exit 0), started again and waited for, under load; zero
//     failed requests.
// Knobs, to show the test can fail: ARMPLAN_SCALEOUT_NGINX_CONF (another config to run, e.g. one
// without non_idempotent), ARMPLAN_SCALEOUT_MAX_ATTEMPTS (the client's attempts; 1 = no retries),
// ARMPLAN_SCALEOUT_REQUESTS (the kill test's load), ARMPLAN_SCALEOUT_KEEP (keep the logs' directory).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <thread>

#include "armplan/client/client.hpp"
#include "common/catalogue.hpp"
#include "scaleout/cluster.hpp"
#include "scaleout/nginx_config.hpp"
#include "scaleout/workload.hpp"

namespace armplan::scaleout {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

constexpr int kConcurrency = 16;

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v != nullptr && *v != '\0' ? std::atoi(v) : fallback;
}

std::string deployed_conf() { return std::string(ARMPLAN_SOURCE_DIR) + "/docker/nginx.conf"; }

std::string conf_under_test() {
  const char* v = std::getenv("ARMPLAN_SCALEOUT_NGINX_CONF");
  return v != nullptr && *v != '\0' ? v : deployed_conf();
}

// The requests and their plans, made once per test process.
const std::vector<PoolEntry>& pool() {
  static const std::vector<PoolEntry> p = make_pool(2026, 48);
  return p;
}

ClusterOptions cluster_options() {
  ClusterOptions o;
  o.server_path = ARMPLAN_SERVER_PATH;
  o.nginx_conf = conf_under_test();
  o.replicas = 3;
  o.workers = 1;  // three single-worker replicas on a 2-core machine
  return o;
}

ClientOptions client_options(const Cluster& cluster, const std::string& prefix) {
  ClientOptions o;
  o.base_url = cluster.url();
  o.max_attempts = env_int("ARMPLAN_SCALEOUT_MAX_ATTEMPTS", o.max_attempts);
  // No plan here takes more than a fraction of a second, nor waits more than a few: 30 s of silence
  // is a hang (and ends the call instead of waiting the default 70 s).
  o.read_timeout_ms = 30000;
  o.jitter_seed = 5;
  o.request_id_prefix = prefix;
  return o;
}

void skip_unless_release() {
  if (std::getenv("ARMPLAN_TEST_SANITIZED") != nullptr) GTEST_SKIP() << "not under the sanitizers (release preset only)";
}

// Requests nginx passed to more than one replica, and how many of those were first sent to `address`.
struct ProxyRetries {
  int total_lines = 0, retried = 0, retried_from = 0, with_503 = 0;
  std::map<std::string, int> served_by;  // the replica that answered each plan
};

ProxyRetries proxy_retries(const Cluster& cluster, const std::string& address) {
  ProxyRetries r;
  for (const nlohmann::json& line : cluster.access_log()) {
    if (line.value("uri", "") != "/v1/plan") continue;
    ++r.total_lines;
    const std::string upstreams = line.value("upstream_addr", "");
    const std::string statuses = line.value("upstream_status", "");
    if (upstreams.find(',') != std::string::npos) {
      ++r.retried;
      if (upstreams.rfind(address, 0) == 0) ++r.retried_from;
    }
    if (statuses.find("503") != std::string::npos) ++r.with_503;
    const size_t last = upstreams.rfind(' ');
    ++r.served_by[last == std::string::npos ? upstreams : upstreams.substr(last + 1)];
  }
  return r;
}

// The armplan-worker processes started by the server `server` (a worker's argv[1] is its server's pid).
std::vector<pid_t> workers_of(pid_t server) {
  std::vector<pid_t> out;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/proc", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(entry.path() / "cmdline", std::ios::binary);
    std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t nul = cmdline.find('\0');
    if (nul == std::string::npos) continue;
    const std::string exe = cmdline.substr(0, nul);
    const std::string arg = cmdline.substr(nul + 1, cmdline.find('\0', nul + 1) - nul - 1);
    if (exe.size() >= 14 && exe.compare(exe.size() - 14, 14, "armplan-worker") == 0 && arg == std::to_string(server))
      out.push_back(static_cast<pid_t>(std::stol(name)));
  }
  return out;
}

// GET `path` on replica i itself, one attempt: the HTTP status, 0 without an answer.
int replica_get_status(const Cluster& cluster, int i, const std::string& path) {
  return get_status("http://" + cluster.replica(i).address(), path);
}

std::string describe(const LoadSummary& s, bool with_problems = false) {
  std::string out = std::to_string(s.sent) + " sent, " + std::to_string(s.correct) + " correct plans (" +
                    std::to_string(s.bitwise) + " bit for bit), " + std::to_string(s.wrong) + " wrong, " +
                    std::to_string(s.failed) + " failed, " + std::to_string(s.unfinished) + " unfinished, " +
                    std::to_string(s.client_retried) + " retried by the client";
  if (!s.first_inexact.empty()) out += " (first inexact: " + s.first_inexact + ")";
  if (with_problems)
    for (const std::string& p : s.first_problems) out += "\n  " + p;
  return out;
}

TEST(ScaleoutConfig, TheTestedConfigIsTheDeployedOne) {
  const std::string deployed = read_text_file(deployed_conf());
  // The semantics the issue asks of the load balancer, as deployed.
  for (const char* directive :
       {"proxy_next_upstream error timeout http_502 http_503 non_idempotent;", "proxy_http_version 1.1;",
        "proxy_set_header Connection \"\";", "keepalive 8;", "max_fails=1 fail_timeout=2s", "proxy_read_timeout 65s;",
        "proxy_request_buffering on;", "server armplan:8080 "})
    EXPECT_NE(deployed.find(directive), std::string::npos) << directive;
  EXPECT_NE(deployed.find("pure function of its"), std::string::npos) << "the comment saying why retrying a POST is safe";

  NginxSite site;
  site.listen = "127.0.0.1:18080";
  site.upstreams = {"127.0.0.2:9002", "127.0.0.3:9003", "127.0.0.4:9004"};
  site.dir = "/tmp/x";
  site.access_log = "/tmp/x/access.log";
  site.error_log = "/tmp/x/error.log";
  const std::string rendered = render_nginx_config(deployed, site);
  // Every line that is not per-deployment is kept, in order.
  std::istringstream d(deployed), r(rendered);
  std::vector<std::string> kept, rendered_lines;
  for (std::string line; std::getline(d, line);)
    if (line.find("# per-deployment:") == std::string::npos || line.find_first_not_of(" ") == line.find('#')) kept.push_back(line);
  for (std::string line; std::getline(r, line);)
    if (line.find("(scale-out test)") == std::string::npos) rendered_lines.push_back(line);
  EXPECT_EQ(kept, rendered_lines);
  for (const std::string& u : site.upstreams)
    EXPECT_NE(rendered.find("server " + u + " max_fails=1 fail_timeout=2s;"), std::string::npos) << rendered;
  EXPECT_NE(rendered.find("listen 127.0.0.1:18080;"), std::string::npos);

  // A marker gone is an error, not a silently different test.
  std::string broken = deployed;
  broken.replace(broken.find("# per-deployment: listen"), 24, "");
  EXPECT_THROW(render_nginx_config(broken, site), std::runtime_error);
}

TEST(ScaleoutConfig, NginxAcceptsTheRenderedConfig) {
  skip_unless_release();
  const std::string nginx = find_nginx();
  ASSERT_FALSE(nginx.empty()) << "nginx not found: scripts/setup installs Debian's nginx (or set ARMPLAN_NGINX)";
  char dir_template[] = "/tmp/armplan-nginx-t-XXXXXX";
  ASSERT_NE(::mkdtemp(dir_template), nullptr);
  const std::string dir = dir_template;
  NginxSite site;
  site.listen = "127.0.0.1:" + std::to_string(free_loopback_port());  // nginx -t binds it for a moment
  site.upstreams = {"127.0.0.2:9002", "127.0.0.3:9003", "127.0.0.4:9004"};
  site.dir = dir;
  site.access_log = dir + "/access.log";
  site.error_log = dir + "/error.log";
  {
    std::ofstream out(dir + "/nginx.conf");
    out << render_nginx_config(read_text_file(deployed_conf()), site);
  }
  const std::string command = nginx + " -t -q -e " + dir + "/error.log -p " + dir + "/ -c " + dir + "/nginx.conf 2>&1";
  const int status = std::system(command.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << command << "\n" << Cluster::tail(dir + "/error.log");
  std::system(("rm -rf " + dir).c_str());
}

// With no replica up, nginx's own answers are the contract's error bodies: 503 shutting_down with
// Retry-After (which the client retries), and 413 body_too_large.
TEST(ScaleoutConfig, NginxOwnErrorsAreContractErrors) {
  skip_unless_release();
  ClusterOptions co = cluster_options();
  co.nginx_conf = deployed_conf();
  co.replicas_down = true;
  Cluster cluster(co);
  ASSERT_NO_THROW(cluster.start());
  ClientOptions o = client_options(cluster, "down-");
  o.max_attempts = 2;
  o.backoff_max_ms = 1000;  // the Retry-After floor (1 s) is within it: the client retries once
  o.max_body_bytes = 0;     // let the large body reach nginx
  Client client(o);
  const ClientResult<PlanReply> reply = client.plan(armplan::testing::seed_request(Method::direct));
  ASSERT_FALSE(reply.has_value());
  EXPECT_EQ(reply.error().http_status, 503);
  EXPECT_EQ(reply.error().code, "shutting_down") << client_error_body(reply.error()).dump();
  EXPECT_TRUE(reply.error().retriable);
  EXPECT_EQ(reply.error().retry_after_s, std::optional<int>(1));
  EXPECT_EQ(reply.error().attempts, 2);
  EXPECT_EQ(reply.error().details.value("from", ""), "load_balancer");

  const ClientResult<RawReply> big = client.plan_body(std::string(2 << 20, ' '));
  ASSERT_TRUE(big.has_value()) << client_error_body(big.error()).dump();
  EXPECT_EQ(big->http_status, 413);
  EXPECT_EQ(error_from_reply(*big).code, "body_too_large") << big->body;
}

TEST(Scaleout, SurvivesLosingAReplicaUnderLoad) {
  skip_unless_release();
  const int requests = env_int("ARMPLAN_SCALEOUT_REQUESTS", 1800);
  ASSERT_GE(pool().size(), 32u) << "too few requests of the pool planned in-process";
  Cluster cluster(cluster_options());
  ASSERT_NO_THROW(cluster.start());
  Client client(client_options(cluster, "kill-"));
  LoadOptions lo;
  lo.concurrency = kConcurrency;
  lo.max_requests = requests;
  lo.seed = 7;
  lo.id_prefix = "kill-";
  LoadRun load(client, pool(), lo);
  const Clock::time_point hard_deadline = Clock::now() + seconds(150);
  load.start();

  const bool reached_kill_point = load.wait_completed(requests / 3, seconds(90));
  const std::string victim = cluster.replica(0).address();
  const pid_t victim_pid = cluster.replica(0).pid;
  EXPECT_FALSE(workers_of(victim_pid).empty()) << "no armplan-worker of the victim found in /proc";
  // Kill while the victim holds requests: one planning and some waiting.
  const bool victim_busy = reached_kill_point && cluster.wait_replica_busy(0, seconds(10));
  const Clock::time_point kill_time = Clock::now();
  if (reached_kill_point) {
    cluster.signal_replica(0, SIGKILL);
    const std::optional<int> status = cluster.wait_replica(0, seconds(10));
    EXPECT_TRUE(status && WIFSIGNALED(*status) && WTERMSIG(*status) == SIGKILL);
    // Its workers die with it (PR_SET_PDEATHSIG): no orphan keeps planning.
    bool orphans = true;
    for (const Clock::time_point until = Clock::now() + seconds(5); orphans && Clock::now() < until;) {
      orphans = !workers_of(victim_pid).empty();
      if (orphans) std::this_thread::sleep_for(milliseconds(20));
    }
    EXPECT_FALSE(orphans) << "armplan-worker processes of the killed server still run 5 s after it died";
  }
  const bool finished = load.wait_done(hard_deadline);
  if (!finished) cluster.kill_all();  // unblocks every call, so that the threads can be joined
  load.join();
  ASSERT_TRUE(reached_kill_point) << "the first third of the load did not complete within 90 s";
  ASSERT_TRUE(finished) << "requests still unanswered at the hard deadline: a hang";

  const std::vector<Outcome>& outcomes = load.outcomes();
  const LoadSummary s = summarize(outcomes);
  EXPECT_EQ(s.sent, requests);
  EXPECT_EQ(s.unfinished, 0);
  EXPECT_EQ(s.failed, 0) << describe(s, true);
  EXPECT_EQ(s.wrong, 0) << describe(s, true);
  EXPECT_EQ(s.correct, requests);
  // nginx alone hid the kill (the client's retries are a second line, not needed here).
  EXPECT_EQ(s.client_retried, 0) << "requests the client had to retry: nginx answered them with an error";

  // Throughput: before the kill (after the ramp-up) and after it (until the ramp-down), in this run.
  const double t_kill = load.since_start(kill_time);
  const double t_ramped = nth_completion_s(outcomes, kConcurrency);
  const double t_ramp_down = nth_completion_s(outcomes, requests - kConcurrency);
  const double before = rate_between(outcomes, t_ramped, t_kill);
  const double after = rate_between(outcomes, t_kill, t_ramp_down);
  // What two replicas can do relative to three: the same on 2 cores (each replica's single worker
  // is CPU-bound), 2/3 of it with 3 or more cores.
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  const double two_of_three = std::min(2.0, static_cast<double>(cores)) / std::min(3.0, static_cast<double>(cores));
  EXPECT_GE(after, 0.5 * two_of_three * before) << "throughput did not recover: " << before << " plans/s before the kill, "
                                                << after << " after";
  // Every request in flight at the kill got its plan, and soon.
  int in_flight = 0;
  double recovered_s = 0;
  for (const Outcome& o : outcomes)
    if (o.start_s <= t_kill && o.end_s >= t_kill) {
      ++in_flight;
      recovered_s = std::max(recovered_s, o.end_s - t_kill);
    }
  EXPECT_LT(recovered_s, 15.0) << "a request in flight at the kill took that long to be answered";
  EXPECT_LT(s.max_latency_s, 20.0);

  cluster.stop();
  const ProxyRetries retries = proxy_retries(cluster, victim);
  // The kill hit requests the dead replica held (nginx logs each connection it lost mid-request), and
  // nginx passed them on to another replica; later ones found the port closed and were passed on too.
  const int cut_off = cluster.nginx_cut_off_count();
  EXPECT_TRUE(victim_busy) << "the victim never had a plan running and two waiting";
  EXPECT_GE(cut_off, 1) << "nginx lost no connection mid-request: the kill hit nothing in flight";
  EXPECT_GE(retries.retried_from, 1) << "no request was retried away from the killed replica";
  std::string per_replica;
  for (const auto& [address, n] : retries.served_by) per_replica += " " + address + "=" + std::to_string(n);
  std::printf("scaleout kill: %s; %.1f plans/s before the kill, %.1f after (%d cores); %d requests in flight at the kill, "
              "all answered within %.2f s; p50 %.1f ms, p99 %.1f ms, max %.2f s; nginx retried %d requests on another "
              "replica (%d away from the killed one, %d of them cut off mid-request); plans served by:%s; wall %.1f s\n",
              describe(s).c_str(), before, after, cores, in_flight, recovered_s, latency_percentile_ms(outcomes, 50),
              latency_percentile_ms(outcomes, 99), s.max_latency_s, retries.retried, retries.retried_from,
              cut_off, per_replica.c_str(), s.wall_s);
  if (HasFailure()) std::printf("nginx error log:\n%s\n", Cluster::tail(cluster.error_log_path()).c_str());
}

TEST(Scaleout, RollingRestartLosesNothing) {
  skip_unless_release();
  ASSERT_GE(pool().size(), 32u);
  Cluster cluster(cluster_options());
  ASSERT_NO_THROW(cluster.start());
  Client client(client_options(cluster, "roll-"));
  LoadOptions lo;
  lo.concurrency = kConcurrency;
  lo.max_requests = 6000;  // a bound; stopped when the restarts are done
  lo.seed = 11;
  lo.id_prefix = "roll-";
  LoadRun load(client, pool(), lo);
  const Clock::time_point hard_deadline = Clock::now() + seconds(150);
  load.start();

  std::string problem;
  int readyz_503_seen = 0;
  if (!load.wait_completed(100, seconds(60))) problem = "the first 100 requests did not complete within 60 s";
  for (int i = 0; problem.empty() && i < cluster.replica_count(); ++i) {
    const std::string who = "replica " + cluster.replica(i).address();
    cluster.signal_replica(i, SIGTERM);
    // While it drains, its own /readyz says so (until it stops listening).
    for (const Clock::time_point until = Clock::now() + seconds(5); Clock::now() < until;) {
      const int readyz = replica_get_status(cluster, i, "/readyz");
      if (readyz == 503) ++readyz_503_seen;
      if (readyz != 200) break;
    }
    const std::optional<int> status = cluster.wait_replica(i, seconds(40));
    if (!status) {
      problem = who + " did not exit within 40 s of SIGTERM";
      break;
    }
    EXPECT_TRUE(WIFEXITED(*status) && WEXITSTATUS(*status) == 0) << who << ": " << describe_wait_status(*status);
    bool drained = false, draining = false;
    for (const nlohmann::json& line : cluster.replica_log(i)) {
      draining = draining || line.value("event", "") == "draining";
      if (line.value("event", "") == "stopped") drained = line.value("drained", false);
    }
    EXPECT_TRUE(draining && drained) << who << " did not log a complete drain:\n" << Cluster::tail(cluster.replica(i).log_path);
    try {
      cluster.restart_replica(i);
    } catch (const std::exception& e) {
      problem = who + ": " + e.what();
      break;
    }
    if (!cluster.wait_replica_ready(i, seconds(30))) {
      problem = who + " not ready within 30 s of its restart";
      break;
    }
    // Back in rotation: nginx sends it plans again (after fail_timeout) before the next one stops.
    const Clock::time_point back_deadline = Clock::now() + seconds(30);
    bool serving = false;
    while (!serving && Clock::now() < back_deadline) {
      for (const nlohmann::json& line : cluster.replica_log(i))
        serving = serving || (line.value("event", "") == "plan" && line.value("http_status", 0) == 200);
      if (!serving) std::this_thread::sleep_for(milliseconds(100));
    }
    if (!serving) problem = who + " got no plan through nginx within 30 s of being ready again";
    if (load.completed() >= lo.max_requests) problem = "the load ended before the restarts did";
  }
  load.stop();
  const bool finished = load.wait_done(hard_deadline);
  if (!finished) cluster.kill_all();
  load.join();
  ASSERT_TRUE(problem.empty()) << problem;
  ASSERT_TRUE(finished) << "requests still unanswered at the hard deadline: a hang";

  const std::vector<Outcome>& outcomes = load.outcomes();
  const LoadSummary s = summarize(outcomes);
  EXPECT_GE(s.sent, 300);
  EXPECT_EQ(s.unfinished, 0);
  EXPECT_EQ(s.failed, 0) << describe(s, true);
  EXPECT_EQ(s.wrong, 0) << describe(s, true);
  EXPECT_EQ(s.correct, s.sent);
  EXPECT_EQ(s.client_retried, 0) << "requests the client had to retry: nginx answered them with an error";

  // A draining replica finished what it had admitted: nginx lost no request mid-way (it would have
  // retried it elsewhere, hiding a broken drain from the counts above).
  EXPECT_EQ(cluster.nginx_cut_off_count(), 0) << Cluster::tail(cluster.error_log_path());
  cluster.stop();
  const ProxyRetries retries = proxy_retries(cluster, "");
  std::printf("scaleout rolling restart: %s; p50 %.1f ms, p99 %.1f ms, max %.2f s; nginx retried %d requests on "
              "another replica (%d after a 503 of a draining replica); /readyz seen 503 while draining on %d of %d replicas; "
              "wall %.1f s\n",
              describe(s).c_str(), latency_percentile_ms(outcomes, 50), latency_percentile_ms(outcomes, 99),
              s.max_latency_s, retries.retried, retries.with_503, readyz_503_seen, cluster.replica_count(), s.wall_s);
  if (HasFailure()) std::printf("nginx error log:\n%s\n", Cluster::tail(cluster.error_log_path()).c_str());
}

}  // namespace
}  // namespace armplan::scaleout
