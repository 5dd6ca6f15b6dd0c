// The frames between the server and a worker (frame.hpp), over a socketpair: the answer after the
// worker's notice, however soon or late it follows, and what a notice may not be.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>

#include "armplan/server/frame.hpp"

namespace armplan::server {
namespace {

using Clock = std::chrono::steady_clock;

struct Channel {
  int server = -1, worker = -1;
  Channel() {
    int fds[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM, 0, fds) == 0) server = fds[0], worker = fds[1];
  }
  ~Channel() {
    ::close(server);
    ::close(worker);
  }
};

const std::string kMeta = R"({"http_status":200})";

// A worker is alive once it says so; anything else it sends first, or its end, is a failed start.
TEST(Frames, AStartIsItsHelloAndNothingElse) {
  const auto soon = [] { return Clock::now() + std::chrono::seconds(5); };
  {
    Channel c;
    ASSERT_EQ(send_hello(c.worker), FrameStatus::ok);
    EXPECT_EQ(read_hello(c.server, soon()), FrameStatus::ok);
  }
  {
    Channel c;
    ASSERT_EQ(write_frame(c.worker, "armplan-worker read"), FrameStatus::ok);
    EXPECT_EQ(read_hello(c.server, soon()), FrameStatus::error);
  }
  {
    Channel c;
    const unsigned char mebibyte[4] = {0, 0, 0x10, 0};  // the size of a 1 MiB frame, which is not read
    ASSERT_EQ(::send(c.worker, mebibyte, 4, 0), 4);
    EXPECT_EQ(read_hello(c.server, soon()), FrameStatus::error) << "a hello is short";
  }
  {
    Channel c;
    ::close(c.worker);
    c.worker = -1;
    EXPECT_EQ(read_hello(c.server, soon()), FrameStatus::closed);
  }
  {
    Channel c;
    EXPECT_EQ(read_hello(c.server, Clock::now() + std::chrono::milliseconds(50)), FrameStatus::timed_out);
  }
}

TEST(Frames, TheAnswerAfterANoticeIsRead) {
  Channel c;
  ASSERT_GE(c.server, 0);
  ASSERT_EQ(send_notice(c.worker), FrameStatus::ok);
  ASSERT_EQ(send_answer(c.worker, kMeta, "{\"plan\":1}"), FrameStatus::ok);
  std::string meta, body;
  ASSERT_EQ(read_answer(c.server, meta, body, Clock::now() + std::chrono::seconds(5)), FrameStatus::ok);
  EXPECT_EQ(meta, kMeta);
  EXPECT_EQ(body, "{\"plan\":1}");
  // Without a notice, as before.
  ASSERT_EQ(send_answer(c.worker, kMeta, "{}"), FrameStatus::ok);
  ASSERT_EQ(read_answer(c.server, meta, body, Clock::now() + std::chrono::seconds(5)), FrameStatus::ok);
  EXPECT_EQ(body, "{}");
}

// Soon after the notice (within the spin) or long after it (the server sleeps as before), the
// answer arrives. The notice names the sending thread's CPU (often the reader's own: no spin), a
// CPU that is surely not the reader's (it spins), or none.
TEST(Frames, AnAnswerSoonOrLongAfterItsNoticeIsRead) {
  for (const char* cpu : {"", "99999", "-1"})
    for (const auto delay : {std::chrono::microseconds(0), std::chrono::microseconds(50), 10 * kAnswerSpin}) {
      Channel c;
      std::thread worker([&] {
        if (*cpu) {
          write_frame(c.worker, cpu);
        } else {
          send_notice(c.worker);
        }
        std::this_thread::sleep_for(delay);
        send_answer(c.worker, kMeta, "late");
      });
      std::string meta, body;
      EXPECT_EQ(read_answer(c.server, meta, body, Clock::now() + std::chrono::seconds(5)), FrameStatus::ok)
          << cpu << " " << delay.count();
      EXPECT_EQ(meta, kMeta);
      EXPECT_EQ(body, "late");
      worker.join();
    }
}

// Only a CPU number is a notice: short metadata that is not JSON is the worker's answer (which the
// pool then finds malformed), not a notice that would make the body its metadata.
TEST(Frames, ShortMetadataIsNoNotice) {
  for (const char* meta_sent : {"oops", "", "12a", "1234567"}) {
    Channel c;
    ASSERT_EQ(send_answer(c.worker, meta_sent, "{}"), FrameStatus::ok);
    std::string meta, body;
    ASSERT_EQ(read_answer(c.server, meta, body, Clock::now() + std::chrono::seconds(5)), FrameStatus::ok) << meta_sent;
    EXPECT_EQ(meta, meta_sent);
    EXPECT_EQ(body, "{}");
  }
}

TEST(Frames, ANoticeAloneEndsAtTheDeadlineAndTwoAreAnError) {
  {
    Channel c;
    ASSERT_EQ(send_notice(c.worker), FrameStatus::ok);
    std::string meta, body;
    const Clock::time_point t0 = Clock::now();
    EXPECT_EQ(read_answer(c.server, meta, body, t0 + std::chrono::milliseconds(50)), FrameStatus::timed_out);
    EXPECT_LT(Clock::now() - t0, std::chrono::seconds(2));
  }
  {
    Channel c;
    ASSERT_EQ(send_notice(c.worker), FrameStatus::ok);
    ASSERT_EQ(send_notice(c.worker), FrameStatus::ok);
    ASSERT_EQ(send_answer(c.worker, kMeta, "{}"), FrameStatus::ok);
    std::string meta, body;
    EXPECT_EQ(read_answer(c.server, meta, body, Clock::now() + std::chrono::seconds(5)), FrameStatus::error);
  }
  {
    // A worker that ends after its notice.
    Channel c;
    ASSERT_EQ(send_notice(c.worker), FrameStatus::ok);
    ::shutdown(c.worker, SHUT_WR);
    std::string meta, body;
    EXPECT_EQ(read_answer(c.server, meta, body, Clock::now() + std::chrono::seconds(5)), FrameStatus::closed);
  }
}

}  // namespace
}  // namespace armplan::server
