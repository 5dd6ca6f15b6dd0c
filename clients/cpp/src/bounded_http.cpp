#include "bounded_http.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#ifdef CPPHTTPLIB_OPENSSL_SUPPORT
#include <openssl/err.h>
#endif

#include <algorithm>
#include <cerrno>
#include <cstring>

namespace armplan::detail {

std::size_t ResponseBudget::admit(const char* data, std::size_t available) {
  if (available == 0) return 0;
  std::size_t n =
      static_cast<std::size_t>(std::min<std::uint64_t>(available, limits_.total_bytes - total_read_));
  if (n == 0) {
    refusal_ = Refusal::total;
    return 0;
  }
  if (in_head_) {
    // cpp-httplib reads head lines a byte at a time, so stopping within a line costs nothing.
    std::size_t k = 0;
    for (; k < n; ++k) {
      if (head_read_ + k >= limits_.head_bytes) {
        if (k == 0) refusal_ = Refusal::head;
        break;
      }
      if (data[k] == '\n') {
        // After a blank line (a head's end: an interim 100 Continue's) comes a status line.
        status_line_ = line_blank_;
        line_read_ = 0;
        line_blank_ = true;
        continue;
      }
      const std::size_t line_limit = status_line_ ? limits_.status_line_bytes : limits_.head_line_bytes;
      if (line_read_ + 1 >= line_limit) {  // leaves room for the line's '\n'
        if (k == 0) refusal_ = status_line_ ? Refusal::status_line : Refusal::head_line;
        break;
      }
      ++line_read_;
      line_blank_ = line_blank_ && data[k] == '\r';
    }
    n = k;
    head_read_ += n;
  }
  total_read_ += n;
  return n;
}

namespace {

using Clock = std::chrono::steady_clock;

// A connected socket (or a TLS connection on it) whose reads and writes wait at most their timeout
// and never past the budget's deadline, and whose reads hand over only what the budget admits.
class BoundedStream final : public httplib::Stream {
 public:
  BoundedStream(int fd, void* tls, std::chrono::microseconds read_timeout,
                std::chrono::microseconds write_timeout, ResponseBudget& budget)
      : fd_(fd), tls_(tls), read_timeout_(read_timeout), write_timeout_(write_timeout), budget_(budget) {}

  bool is_readable() const override {
    return begin_ < end_ || tls_pending() || wait_for(POLLIN, read_timeout_);
  }
  bool is_writable() const override { return wait_for(POLLOUT, write_timeout_); }

  ssize_t read(char* ptr, size_t size) override {
    if (size == 0) return 0;
    if (begin_ == end_) {
      const ssize_t got = fill();
      if (got <= 0) return got;
      begin_ = 0;
      end_ = static_cast<std::size_t>(got);
    }
    const std::size_t n = budget_.admit(buffer_ + begin_, std::min(size, end_ - begin_));
    if (n == 0) return -1;  // refused: the caller fails the attempt as a read error
    std::memcpy(ptr, buffer_ + begin_, n);
    begin_ += n;
    return static_cast<ssize_t>(n);
  }

  ssize_t write(const char* ptr, size_t size) override {
    if (size == 0) return 0;
#ifdef CPPHTTPLIB_OPENSSL_SUPPORT
    if (tls_ != nullptr) {
      SSL* ssl = static_cast<SSL*>(tls_);
      for (;;) {
        ERR_clear_error();
        const int sent = SSL_write(ssl, ptr, static_cast<int>(std::min<size_t>(size, 1 << 30)));
        if (sent > 0) return sent;
        const int why = SSL_get_error(ssl, sent);
        if (why == SSL_ERROR_WANT_WRITE ? wait_for(POLLOUT, write_timeout_)
                                        : why == SSL_ERROR_WANT_READ && wait_for(POLLIN, write_timeout_))
          continue;
        return -1;
      }
    }
#endif
    // Never blocked in send(): a server that drains the request slowly must not hold the attempt
    // past its deadline (each blocking send would only be bounded by SO_SNDTIMEO).
    for (;;) {
      if (!wait_for(POLLOUT, write_timeout_)) return -1;
      const ssize_t sent = ::send(fd_, ptr, size, MSG_NOSIGNAL | MSG_DONTWAIT);
      if (sent >= 0 || (errno != EINTR && errno != EAGAIN && errno != EWOULDBLOCK)) return sent;
    }
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override {
    address(::getpeername, ip, port);
  }
  void get_local_ip_and_port(std::string& ip, int& port) const override {
    address(::getsockname, ip, port);
  }
  socket_t socket() const override {
    return fd_;
  }

 private:
  // Reads what the connection has into the buffer: > 0 bytes, 0 at its end, -1 on an error or
  // when nothing came within the read timeout (or before the deadline).
  ssize_t fill() {
#ifdef CPPHTTPLIB_OPENSSL_SUPPORT
    if (tls_ != nullptr) {
      SSL* ssl = static_cast<SSL*>(tls_);
      if (!tls_pending() && !wait_for(POLLIN, read_timeout_)) return -1;
      for (;;) {
        ERR_clear_error();  // SSL_get_error reads the thread's queue: an old error would read as this one's
        const int got = SSL_read(ssl, buffer_, sizeof buffer_);
        if (got > 0) return got;
        const int why = SSL_get_error(ssl, got);
        if (why == SSL_ERROR_ZERO_RETURN) return 0;
        // A record not yet whole (or a renegotiation's write): wait for the socket again.
        if (why == SSL_ERROR_WANT_READ ? wait_for(POLLIN, read_timeout_)
                                       : why == SSL_ERROR_WANT_WRITE && wait_for(POLLOUT, read_timeout_))
          continue;
        return -1;
      }
    }
#endif
    if (!wait_for(POLLIN, read_timeout_)) return -1;
    ssize_t got;
    do {
      got = ::recv(fd_, buffer_, sizeof buffer_, 0);
    } while (got < 0 && errno == EINTR);
    return got;
  }

  // Bytes the TLS layer has decrypted and not handed over (they need no wait).
  bool tls_pending() const {
#ifdef CPPHTTPLIB_OPENSSL_SUPPORT
    return tls_ != nullptr && SSL_pending(static_cast<SSL*>(tls_)) > 0;
#else
    return false;
#endif
  }

  // Waits for `events` at most `timeout`, and never past the attempt's deadline.
  bool wait_for(short events, std::chrono::microseconds timeout) const {
    const Clock::time_point until = std::min(Clock::now() + timeout, budget_.limits().deadline);
    for (;;) {
      // Past the deadline nothing more is read, even what is there (a steady trickle would
      // otherwise always find a byte ready).
      if (Clock::now() >= budget_.limits().deadline) {
        budget_.note_past_deadline();
        return false;
      }
      const auto left = std::chrono::ceil<std::chrono::milliseconds>(until - Clock::now()).count();
      pollfd p{fd_, events, 0};
      const int ready = ::poll(&p, 1, static_cast<int>(std::max<std::int64_t>(0, left)));
      if (ready > 0) return true;
      if (ready < 0 && errno == EINTR) continue;
      if (ready == 0 && Clock::now() >= budget_.limits().deadline) budget_.note_past_deadline();
      return false;
    }
  }

  template <class Name>
  void address(Name name, std::string& ip, int& port) const {
    sockaddr_storage a{};
    socklen_t length = sizeof a;
    ip.clear();
    port = 0;
    if (name(fd_, reinterpret_cast<sockaddr*>(&a), &length) != 0) return;
    char text[INET6_ADDRSTRLEN] = {};
    if (a.ss_family == AF_INET) {
      const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
      ::inet_ntop(AF_INET, &v4->sin_addr, text, sizeof text);
      port = ntohs(v4->sin_port);
    } else if (a.ss_family == AF_INET6) {
      const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
      ::inet_ntop(AF_INET6, &v6->sin6_addr, text, sizeof text);
      port = ntohs(v6->sin6_port);
    }
    ip = text;
  }

  int fd_;
  void* tls_;  // the connection's SSL object, or nullptr
  std::chrono::microseconds read_timeout_, write_timeout_;
  ResponseBudget& budget_;
  char buffer_[4096];
  std::size_t begin_ = 0, end_ = 0;
};

// The attempt's exchange on `fd` (and its TLS connection, if any) through a bounded stream.
bool exchange_bounded(int fd, void* tls, std::chrono::microseconds read_timeout,
                      std::chrono::microseconds write_timeout, ResponseBudget& budget,
                      const std::function<bool(httplib::Stream& strm)>& callback) {
  BoundedStream stream(fd, tls, read_timeout, write_timeout, budget);
  return callback(stream);
}

}  // namespace

bool BoundedHttpClient::process_socket(const Socket& socket,
                                       std::function<bool(httplib::Stream& strm)> callback) {
  return exchange_bounded(
      socket.sock, nullptr,
      std::chrono::seconds(read_timeout_sec_) + std::chrono::microseconds(read_timeout_usec_),
      std::chrono::seconds(write_timeout_sec_) + std::chrono::microseconds(write_timeout_usec_), budget_,
      callback);
}

#ifdef CPPHTTPLIB_OPENSSL_SUPPORT
bool BoundedHttpsClient::process_socket(const Socket& socket,
                                        std::function<bool(httplib::Stream& strm)> callback) {
  return exchange_bounded(
      socket.sock, socket.ssl,
      std::chrono::seconds(read_timeout_sec_) + std::chrono::microseconds(read_timeout_usec_),
      std::chrono::seconds(write_timeout_sec_) + std::chrono::microseconds(write_timeout_usec_), budget_,
      callback);
}
#endif

}  // namespace armplan::detail
