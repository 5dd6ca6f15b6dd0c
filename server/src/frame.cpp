#include "armplan/server/frame.hpp"

#include <poll.h>
#include <sched.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <string>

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

FrameStatus read_all(int fd, char* data, size_t size, std::chrono::steady_clock::time_point deadline,
                     std::chrono::steady_clock::time_point spin_until = {}) {
  while (size > 0) {
    // What has arrived is taken at once (a message comes in one write, so usually all of it has);
    // poll only when nothing is there yet.
    const ssize_t n = ::recv(fd, data, size, MSG_DONTWAIT);
    if (n > 0) {
      data += n;
      size -= static_cast<size_t>(n);
      continue;
    }
    if (n == 0) return FrameStatus::closed;
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) return errno == ECONNRESET ? FrameStatus::closed : FrameStatus::error;
    const auto now = std::chrono::steady_clock::now();
    if (now < spin_until && now < deadline) continue;  // waiting without sleeping (read_answer, why)
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now);
    if (left.count() <= 0) return FrameStatus::timed_out;
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1 << 30)));
    if (ready < 0 && errno != EINTR) return FrameStatus::error;
  }
  return FrameStatus::ok;
}

// Frames as one write: the peer wakes once with the whole message there, instead of once per
// piece (a 4-byte size, then its payload, then the next).
FrameStatus write_frames(int fd, const std::string& first, const std::string* second) {
  std::string message;
  message.reserve(8 + first.size() + (second ? second->size() : 0));
  for (const std::string* payload : {&first, second}) {
    if (!payload) continue;
    const std::uint32_t size = static_cast<std::uint32_t>(payload->size());
    for (int shift = 0; shift < 32; shift += 8) message.push_back(static_cast<char>((size >> shift) & 0xff));
    message += *payload;
  }
  return write_all(fd, message.data(), message.size());
}

// The CPU a notice names: 1-6 decimal digits; -1 for "-1"; -2 for a frame that is no notice
// (metadata is a JSON object, and anything else a worker sends there is its failure, not a notice).
int notice_cpu(const std::string& frame) {
  if (frame == "-1") return -1;
  if (frame.empty() || frame.size() > 6) return -2;
  int cpu = 0;
  for (const char c : frame) {
    if (c < '0' || c > '9') return -2;
    cpu = cpu * 10 + (c - '0');
  }
  return cpu;
}

bool is_notice(const std::string& frame) { return notice_cpu(frame) >= -1; }

}  // namespace

FrameStatus write_frame(int fd, const std::string& payload) { return write_frames(fd, payload, nullptr); }

FrameStatus read_frame(int fd, std::string& payload, std::chrono::steady_clock::time_point deadline,
                       std::uint32_t max_bytes, std::chrono::steady_clock::time_point spin_until) {
  unsigned char header[4];
  if (FrameStatus s = read_all(fd, reinterpret_cast<char*>(header), 4, deadline, spin_until); s != FrameStatus::ok)
    return s;
  const std::uint32_t size = static_cast<std::uint32_t>(header[0]) | static_cast<std::uint32_t>(header[1]) << 8 |
                             static_cast<std::uint32_t>(header[2]) << 16 | static_cast<std::uint32_t>(header[3]) << 24;
  if (size > max_bytes) return FrameStatus::error;
  payload.resize(size);
  return read_all(fd, payload.data(), size, deadline, spin_until);
}

FrameStatus send_job(int fd, const std::string& meta, const std::string& body,
                     std::chrono::steady_clock::time_point deadline) {
  FrameStatus s = write_frames(fd, meta, &body);
  std::string receipt;
  if (s == FrameStatus::ok) s = read_frame(fd, receipt, deadline, 0);
  return s;
}

FrameStatus read_answer(int fd, std::string& meta, std::string& body,
                        std::chrono::steady_clock::time_point deadline) {
  FrameStatus s = read_frame(fd, meta, deadline);
  std::chrono::steady_clock::time_point spin_until{};
  if (s == FrameStatus::ok && is_notice(meta)) {
    // The notice: the answer follows within the worker's serialisation. Waking a thread asleep on
    // another, idle CPU takes ~50 us on these machines (docs/performance.md, "Where the edge goes");
    // spinning, it sees the answer within a few. Only from another CPU than the worker's: there
    // spinning would keep the worker from writing the answer it waits for. Without yielding: a
    // yield can hand the CPU to another worker's planning for a whole time slice (measured: edge
    // p90 at 8 clients 1.0 -> 2.3-4.7 ms), where the spin costs that planning at most kAnswerSpin.
    const int worker_cpu = notice_cpu(meta);
    if (worker_cpu >= 0 && worker_cpu != ::sched_getcpu())
      spin_until = std::min(deadline, std::chrono::steady_clock::now() + kAnswerSpin);
    s = read_frame(fd, meta, deadline, kMaxFrameBytes, spin_until);
    if (s == FrameStatus::ok && is_notice(meta)) return FrameStatus::error;  // one notice at most
  }
  if (s == FrameStatus::ok) s = read_frame(fd, body, deadline, kMaxFrameBytes, spin_until);
  return s;
}

FrameStatus take_job(int fd, std::string& meta, std::string& body) {
  const auto forever = std::chrono::steady_clock::time_point::max();
  FrameStatus s = read_frame(fd, meta, forever);
  if (s == FrameStatus::ok) s = read_frame(fd, body, forever);
  if (s == FrameStatus::ok) s = write_frame(fd, std::string());
  return s;
}

FrameStatus read_hello(int fd, std::chrono::steady_clock::time_point deadline) {
  std::string hello;
  const FrameStatus s = read_frame(fd, hello, deadline, 64);
  return s == FrameStatus::ok && hello != kWorkerHello ? FrameStatus::error : s;
}

FrameStatus send_hello(int fd) { return write_frame(fd, kWorkerHello); }

FrameStatus send_notice(int fd) { return write_frame(fd, std::to_string(std::max(-1, ::sched_getcpu()))); }

FrameStatus send_answer(int fd, const std::string& meta, const std::string& body) {
  return write_frames(fd, meta, &body);
}

}  // namespace armplan::server
