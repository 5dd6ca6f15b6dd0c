#include "attempt_watch.hpp"

// Only the kernel's header has tcp_info's byte counters (glibc's netinet/tcp.h, which cpp-httplib
// includes, stops before them): this file includes no cpp-httplib.
#include <fcntl.h>
#include <linux/tcp.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstddef>

namespace armplan::detail {

std::uint64_t tcp_bytes_received(int fd) {
  struct tcp_info info {};
  socklen_t length = sizeof info;
  if (::getsockopt(fd, IPPROTO_TCP, TCP_INFO, &info, &length) != 0) return 0;
  if (length < offsetof(struct tcp_info, tcpi_bytes_received) + sizeof info.tcpi_bytes_received) return 0;
  return info.tcpi_bytes_received;
}

AttemptWatch::AttemptWatch(std::uint64_t max_bytes, std::chrono::steady_clock::time_point deadline)
    : max_bytes_(max_bytes), deadline_(deadline), thread_([this] { run(); }) {}

AttemptWatch::~AttemptWatch() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    done_ = true;
  }
  changed_.notify_all();
  thread_.join();
  if (fd_ >= 0) ::close(fd_);
}

void AttemptWatch::watch(int fd) {
  // Close-on-exec like cpp-httplib's own socket: a program that starts another while a request
  // is in flight must not hand it this connection.
  const int copy = ::fcntl(fd, F_DUPFD_CLOEXEC, 0);
  std::lock_guard<std::mutex> lock(mutex_);
  if (fd_ >= 0) ::close(fd_);
  fd_ = copy;
}

void AttemptWatch::run() {
  // 2 ms between readings: a flood on loopback (~100-200 MB/s) passes the limit by a few hundred
  // kilobytes at most before the socket is shut.
  constexpr auto kPeriod = std::chrono::milliseconds(2);
  std::unique_lock<std::mutex> lock(mutex_);
  while (!done_) {
    changed_.wait_for(lock, kPeriod);
    if (done_ || fd_ < 0) continue;
    const bool over = tcp_bytes_received(fd_) > max_bytes_;
    const bool late = std::chrono::steady_clock::now() >= deadline_;
    if (!over && !late) continue;
    (over ? over_limit_ : past_deadline_) = true;
    ::shutdown(fd_, SHUT_RDWR);  // the socket, shared with the client's descriptor: its read fails
    ::close(fd_);
    fd_ = -1;
  }
}

}  // namespace armplan::detail
