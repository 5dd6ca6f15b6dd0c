#include "scaleout/cluster.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "armplan/client/client.hpp"
#include "scaleout/nginx_config.hpp"

namespace armplan::scaleout {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;

// fork + exec with stdin from /dev/null and stdout/stderr to files, every other descriptor closed
// (the test process holds client sockets that a child must not keep open), an empty signal mask
// (the client blocks SIGPIPE in its threads), and `death_signal` when this process dies.
pid_t spawn_child(const std::vector<std::string>& args, const std::string& out_path, const std::string& err_path,
                  int death_signal) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid != 0) return pid;  // -1 on failure
  // The child: async-signal-safe calls only.
  ::prctl(PR_SET_PDEATHSIG, death_signal);
  if (::getppid() != parent) ::_exit(127);
  const int in = ::open("/dev/null", O_RDONLY);
  const int out = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  const int err = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (in < 0 || out < 0 || err < 0) ::_exit(126);
  ::dup2(in, 0);
  ::dup2(out, 1);
  ::dup2(err, 2);
  if (::close_range(3, ~0U, 0) != 0)
    for (int fd = 3; fd < 4096; ++fd) ::close(fd);
  sigset_t none;
  sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);
  ::execv(argv[0], argv.data());
  ::_exit(127);
}

std::vector<nlohmann::json> json_lines(const std::string& path) {
  std::vector<nlohmann::json> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_object()) out.push_back(std::move(j));
  }
  return out;
}


}  // namespace

int get_status(const std::string& base_url, const std::string& path) {
  ClientOptions o;
  o.base_url = base_url;
  o.max_attempts = 1;
  o.connect_timeout_ms = 1000;
  o.read_timeout_ms = 5000;
  Client client(o);
  const ClientResult<RawReply> r = client.get(path);
  return r ? r->http_status : 0;
}

int free_loopback_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return 0;
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) == 0)
    port = ntohs(a.sin_port);
  ::close(fd);
  return port;
}

std::string find_nginx() {
  if (const char* env = std::getenv("ARMPLAN_NGINX"); env != nullptr && *env != '\0') return env;
  if (::access("/usr/sbin/nginx", X_OK) == 0) return "/usr/sbin/nginx";
  if (const char* path = std::getenv("PATH")) {
    std::istringstream dirs(path);
    std::string d;
    while (std::getline(dirs, d, ':'))
      if (!d.empty() && ::access((d + "/nginx").c_str(), X_OK) == 0) return d + "/nginx";
  }
  return {};
}

std::optional<int> wait_exit(pid_t pid, milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    int status = 0;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return status;
    if (r < 0 && errno != EINTR) return -1;
    if (Clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(milliseconds(5));
  }
}

std::string describe_wait_status(int status) {
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "signal " + std::to_string(WTERMSIG(status)) + " (" + ::strsignal(WTERMSIG(status)) + ")";
  return "status " + std::to_string(status);
}

std::string Cluster::tail(const std::string& path, std::size_t bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "(no " + path + ")";
  std::ostringstream s;
  s << in.rdbuf();
  const std::string text = s.str();
  return text.size() <= bytes ? text : "..." + text.substr(text.size() - bytes);
}

Cluster::Cluster(ClusterOptions options) : options_(std::move(options)) {
  std::string pattern = (fs::temp_directory_path() / "armplan-scaleout-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed: " + std::string(std::strerror(errno)));
  dir_ = pattern;
  // As root, nginx's workers run as its default unprivileged user and must reach the temp
  // directories inside (which nginx creates and hands to that user).
  if (::geteuid() == 0) ::chmod(dir_.c_str(), 0755);
  for (int i = 0; i < options_.replicas; ++i) {
    Replica r;
    r.host = "127.0.0." + std::to_string(2 + i);
    replicas_.push_back(r);
  }
}

Cluster::~Cluster() {
  stop();
  if (const char* keep = std::getenv("ARMPLAN_SCALEOUT_KEEP"); keep != nullptr && *keep != '\0') {
    std::fprintf(stderr, "scaleout: kept %s\n", dir_.c_str());
    return;
  }
  std::error_code ignored;
  fs::remove_all(dir_, ignored);
}

void Cluster::start_replica(Replica& r, bool fixed_port) {
  const auto deadline = Clock::now() + std::chrono::seconds(30);
  for (;;) {
    ++r.incarnation;
    const int index = static_cast<int>(&r - replicas_.data());
    r.log_path = dir_ + "/replica-" + std::to_string(index) + "-" + std::to_string(r.incarnation) + ".log";
    std::vector<std::string> args = {options_.server_path, "--host", r.host, "--port",
                                     fixed_port ? std::to_string(r.port) : "0", "--workers", std::to_string(options_.workers),
                                     "--queue", std::to_string(options_.queue), "--log-format", "json", "--log-level", "info"};
    args.insert(args.end(), options_.extra_server_args.begin(), options_.extra_server_args.end());
    r.pid = spawn_child(args, "/dev/null", r.log_path, SIGKILL);
    if (r.pid < 0) throw std::runtime_error("fork failed: " + std::string(std::strerror(errno)));
    while (Clock::now() < deadline) {
      for (const nlohmann::json& line : json_lines(r.log_path)) {
        if (line.value("event", "") == "listening") {
          r.port = line.value("port", 0);
          if (r.port <= 0) throw std::runtime_error("replica " + r.host + " logged no port: " + line.dump());
          return;
        }
      }
      if (const std::optional<int> status = wait_exit(r.pid, milliseconds(0))) {
        r.pid = -1;
        // The port of a restarted replica may still be held for a moment: try again.
        if (fixed_port && Clock::now() < deadline) {
          std::this_thread::sleep_for(milliseconds(200));
          break;
        }
        throw std::runtime_error("armplan-server on " + r.host + " ended (" + describe_wait_status(*status) +
                                 ") before listening:\n" + tail(r.log_path));
      }
      std::this_thread::sleep_for(milliseconds(20));
    }
    if (r.pid < 0) continue;
    throw std::runtime_error("armplan-server on " + r.host + " did not log \"listening\" within 30 s:\n" + tail(r.log_path));
  }
}

void Cluster::start_nginx() {
  std::string nginx = options_.nginx_path.empty() ? find_nginx() : options_.nginx_path;
  if (nginx.empty())
    throw std::runtime_error("nginx not found (Debian package nginx: scripts/setup installs it; or set ARMPLAN_NGINX)");
  const std::string deployed = read_text_file(options_.nginx_conf);
  nginx_config_path_ = dir_ + "/nginx.conf";
  std::string last_error;
  for (int attempt = 0; attempt < 5; ++attempt) {
    NginxSite site;
    nginx_port_ = free_loopback_port();
    site.listen = "127.0.0.1:" + std::to_string(nginx_port_);
    for (const Replica& r : replicas_) site.upstreams.push_back(r.address());
    site.dir = dir_;
    site.access_log = access_log_path();
    site.error_log = error_log_path();
    {
      std::ofstream out(nginx_config_path_);
      out << render_nginx_config(deployed, site);
    }
    // -e: the error log before the configuration is read (Debian's default is stderr already).
    const std::vector<std::string> args = {nginx, "-e", error_log_path(), "-p", dir_ + "/", "-c", nginx_config_path_,
                                           "-g", "daemon off;"};
    // SIGTERM when this process dies: nginx's fast shutdown, which also stops its workers (SIGKILL
    // would leave them running with the listening socket).
    nginx_pid_ = spawn_child(args, dir_ + "/nginx.stdout", dir_ + "/nginx.stderr", SIGTERM);
    if (nginx_pid_ < 0) throw std::runtime_error("fork failed: " + std::string(std::strerror(errno)));
    const auto deadline = Clock::now() + std::chrono::seconds(20);
    std::optional<int> exited;
    while (Clock::now() < deadline) {
      exited = wait_exit(nginx_pid_, milliseconds(0));
      if (exited) break;
      if (get_status(url(), "/healthz") != 0) return;  // nginx answers (whatever the replicas do)
      std::this_thread::sleep_for(milliseconds(20));
    }
    if (exited) {
      nginx_pid_ = -1;
      last_error = "nginx ended (" + describe_wait_status(*exited) + "):\n" + tail(error_log_path()) + tail(dir_ + "/nginx.stderr");
      continue;  // most likely the port was taken meanwhile: another one
    }
    last_error = "nginx did not answer within 20 s:\n" + tail(error_log_path());
    break;
  }
  throw std::runtime_error(last_error);
}

void Cluster::start() {
  if (options_.replicas_down) {
    for (Replica& r : replicas_) r.port = free_loopback_port();  // free on 127.0.0.1, so most likely on r.host
    start_nginx();
    return;
  }
  for (Replica& r : replicas_) start_replica(r, false);
  for (int i = 0; i < replica_count(); ++i)
    if (!wait_replica_ready(i, std::chrono::seconds(30)))
      throw std::runtime_error("replica " + replicas_[static_cast<size_t>(i)].address() + " not ready:\n" +
                               tail(replicas_[static_cast<size_t>(i)].log_path));
  start_nginx();
  const auto deadline = Clock::now() + std::chrono::seconds(20);
  while (get_status(url(), "/readyz") != 200) {
    if (Clock::now() > deadline) throw std::runtime_error("nginx's /readyz is not 200:\n" + tail(error_log_path()));
    std::this_thread::sleep_for(milliseconds(50));
  }
}

void Cluster::signal_replica(int i, int signal) {
  const Replica& r = replicas_.at(static_cast<size_t>(i));
  if (r.pid <= 0) throw std::runtime_error("replica " + r.address() + " is not running");
  ::kill(r.pid, signal);
}

std::optional<int> Cluster::wait_replica(int i, milliseconds timeout) {
  Replica& r = replicas_.at(static_cast<size_t>(i));
  if (r.pid <= 0) return std::nullopt;
  const std::optional<int> status = wait_exit(r.pid, timeout);
  if (status) r.pid = -1;
  return status;
}

void Cluster::restart_replica(int i) {
  Replica& r = replicas_.at(static_cast<size_t>(i));
  if (r.pid > 0) throw std::runtime_error("replica " + r.address() + " still runs");
  start_replica(r, true);
}

bool Cluster::wait_replica_ready(int i, milliseconds timeout) const {
  const Replica& r = replicas_.at(static_cast<size_t>(i));
  const auto deadline = Clock::now() + timeout;
  const std::string base = "http://" + r.address();
  while (Clock::now() < deadline) {
    if (get_status(base, "/readyz") == 200) return true;
    std::this_thread::sleep_for(milliseconds(20));
  }
  return false;
}

std::optional<double> Cluster::replica_metric(int i, const std::string& name) const {
  ClientOptions o;
  o.base_url = "http://" + replicas_.at(static_cast<size_t>(i)).address();
  o.max_attempts = 1;
  o.connect_timeout_ms = 1000;
  o.read_timeout_ms = 5000;
  Client client(o);
  const ClientResult<RawReply> r = client.get("/metrics");
  if (!r || r->http_status != 200) return std::nullopt;
  std::istringstream lines(r->body);
  for (std::string line; std::getline(lines, line);)
    if (line.size() > name.size() && line.compare(0, name.size(), name) == 0 && line[name.size()] == ' ')
      return std::strtod(line.c_str() + name.size() + 1, nullptr);
  return std::nullopt;
}

bool Cluster::wait_replica_busy(int i, milliseconds timeout) const {
  for (const auto until = Clock::now() + timeout; Clock::now() < until;)
    if (replica_metric(i, "armplan_queue_depth").value_or(0) >= 2 && replica_metric(i, "armplan_workers_busy").value_or(0) >= 1)
      return true;
  return false;
}

int Cluster::nginx_cut_off_count() const {
  std::ifstream in(error_log_path());
  int n = 0;
  for (std::string line; std::getline(in, line);)
    if (line.find("prematurely closed") != std::string::npos || line.find("reset by peer") != std::string::npos) ++n;
  return n;
}

std::vector<nlohmann::json> Cluster::replica_log(int i) const { return json_lines(replicas_.at(static_cast<size_t>(i)).log_path); }

std::vector<nlohmann::json> Cluster::access_log() const { return json_lines(access_log_path()); }

void Cluster::stop() {
  if (nginx_pid_ > 0) {
    ::kill(nginx_pid_, SIGTERM);
    if (!wait_exit(nginx_pid_, std::chrono::seconds(10))) {
      ::kill(nginx_pid_, SIGKILL);
      wait_exit(nginx_pid_, std::chrono::seconds(5));
    }
    nginx_pid_ = -1;
  }
  for (Replica& r : replicas_)
    if (r.pid > 0) ::kill(r.pid, SIGTERM);
  for (Replica& r : replicas_) {
    if (r.pid <= 0) continue;
    if (!wait_exit(r.pid, std::chrono::seconds(35))) {
      ::kill(r.pid, SIGKILL);
      wait_exit(r.pid, std::chrono::seconds(5));
    }
    r.pid = -1;
  }
}

void Cluster::kill_all() {
  for (Replica& r : replicas_)
    if (r.pid > 0) ::kill(r.pid, SIGKILL);
  if (nginx_pid_ > 0) ::kill(nginx_pid_, SIGTERM);
}

}  // namespace armplan::scaleout
