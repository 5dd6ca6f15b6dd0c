#pragma once
// A scripted HTTP server for client and CLI tests: cpp-httplib on an ephemeral port of 127.0.0.1 in a
// thread of the test process, answering every request with the next canned response of its script
// (the last one repeats) and recording what it received. Header-only, no armplan dependency.

#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace armplan::testing {

struct Canned {
  int status = 200;
  std::string body;
  std::map<std::string, std::string> headers;  // e.g. {"Retry-After", "1"}
  int delay_ms = 0;                            // sleep before answering (read timeouts)
  bool echo_request_id = true;                 // X-Request-Id of the request back in the response
  std::string content_type = "application/json";
  // When > 0: a server that never stops sending. `body` is sent again and again until this many
  // bytes have gone or the client stops reading (chunked, or with a Content-Length of stream_bytes
  // when stream_with_length).
  std::size_t stream_bytes = 0;
  bool stream_with_length = false;
};

inline Canned respond(int status, std::string body) {
  Canned c;
  c.status = status;
  c.body = std::move(body);
  return c;
}

struct Received {
  std::string method;
  std::string path;
  std::string body;
  std::string request_id;    // the X-Request-Id header ("" when absent)
  std::string content_type;
  std::chrono::steady_clock::time_point at;
};

class ScriptedServer {
 public:
  // `host`: the address to listen on (an IPv6 one without brackets).
  explicit ScriptedServer(std::vector<Canned> script = {Canned{}}, std::string host = "127.0.0.1")
      : script_(std::move(script)), host_(std::move(host)) {
    const auto handler = [this](const httplib::Request& req, httplib::Response& res) { answer(req, res); };
    server_.Get(".*", handler);
    server_.Post(".*", handler);
    // Binding before the thread starts: connections made from now on wait in the backlog, so the
    // port is usable as soon as the constructor returns.
    port_ = server_.bind_to_any_port(host_);
    if (port_ <= 0) throw std::runtime_error("cannot bind an ephemeral port");
    thread_ = std::thread([this] { server_.listen_after_bind(); });
  }
  ~ScriptedServer() {
    server_.stop();
    thread_.join();
  }
  ScriptedServer(const ScriptedServer&) = delete;
  ScriptedServer& operator=(const ScriptedServer&) = delete;

  int port() const { return port_; }
  std::string url() const {
    const bool v6 = host_.find(':') != std::string::npos;
    return "http://" + (v6 ? "[" + host_ + "]" : host_) + ":" + std::to_string(port_);
  }

  void set_script(std::vector<Canned> script) {
    const std::lock_guard<std::mutex> lock(mutex_);
    script_ = std::move(script);
    next_ = 0;
  }
  // Computes each response from the request instead of the script (when set).
  void set_responder(std::function<Canned(const Received&, std::size_t index)> responder) {
    const std::lock_guard<std::mutex> lock(mutex_);
    responder_ = std::move(responder);
  }
  std::vector<Received> received() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }
  std::size_t count() const {
    const std::lock_guard<std::mutex> lock(mutex_);
    return received_.size();
  }
  // Bytes of streamed bodies (Canned::stream_bytes) the client accepted, over all responses.
  std::size_t streamed_bytes() const { return streamed_; }

 private:
  void answer(const httplib::Request& req, httplib::Response& res) {
    Received r{req.method, req.path, req.body, req.get_header_value("X-Request-Id"), req.get_header_value("Content-Type"),
               std::chrono::steady_clock::now()};
    Canned c;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      const std::size_t index = received_.size();
      received_.push_back(r);
      if (responder_) {
        c = responder_(r, index);
      } else if (!script_.empty()) {
        c = script_[std::min(next_, script_.size() - 1)];
        ++next_;
      }
    }
    if (c.delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(c.delay_ms));
    res.status = c.status;
    for (const auto& [name, value] : c.headers) res.set_header(name, value);
    if (c.echo_request_id && !r.request_id.empty()) res.set_header("X-Request-Id", r.request_id);
    if (c.stream_bytes > 0) {
      stream(c, res);
      return;
    }
    res.set_content(c.body, c.content_type.c_str());
  }

  void stream(const Canned& c, httplib::Response& res) {
    const std::string unit = c.body.empty() ? std::string(1 << 16, ' ') : c.body;
    const std::size_t total = c.stream_bytes;
    // Writes the next piece at `offset` (at most `limit` bytes); false once the client is gone.
    auto write = [this, unit, total](std::size_t offset, std::size_t limit, httplib::DataSink& sink) {
      const std::size_t at = offset % unit.size();
      const std::size_t n = std::min({unit.size() - at, total - offset, limit});
      if (!sink.write(unit.data() + at, n)) return false;
      streamed_ += n;
      return true;
    };
    if (c.stream_with_length) {
      res.set_content_provider(total, c.content_type.c_str(),
                               [write](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
                                 return write(offset, length, sink);
                               });
    } else {
      res.set_chunked_content_provider(c.content_type.c_str(), [write, total](std::size_t offset, httplib::DataSink& sink) {
        if (offset >= total) {
          sink.done();
          return true;
        }
        return write(offset, total - offset, sink);
      });
    }
  }

  httplib::Server server_;
  int port_ = 0;
  std::thread thread_;
  mutable std::mutex mutex_;
  std::vector<Canned> script_;
  std::string host_;
  std::size_t next_ = 0;
  std::function<Canned(const Received&, std::size_t)> responder_;
  std::vector<Received> received_;
  std::atomic<std::size_t> streamed_{0};
};

// A socket listening on an ephemeral port of 127.0.0.1 (`port` set to it), for the raw servers.
inline int listen_on_loopback(int& port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
  ::listen(fd, 4);
  socklen_t length = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &length);
  port = ntohs(addr.sin_port);
  return fd;
}

// A raw server for what cpp-httplib's own server will not send: it reads a request, then writes
// `head` and calls `more(fd)` until the client hangs up (more returns false) or 30 s pass.
class RawServer {
 public:
  RawServer(std::string head, std::function<bool(int)> more) : head_(std::move(head)), more_(std::move(more)) {
    listen_fd_ = listen_on_loopback(port_);
    thread_ = std::thread([this] {
      const int fd = ::accept(listen_fd_, nullptr, nullptr);
      if (fd < 0) return;
      char buffer[65536];
      std::string request;
      while (request.find("\r\n\r\n") == std::string::npos) {
        const ssize_t n = ::recv(fd, buffer, sizeof buffer, 0);
        if (n <= 0) break;
        request.append(buffer, static_cast<size_t>(n));
      }
      ::send(fd, head_.data(), head_.size(), MSG_NOSIGNAL);
      const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (!stop_ && std::chrono::steady_clock::now() < end && more_(fd)) {
      }
      ::close(fd);
    });
  }
  ~RawServer() {
    stop_ = true;
    ::shutdown(listen_fd_, SHUT_RDWR);
    thread_.join();
    ::close(listen_fd_);
  }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }

 private:
  std::string head_;
  std::function<bool(int)> more_;
  int listen_fd_ = -1, port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// A port on which nothing listens: bound without listen() to learn a free port, then closed. Nothing
// else takes it in the moment between, short of a very busy machine.
inline int unused_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw std::runtime_error("socket() failed");
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  socklen_t size = sizeof addr;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &size) != 0) {
    ::close(fd);
    throw std::runtime_error("bind() failed");
  }
  ::close(fd);
  return ntohs(addr.sin_port);
}

// Accepts connections, reads what arrives and closes without answering: a server that dies mid-request.
class HangUpServer {
 public:
  HangUpServer() {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t size = sizeof addr;
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd_, 16) != 0 ||
        ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &size) != 0) {
      throw std::runtime_error("cannot listen");
    }
    port_ = ntohs(addr.sin_port);
    thread_ = std::thread([this] {
      for (;;) {
        const int c = ::accept(fd_, nullptr, nullptr);
        if (c < 0) return;  // the listening socket was shut down
        if (stopping_) {
          ::close(c);
          return;
        }
        char buffer[4096];
        (void)::recv(c, buffer, sizeof buffer, 0);
        ++hang_ups_;
        ::close(c);
      }
    });
  }
  ~HangUpServer() {
    stopping_ = true;
    ::shutdown(fd_, SHUT_RDWR);
    ::close(fd_);
    thread_.join();
  }
  HangUpServer(const HangUpServer&) = delete;
  HangUpServer& operator=(const HangUpServer&) = delete;
  int port() const { return port_; }
  int hang_ups() const { return hang_ups_; }

 private:
  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stopping_{false};
  std::atomic<int> hang_ups_{0};
  std::thread thread_;
};

}  // namespace armplan::testing
