#pragma once
// The deadline of one https attempt, kept from outside the client's reads. The client's own stream
// (bounded_http.hpp) bounds what a response may send and how long each wait lasts, but over TLS
// one read can block inside a record that never completes. The watch reads the kernel's count of
// the bytes the connection has received (TCP_INFO) every couple of milliseconds and shuts the
// socket down once the attempt's deadline passes (or the count passes a limit, a second bound
// behind the stream's exact one); the client's read then fails and the caller reports why.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>

namespace armplan::detail {

class AttemptWatch {
 public:
  // max_bytes: everything the server may send (head and body); deadline: the attempt's end.
  AttemptWatch(std::uint64_t max_bytes, std::chrono::steady_clock::time_point deadline);
  ~AttemptWatch();  // stops watching; the socket's duplicate is closed
  AttemptWatch(const AttemptWatch&) = delete;
  AttemptWatch& operator=(const AttemptWatch&) = delete;
  // From the client's socket-options callback: watch this socket (a duplicate is kept, so that
  // the watch never acts on a descriptor number the client has closed and the system reused).
  void watch(int fd);
  bool over_limit() const { return over_limit_.load(); }
  bool past_deadline() const { return past_deadline_.load(); }

 private:
  void run();
  std::uint64_t max_bytes_;
  std::chrono::steady_clock::time_point deadline_;
  std::mutex mutex_;
  std::condition_variable changed_;
  int fd_ = -1;  // our duplicate; guarded by mutex_
  bool done_ = false;
  std::atomic<bool> over_limit_{false}, past_deadline_{false};
  std::thread thread_;
};

// Bytes the TCP connection of `fd` has received so far (0 if the kernel does not say).
std::uint64_t tcp_bytes_received(int fd);

}  // namespace armplan::detail
