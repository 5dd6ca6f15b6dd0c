#include "armplan/server/frame.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>

namespace armplan::server {
namespace {

FrameStatus write_all(int fd, const char* data, size_t size) {
  while (size > 0) {
    const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno == EPIPE || errno == ECONNRESET ? FrameStatus::closed : FrameStatus::error;
    }
    data += n;
    size -= static_cast<size_t>(n);
  }
  return FrameStatus::ok;
}

FrameStatus read_all(int fd, char* data, size_t size, std::chrono::steady_clock::time_point deadline) {
  while (size > 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return FrameStatus::timed_out;
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1 << 30)));
    if (ready < 0) {
      if (errno == EINTR) continue;
      return FrameStatus::error;
    }
    if (ready == 0) continue;  // the loop re-checks the deadline
    const ssize_t n = ::recv(fd, data, size, 0);
    if (n == 0) return FrameStatus::closed;
    if (n < 0) {
      if (errno == EINTR || errno == EAGAIN) continue;
      return errno == ECONNRESET ? FrameStatus::closed : FrameStatus::error;
    }
    data += n;
    size -= static_cast<size_t>(n);
  }
  return FrameStatus::ok;
}

}  // namespace

FrameStatus write_frame(int fd, const std::string& payload) {
  const std::uint32_t size = static_cast<std::uint32_t>(payload.size());
  const unsigned char header[4] = {static_cast<unsigned char>(size), static_cast<unsigned char>(size >> 8),
                                   static_cast<unsigned char>(size >> 16), static_cast<unsigned char>(size >> 24)};
  if (FrameStatus s = write_all(fd, reinterpret_cast<const char*>(header), 4); s != FrameStatus::ok) return s;
  return write_all(fd, payload.data(), payload.size());
}

FrameStatus read_frame(int fd, std::string& payload, std::chrono::steady_clock::time_point deadline,
                       std::uint32_t max_bytes) {
  unsigned char header[4];
  if (FrameStatus s = read_all(fd, reinterpret_cast<char*>(header), 4, deadline); s != FrameStatus::ok) return s;
  const std::uint32_t size = static_cast<std::uint32_t>(header[0]) | static_cast<std::uint32_t>(header[1]) << 8 |
                             static_cast<std::uint32_t>(header[2]) << 16 | static_cast<std::uint32_t>(header[3]) << 24;
  if (size > max_bytes) return FrameStatus::error;
  payload.resize(size);
  return read_all(fd, payload.data(), size, deadline);
}

FrameStatus send_job(int fd, const std::string& meta, const std::string& body,
                     std::chrono::steady_clock::time_point deadline) {
  FrameStatus s = write_frame(fd, meta);
  if (s == FrameStatus::ok) s = write_frame(fd, body);
  std::string receipt;
  if (s == FrameStatus::ok) s = read_frame(fd, receipt, deadline, 0);
  return s;
}

FrameStatus read_answer(int fd, std::string& meta, std::string& body,
                        std::chrono::steady_clock::time_point deadline) {
  FrameStatus s = read_frame(fd, meta, deadline);
  if (s == FrameStatus::ok) s = read_frame(fd, body, deadline);
  return s;
}

FrameStatus take_job(int fd, std::string& meta, std::string& body) {
  const auto forever = std::chrono::steady_clock::time_point::max();
  FrameStatus s = read_frame(fd, meta, forever);
  if (s == FrameStatus::ok) s = read_frame(fd, body, forever);
  if (s == FrameStatus::ok) s = write_frame(fd, std::string());
  return s;
}

FrameStatus send_answer(int fd, const std::string& meta, const std::string& body) {
  FrameStatus s = write_frame(fd, meta);
  if (s == FrameStatus::ok) s = write_frame(fd, body);
  return s;
}

}  // namespace armplan::server
