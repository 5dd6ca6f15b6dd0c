#pragma once
// The plain-http transport of the C++ client: cpp-httplib's client with its socket read through a
// stream of ours that bounds what a server can make it hold.
//
// Why: cpp-httplib 0.11 reads a response's status line and headers without limit and matches the
// status line with std::regex, whose recursion takes ~128 bytes of stack per character, so a
// server sending an endless status line crashed the CLI (SIGSEGV) before any byte count could
// stop it; and it applies its read timeout to each read, not to the attempt. The kernel-counter
// watch (attempt_watch.hpp) bounds bytes only every couple of milliseconds, by which time the
// client may have read megabytes of one line. This stream counts every byte it hands over, so
// the bounds are exact: a head line, the head, and the whole response, and the attempt's deadline
// on every wait. Over https the stream reads the TLS connection cpp-httplib set up (SSL_read on
// its SSL object); a TLS read can still block inside a record, so there the attempt's deadline
// also keeps the watch, which shuts the socket down.
#include <httplib.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <string>

namespace armplan::detail {

// What one attempt may receive, and what it was refused. Shared by the attempt's streams (one
// per connection; the client makes one) and the response handler that ends the head.
class ResponseBudget {
 public:
  enum class Refusal { none, status_line, head_line, head, total };
  struct Limits {
    // A status line (the first line of each head, 100 Continues' too), its CRLF included: the
    // line cpp-httplib matches with std::regex (~128 bytes of stack per character).
    std::size_t status_line_bytes = 1024;
    std::size_t head_line_bytes = 8 * 1024;  // one header line, its CRLF included
    std::size_t head_bytes = 64 * 1024;      // every head line up to the final head's end
    std::uint64_t total_bytes = 0;           // everything the server may send
    std::chrono::steady_clock::time_point deadline;
  };
  explicit ResponseBudget(const Limits& limits) : limits_(limits) {}
  // Called once the final response's headers are read (cpp-httplib's response handler): from
  // here on only the total bounds what is read (the body's own limit is the caller's).
  void end_head() { in_head_ = false; }
  Refusal refusal() const { return refusal_; }
  bool past_deadline() const { return past_deadline_; }
  const Limits& limits() const { return limits_; }

  // How many of the `available` bytes at `data` may be handed over; 0 with refusal() set when
  // none may (available > 0).
  std::size_t admit(const char* data, std::size_t available);
  void note_past_deadline() { past_deadline_ = true; }

 private:
  Limits limits_;
  bool in_head_ = true;
  std::size_t head_read_ = 0;
  std::size_t line_read_ = 0;  // bytes of the current head line so far
  bool status_line_ = true;    // the current head line is a status line
  bool line_blank_ = true;     // the current head line is empty so far (a CR at most)
  std::uint64_t total_read_ = 0;
  Refusal refusal_ = Refusal::none;
  bool past_deadline_ = false;
};

// httplib's ClientImpl for http://, reading through a bounded stream. The budget must outlive it.
// Only the exchange with the server the client connected to goes through process_socket: a
// redirect followed (follow_location), a proxy's CONNECT and digest authentication's second
// request would bypass the stream or re-enter with a spent budget, so the client leaves them off.
class BoundedHttpClient : public httplib::ClientImpl {
 public:
  BoundedHttpClient(const std::string& host, int port, ResponseBudget& budget)
      : httplib::ClientImpl(host, port), budget_(budget) {}

 private:
  bool process_socket(const Socket& socket, std::function<bool(httplib::Stream& strm)> callback) override;
  ResponseBudget& budget_;
};

#ifdef CPPHTTPLIB_OPENSSL_SUPPORT
// The same for https: cpp-httplib connects and shakes hands, the bounded stream reads.
class BoundedHttpsClient : public httplib::SSLClient {
 public:
  BoundedHttpsClient(const std::string& host, int port, ResponseBudget& budget)
      : httplib::SSLClient(host, port), budget_(budget) {}

 private:
  bool process_socket(const Socket& socket, std::function<bool(httplib::Stream& strm)> callback) override;
  ResponseBudget& budget_;
};
#endif

}  // namespace armplan::detail
