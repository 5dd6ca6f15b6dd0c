#pragma once
// armplan's own HTTP/1.1 connection handling in front of cpp-httplib's request processing.
//
// Why not cpp-httplib's: Debian's cpp-httplib 0.11 compiles in what a public service cannot live
// with (issue #13): a pool thread is held per connection while a client trickles bytes (5 s per
// read, no total), headers have no count or total limit, chunked bodies are buffered whole on
// every route, pipelined requests are lost in its line reader's buffer, a refused body is read on
// as new requests, and a truncated body is handed to the handler as if complete. Here each
// connection reads a request's head and body itself, within total deadlines and size limits,
// answers what it refuses (then closes the connection, so no refused byte is ever parsed as a
// request), and hands cpp-httplib exactly one complete, canonical request at a time through
// Server::process_request (protected in 0.11). Routing, handlers and response writing stay
// cpp-httplib's. Connection threads grow on demand up to a limit, so clients that hold a
// connection open hold only their own thread, not the threads other clients need.

#include <httplib.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <utility>
#include <vector>

namespace armplan::server {

struct ConnectionLimits {
  std::size_t max_head_bytes = 32 * 1024;        // request line and headers together
  std::size_t max_header_line_bytes = 8 * 1024;  // cpp-httplib's own limit per header line
  int max_headers = 100;
  std::size_t max_body_bytes = 1 << 20;                // decoded body
  std::chrono::milliseconds head_timeout{10000};       // a head, from its first byte to its end
  std::chrono::milliseconds body_timeout{30000};       // a whole body
  std::chrono::milliseconds idle_timeout{5000};        // keep-alive: for the next request's first byte
  std::chrono::milliseconds write_timeout{30000};      // a whole response
  int max_requests_per_connection = 1000;
  int max_connections = 1024;  // beyond: a 429 (overloaded), and the connection closed
  // From one client (client_of_socket): half the total, so that one client holding connections
  // open cannot take them all (the liveness and readiness probes' among them). Beyond: the same 429.
  int max_connections_per_client = 512;
};

// The client a connection belongs to ("" when unknown), for the per-client connection limit and
// the pool's fair share: the peer's IPv4 address (an IPv4-mapped IPv6 one as IPv4), or its IPv6
// /64, which one host may pick its addresses from at will.
std::string client_of_socket(int fd);

using HeaderList = std::vector<std::pair<std::string, std::string>>;

// A request's head as received, once it parsed.
struct RequestHead {
  std::string method;
  std::string target;  // as sent
  std::string path;    // target up to '?'
  std::string version;  // "HTTP/1.1" or "HTTP/1.0"
  HeaderList headers;
  bool chunked = false;
  std::size_t content_length = 0;  // when not chunked (0 without Content-Length)
  bool expect_continue = false;
  bool keep_alive = true;  // what the client asked for (Connection, and the version's default)

  bool has_body() const { return chunked || content_length > 0; }
  // The first value of a header (names are case-insensitive), empty when absent.
  std::string header(std::string_view name) const;
};

// Why a request was refused before it reached a handler.
enum class Refusal {
  malformed,            // 400: the request line, a header or the chunked framing breaks HTTP/1.1
  head_too_large,       // 431: the head, a header line, or the number of headers is over the limit
  body_too_large,       // 413
  version_unsupported,  // 505
  coding_unsupported,   // 501: a transfer coding other than chunked
  timeout,              // 408: the head or the body did not arrive in time
  overloaded,           // 429: more connections than the limit (in all, or from one client)
};

// A response the connection layer writes itself.
struct EarlyAnswer {
  int status = 500;
  std::string content_type = "application/json";
  std::string body;
  HeaderList headers;
};

// What the server decides, before a body is read: nullopt lets the request through to cpp-httplib.
using HeadScreen = std::function<std::optional<EarlyAnswer>(const RequestHead&)>;
// The answer to a refusal (head: when it parsed).
using RefusalAnswer = std::function<EarlyAnswer(Refusal, const std::string& message, const RequestHead* head)>;

enum class HeadParse { complete, malformed, too_large, version_unsupported, coding_unsupported, body_too_large };

// Parses a head (the bytes before its blank line, CRLF line ends), fills `head`; `message` says
// what is wrong when not complete. Pure, for tests.
HeadParse parse_request_head(std::string_view text, const ConnectionLimits& limits, RequestHead& head,
                             std::string& message);

// Incremental chunked-body decoder (RFC 9112 section 7.1): feed it the bytes after the head, as
// they grow; it consumes complete chunks only.
class ChunkedDecoder {
 public:
  enum class State { need_more, done, malformed, too_large };
  explicit ChunkedDecoder(std::size_t max_body_bytes, std::size_t max_line_bytes)
      : max_body_(max_body_bytes), max_line_(max_line_bytes) {}
  // `data` holds every byte of the body so far (from its first); returns the new state. The body
  // as sent -- chunk sizes, extensions and trailers included -- may not exceed max_body_bytes
  // either: otherwise a sender of endless trailers or of one-byte chunks with long extensions
  // would have the server keep every byte it sent (too_large).
  State feed(std::string_view data);
  const std::string& body() const { return body_; }
  std::size_t consumed() const { return pos_; }  // bytes of `data` that belong to the body, once done
  const std::string& error() const { return error_; }

 private:
  std::size_t max_body_, max_line_;
  std::size_t pos_ = 0;
  bool in_trailers_ = false;
  std::string body_, error_;
};

// cpp-httplib's Server with the connection handling above. Configure it as a Server; then
// set_connection_handling() before listening.
class HardenedServer : public httplib::Server {
 public:
  HardenedServer();
  ~HardenedServer() override;
  void set_connection_handling(ConnectionLimits limits, HeadScreen screen, RefusalAnswer refusal);
  // For a handler: the socket of the connection whose request it handles (-1 outside one).
  static int current_client_fd();
  // For a handler: that connection's client (client_of_socket, read once per connection).
  static const std::string& current_client();
  // From now on every response closes its connection (a draining server's clients reconnect).
  void begin_closing();
  // Ends every connection that is not inside a handler at once (before Server::stop()).
  void stop_connections();
  int open_connections() const { return open_connections_.load(); }
  // For a handler (its post-routing step): the response about to be written closes the connection.
  static void request_close_after_response();

 private:
  bool process_and_close_socket(socket_t sock) override;
  void serve_connection(int fd);

  ConnectionLimits limits_;
  HeadScreen screen_;
  RefusalAnswer refusal_;
  int stop_fd_ = -1;  // eventfd: readable once stop_connections() ran
  std::atomic<bool> closing_{false};
  std::atomic<int> open_connections_{0};
  std::mutex clients_mutex_;
  std::unordered_map<std::string, int> connections_by_client_;  // open connections by client_of_socket
};

// Connection threads: one per connection being served, started on demand and kept a while for
// the next, at most `max_threads` (more connections wait for a thread).
class ConnectionThreads : public httplib::TaskQueue {
 public:
  explicit ConnectionThreads(std::size_t max_threads) : max_threads_(max_threads) {}
  ~ConnectionThreads() override;
  void enqueue(std::function<void()> fn) override;
  void shutdown() override;

 private:
  void run();
  std::size_t max_threads_;
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> tasks_;
  std::vector<std::thread> threads_;
  std::size_t idle_ = 0;
  bool shutting_down_ = false;
};

}  // namespace armplan::server
