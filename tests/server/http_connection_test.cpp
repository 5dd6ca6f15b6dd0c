// The connection layer (server/src/http_connection.hpp): head parsing and chunked decoding as pure
// functions, then the server in-process on an ephemeral port against clients that misbehave
// (issue #13: slow clients, header floods, pipelining, truncated and refused bodies, drains).
#include <gtest/gtest.h>
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "armplan/server/http_server.hpp"
#include "common/process_memory.hpp"
#include "http_connection.hpp"

namespace armplan::server {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// ---------------------------------------------------------------------------------- head parsing

HeadParse parse(const std::string& text, RequestHead& head, ConnectionLimits limits = {}) {
  std::string message;
  return parse_request_head(text, limits, head, message);
}

TEST(RequestHeadParse, AcceptsHttp11AndReadsItsFraming) {
  RequestHead h;
  ASSERT_EQ(parse("POST /v1/plan?x=1 HTTP/1.1\r\nHost: a\r\ncontent-length: 0042\r\n", h), HeadParse::complete);
  EXPECT_EQ(h.method, "POST");
  EXPECT_EQ(h.path, "/v1/plan");
  EXPECT_EQ(h.target, "/v1/plan?x=1");
  EXPECT_EQ(h.content_length, 42u);
  EXPECT_FALSE(h.chunked);
  EXPECT_TRUE(h.keep_alive);
  EXPECT_EQ(h.header("CONTENT-LENGTH"), "0042");

  RequestHead c;
  ASSERT_EQ(parse("POST / HTTP/1.1\r\nTransfer-Encoding: Chunked\r\nConnection: close\r\nExpect: 100-Continue\r\n", c),
            HeadParse::complete);
  EXPECT_TRUE(c.chunked);
  EXPECT_FALSE(c.keep_alive);
  EXPECT_TRUE(c.expect_continue);

  RequestHead old;
  ASSERT_EQ(parse("GET / HTTP/1.0\r\n", old), HeadParse::complete);
  EXPECT_FALSE(old.keep_alive) << "HTTP/1.0 closes unless it asks for keep-alive";
}

TEST(RequestHeadParse, RefusesWhatBreaksHttp11) {
  struct Case {
    const char* text;
    HeadParse want;
  };
  const Case cases[] = {
      {"GET / HTTP/9.9\r\n", HeadParse::version_unsupported},
      {"GET / HTTP/2.0\r\n", HeadParse::version_unsupported},
      {"GET / HTTP/1.x\r\n", HeadParse::malformed},
      {"GET /\r\n", HeadParse::malformed},
      {"GET  / HTTP/1.1\r\n", HeadParse::malformed},
      {"G(T / HTTP/1.1\r\n", HeadParse::malformed},
      {"GET / HTTP/1.1\r\nNo-Colon\r\n", HeadParse::malformed},
      {"GET / HTTP/1.1\r\nA : b\r\n", HeadParse::malformed},
      {"GET / HTTP/1.1\r\nA: b\r\n folded\r\n", HeadParse::malformed},
      {"POST / HTTP/1.1\r\nContent-Length: -1\r\n", HeadParse::malformed},
      {"POST / HTTP/1.1\r\nContent-Length: 1e3\r\n", HeadParse::malformed},
      {"POST / HTTP/1.1\r\nContent-Length: 5\r\nContent-Length: 6\r\n", HeadParse::malformed},
      {"POST / HTTP/1.1\r\nContent-Length: 5\r\nTransfer-Encoding: chunked\r\n", HeadParse::malformed},
      {"POST / HTTP/1.1\r\nTransfer-Encoding: chunked, gzip\r\n", HeadParse::malformed},
      {"POST / HTTP/1.1\r\nTransfer-Encoding: chunked\r\nTransfer-Encoding: chunked\r\n", HeadParse::malformed},
      {"POST / HTTP/1.1\r\nTransfer-Encoding: gzip, chunked\r\n", HeadParse::coding_unsupported},
      {"POST / HTTP/1.1\r\nContent-Length: 2000000\r\n", HeadParse::body_too_large},
      {"POST / HTTP/1.1\r\nContent-Length: 99999999999999999999999\r\n", HeadParse::body_too_large},
      {"GET / HTTP/1.1\r\nExpect: 200-ok\r\n", HeadParse::malformed},
  };
  for (const Case& c : cases) {
    RequestHead h;
    EXPECT_EQ(parse(c.text, h), c.want) << c.text;
  }
  std::string many = "GET / HTTP/1.1\r\n";
  for (int i = 0; i < 101; ++i) many += "X-" + std::to_string(i) + ": v\r\n";
  RequestHead h;
  EXPECT_EQ(parse(many, h), HeadParse::too_large);
  RequestHead l;
  EXPECT_EQ(parse("GET / HTTP/1.1\r\nX: " + std::string(9000, 'v') + "\r\n", l), HeadParse::too_large);
}

// ------------------------------------------------------------------------------- chunked decoder

TEST(ChunkedDecoder, DecodesAnyFeedingAndStopsAtTheEnd) {
  const std::string wire = "5;ext=1\r\nhello\r\n1A\r\nabcdefghijklmnopqrstuvwxyz\r\n0\r\nTrailer: x\r\n\r\nGET / HTTP/1.1";
  ChunkedDecoder whole(1000, 100);
  ASSERT_EQ(whole.feed(wire), ChunkedDecoder::State::done);
  EXPECT_EQ(whole.body(), "helloabcdefghijklmnopqrstuvwxyz");
  EXPECT_EQ(wire.substr(whole.consumed()), "GET / HTTP/1.1") << "the next request is left alone";
  ChunkedDecoder trickle(1000, 100);
  ChunkedDecoder::State state = ChunkedDecoder::State::need_more;
  for (size_t n = 1; n <= wire.size() && state == ChunkedDecoder::State::need_more; ++n)
    state = trickle.feed(std::string_view(wire).substr(0, n));
  EXPECT_EQ(state, ChunkedDecoder::State::done);
  EXPECT_EQ(trickle.body(), whole.body());
}

TEST(ChunkedDecoder, RefusesBadFramingAndBodiesOverTheLimitBeforeTheyArrive) {
  EXPECT_EQ(ChunkedDecoder(1000, 100).feed("zz\r\nhi\r\n0\r\n\r\n"), ChunkedDecoder::State::malformed);
  EXPECT_EQ(ChunkedDecoder(1000, 100).feed("2\r\nhiX\r\n0\r\n\r\n"), ChunkedDecoder::State::malformed);
  EXPECT_EQ(ChunkedDecoder(1000, 100).feed("\r\n"), ChunkedDecoder::State::malformed);
  EXPECT_EQ(ChunkedDecoder(1000, 10).feed(std::string(12, '1')), ChunkedDecoder::State::malformed);
  // A line over the limit is refused whether it arrives whole or in pieces (found by the fuzzer:
  // a long trailer line was accepted whole and refused split).
  const std::string long_trailer = "0\r\nT: " + std::string(50, 'v') + "\r\n\r\n";
  EXPECT_EQ(ChunkedDecoder(1000, 20).feed(long_trailer), ChunkedDecoder::State::malformed);
  EXPECT_EQ(ChunkedDecoder(1000, 20).feed("5;" + std::string(50, 'x') + "\r\nhello\r\n0\r\n\r\n"),
            ChunkedDecoder::State::malformed);
  // A line of exactly the limit, cut between its CR and LF, is not refused early.
  const std::string at_limit = "5;" + std::string(18, 'x') + "\r\nhello\r\n0\r\n\r\n";
  ChunkedDecoder cut(1000, 20);
  EXPECT_EQ(cut.feed(std::string_view(at_limit).substr(0, 21)), ChunkedDecoder::State::need_more);
  EXPECT_EQ(cut.feed(at_limit), ChunkedDecoder::State::done);
  // 200 MB announced: refused on the size line, nothing of it buffered.
  EXPECT_EQ(ChunkedDecoder(1000, 100).feed("C800000\r\n"), ChunkedDecoder::State::too_large);
  EXPECT_EQ(ChunkedDecoder(1000, 100).feed("FFFFFFFFFFFFFFFF\r\n"), ChunkedDecoder::State::too_large);
  ChunkedDecoder sum(10, 100);
  EXPECT_EQ(sum.feed("6\r\nabcdef\r\n6\r\n"), ChunkedDecoder::State::too_large) << "the sum counts";
}

// An independent review found both: endless trailers after the last chunk, and one-byte chunks
// with long extensions, were kept byte by byte while the decoded body stayed small (829 MiB of
// RSS for 300 MB sent). The body as sent counts toward the limit.
TEST(ChunkedDecoder, FramingCountsTowardTheLimit) {
  std::string trailers = "2\r\nhi\r\n0\r\n";
  for (int i = 0; i < 100; ++i) trailers += "T: " + std::string(40, 'v') + "\r\n";
  EXPECT_EQ(ChunkedDecoder(1000, 100).feed(trailers), ChunkedDecoder::State::too_large);
  std::string extensions;
  for (int i = 0; i < 100; ++i) extensions += "1;" + std::string(80, 'x') + "\r\na\r\n";
  ChunkedDecoder decoder(1000, 100);
  EXPECT_EQ(decoder.feed(extensions), ChunkedDecoder::State::too_large);
  EXPECT_NE(decoder.error().find("framing included"), std::string::npos) << decoder.error();
  // Framing within the limit is what it was.
  EXPECT_EQ(ChunkedDecoder(1000, 100).feed("3;a=b\r\nabc\r\n0\r\nT: v\r\n\r\n"), ChunkedDecoder::State::done);
}

TEST(RequestHeadParse, ARequestLineOverTheLineLimitIs431NotCppHttplibs414) {
  RequestHead head;
  std::string message;
  ConnectionLimits limits;
  const std::string text = "GET /healthz?" + std::string(limits.max_header_line_bytes, 'q') + " HTTP/1.1\r\nHost: t\r\n\r\n";
  EXPECT_EQ(parse_request_head(text, limits, head, message), HeadParse::too_large);
  EXPECT_NE(message.find("request line"), std::string::npos) << message;
}

// ------------------------------------------------------------------------------- the live server

ServerConfig config_for_tests() {
  ServerConfig c;
  c.host = "127.0.0.1";
  c.port = 0;
  c.workers = 1;
  c.queue = 4;
  c.worker_executable = ARMPLAN_WORKER_PATH;
  c.log_level = "off";
  c.head_timeout_ms = 600;
  c.body_timeout_ms = 600;
  c.drain_timeout_ms = 2000;
  return c;
}

struct Live {
  explicit Live(ServerConfig c = config_for_tests()) : server(std::move(c)) {
    std::string error;
    if (!server.start(error)) ADD_FAILURE() << error;
  }
  ~Live() { server.shutdown(); }
  PlanServer server;
};

int connect_to(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// A connection from a given loopback address (127.0.0.0/8 is all this host's): another client.
int connect_from(const char* source, int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in from{};
  from.sin_family = AF_INET;
  ::inet_pton(AF_INET, source, &from.sin_addr);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&from), sizeof from) != 0 ||
      ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void send_text(int fd, const std::string& text) {
  size_t sent = 0;
  while (sent < text.size()) {
    const ssize_t n = ::send(fd, text.data() + sent, text.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return;
    sent += static_cast<size_t>(n);
  }
}

// Everything the server sends until it closes the connection or `timeout_s` passes.
std::string read_all(int fd, double timeout_s) {
  std::string out;
  const Clock::time_point end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  for (;;) {
    const int left = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count());
    if (left <= 0) return out;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, left) <= 0) return out;
    char buf[65536];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return out;
    out.append(buf, static_cast<size_t>(n));
  }
}

// Status codes of the responses in `text`, in order.
std::vector<int> statuses(const std::string& text) {
  std::vector<int> out;
  for (size_t at = text.find("HTTP/1.1 "); at != std::string::npos; at = text.find("HTTP/1.1 ", at + 1))
    out.push_back(std::stoi(text.substr(at + 9, 3)));
  return out;
}

std::string get(const std::string& path) { return "GET " + path + " HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n"; }

using armplan::testing::resident_kib;

TEST(HttpConnections, ClientsThatTrickleBytesDelayNobodyElse) {
  // Served behind the slow clients, an answer would come when their head timeout cuts them off:
  // a long timeout, and a bound half of it, tell the two apart on a loaded machine too (a bound of
  // 0.5 s against 0.6 s failed under TSan with the other core busy).
  ServerConfig config = config_for_tests();
  config.head_timeout_ms = 3000;
  const double bound_s = config.head_timeout_ms / 2000.0;
  Live live(config);
  std::vector<int> slow;
  for (int i = 0; i < 80; ++i) {
    const int fd = connect_to(live.server.port());
    ASSERT_GE(fd, 0);
    send_text(fd, "G");  // then nothing
    slow.push_back(fd);
  }
  for (const char* path : {"/healthz", "/readyz"}) {
    const Clock::time_point t0 = Clock::now();
    const int fd = connect_to(live.server.port());
    send_text(fd, get(path));
    const std::string answer = read_all(fd, 5);
    ::close(fd);
    EXPECT_EQ(statuses(answer), std::vector<int>{200}) << path;
    EXPECT_LT(seconds_since(t0), bound_s) << path << " waited behind the slow clients";
  }
  // Each slow client is cut off at the head timeout with a 408.
  const std::string cut = read_all(slow[0], 5);
  EXPECT_EQ(statuses(cut), std::vector<int>{408});
  for (const int fd : slow) ::close(fd);
}

TEST(HttpConnections, AHeaderFloodIsRefusedWithoutGrowingMemory) {
  Live live;
  const long before = resident_kib();
  std::vector<std::thread> floods;
  std::vector<std::string> answers(4);
  for (int i = 0; i < 4; ++i) {
    floods.emplace_back([&, i] {
      const int fd = connect_to(live.server.port());
      send_text(fd, "GET /healthz HTTP/1.1\r\nHost: t\r\n");
      const std::string line = "X-Flood: " + std::string(100, 'a') + "\r\n";
      std::string block;
      for (int j = 0; j < 1000; ++j) block += line;  // 111 KB
      for (int j = 0; j < 500; ++j) send_text(fd, block);  // up to 55 MB, until the server closes
      answers[static_cast<size_t>(i)] = read_all(fd, 5);
      ::close(fd);
    });
  }
  for (std::thread& t : floods) t.join();
  for (const std::string& a : answers) EXPECT_EQ(statuses(a), std::vector<int>{431});
  EXPECT_LT(resident_kib() - before, 20 * 1024) << "KiB of resident memory added by 4 floods";
}

// Found by an independent review: 4 MiB of empty lines before a request line were read whole
// (200, not 431), rescanned at every read: 1.2-1.55 s of CPU per request, both cores with four.
TEST(HttpConnections, EmptyLinesBeforeARequestCountTowardItsHeadLimit) {
  Live live;
  const int fd = connect_to(live.server.port());
  std::string lines;
  for (int i = 0; i < 64 * 1024; ++i) lines += "\r\n";  // 128 KiB: four times the head limit
  send_text(fd, lines + get("/healthz"));
  const std::string answer = read_all(fd, 5);
  ::close(fd);
  EXPECT_EQ(statuses(answer), std::vector<int>{431});
  // A few empty lines before a request (RFC 9112 2.2) are still ignored.
  const int ok = connect_to(live.server.port());
  send_text(ok, "\r\n\r\n" + get("/healthz"));
  EXPECT_EQ(statuses(read_all(ok, 5)), std::vector<int>{200});
  ::close(ok);
}

// Found by an independent review: cpp-httplib cut any answer to a Range header's range (a plan
// of 21 bytes, a 416 after the plan was made, an error body cut in two, multipart/byteranges).
// Every answer is whole; the range is ignored (RFC 9110 14.2).
TEST(HttpConnections, ARangeHeaderNeverCutsAnAnswer) {
  Live live;
  const std::string body = R"({"method": "direct", "start": [0, 0, 0], "target": [0.5, 0.2, 0.6], "direct": {"terminal_time": 1.0}})";
  for (const std::string range : {"bytes=0-20", "bytes=999999-", "bytes=0-1,5-9"}) {
    const int fd = connect_to(live.server.port());
    send_text(fd, "POST /v1/plan HTTP/1.1\r\nHost: t\r\nConnection: close\r\nContent-Type: application/json\r\nRange: " +
                      range + "\r\nContent-Length: " + std::to_string(body.size()) + "\r\n\r\n" + body);
    const std::string answer = read_all(fd, 30);
    ::close(fd);
    ASSERT_EQ(statuses(answer), std::vector<int>{200}) << range << ": " << answer.substr(0, 300);
    const nlohmann::json plan = nlohmann::json::parse(answer.substr(answer.find("\r\n\r\n") + 4), nullptr, false);
    ASSERT_FALSE(plan.is_discarded()) << range << ": the body is not JSON";
    EXPECT_EQ(plan.value("status", ""), "optimal") << range;
    const int refused = connect_to(live.server.port());
    send_text(refused, "POST /v1/plan HTTP/1.1\r\nHost: t\r\nConnection: close\r\nContent-Type: application/json\r\nRange: " +
                           range + "\r\nIf-Range: x\r\nContent-Length: 2\r\n\r\n{}");
    const std::string error = read_all(refused, 5);
    ::close(refused);
    ASSERT_EQ(statuses(error), std::vector<int>{400}) << range;
    EXPECT_FALSE(nlohmann::json::parse(error.substr(error.find("\r\n\r\n") + 4), nullptr, false).is_discarded()) << error;
  }
}

// Found by an independent review: HTTP/1.0 with "Connection: keep-alive" in lower case was kept
// open here but closed by cpp-httplib (which compares "Keep-Alive" case-sensitively), and the
// next pipelined request was never answered.
TEST(HttpConnections, AnHttp10KeepAliveInAnyCaseKeepsTheConnection) {
  Live live;
  for (const char* option : {"keep-alive", "Keep-Alive", "KEEP-ALIVE"}) {
    const int fd = connect_to(live.server.port());
    const std::string request = std::string("GET /healthz HTTP/1.0\r\nConnection: ") + option + "\r\n\r\n";
    send_text(fd, request + request + "GET /healthz HTTP/1.0\r\n\r\n");
    const std::string answer = read_all(fd, 5);
    ::close(fd);
    int answered = 0;
    for (size_t at = answer.find("HTTP/1."); at != std::string::npos; at = answer.find("HTTP/1.", at + 1)) ++answered;
    EXPECT_EQ(answered, 3) << option << ": " << answer;
  }
}

// One whole response from fd (its head and Content-Length bytes of body), "" if none came within
// timeout_s.
std::string read_one_response(int fd, double timeout_s) {
  std::string out;
  const Clock::time_point end = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  for (;;) {
    const size_t head_end = out.find("\r\n\r\n");
    if (head_end != std::string::npos) {
      const size_t at = out.find("Content-Length: ");
      const size_t length = at == std::string::npos || at > head_end ? 0 : std::stoul(out.substr(at + 16));
      if (out.size() >= head_end + 4 + length) return out;
    }
    const int left = static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now()).count());
    pollfd p{fd, POLLIN, 0};
    if (left <= 0 || ::poll(&p, 1, left) <= 0) return "";
    char buf[65536];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return "";
    out.append(buf, static_cast<size_t>(n));
  }
}

// cpp-httplib 0.11 (as Debian builds it) closes a keep-alive connection after 5 requests; a client
// that keeps one connection (the load generator, nginx's upstream keepalive) would reconnect every
// fifth request. armplan's connection layer keeps it open for as many as the client sends.
TEST(HttpConnections, AKeepAliveConnectionServesMoreThanCppHttplibsFiveRequests) {
  Live live;
  const int fd = connect_to(live.server.port());
  ASSERT_GE(fd, 0);
  for (int i = 0; i < 12; ++i) {
    send_text(fd, "GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n");
    const std::string answer = read_one_response(fd, 5);
    ASSERT_EQ(statuses(answer), std::vector<int>{200}) << "request " << i + 1 << ": " << answer;
    EXPECT_EQ(answer.find("Connection: close"), std::string::npos) << "request " << i + 1 << ": " << answer;
  }
  ::close(fd);
}

// The status of GET /healthz on a new connection from `source` (0: no answer).
int health_from(const char* source, int port) {
  const int fd = connect_from(source, port);
  if (fd < 0) return 0;
  send_text(fd, get("/healthz"));
  const std::vector<int> got = statuses(read_all(fd, 5));
  ::close(fd);
  return got.empty() ? 0 : got.front();
}

// Issue #13 (1) at a larger scale, from an independent audit: 1025 connections held open by one
// client made every other client's (the liveness probe's) get 429. One client may hold at most
// half the connections; the others still get theirs.
TEST(HttpConnections, OneClientHoldingConnectionsOpenCannotTakeEveryConnection) {
  const int per_client = ConnectionLimits{}.max_connections_per_client;
  ASSERT_LT(per_client, ConnectionLimits{}.max_connections);
  // This process holds both ends of every connection: raise its descriptor limit where it can.
  rlimit files{};
  ASSERT_EQ(::getrlimit(RLIMIT_NOFILE, &files), 0);
  const rlim_t wanted = 2 * static_cast<rlim_t>(per_client) + 256;
  if (files.rlim_cur < wanted && files.rlim_max >= wanted) {
    files.rlim_cur = wanted;
    ASSERT_EQ(::setrlimit(RLIMIT_NOFILE, &files), 0);
  }
  if (files.rlim_cur < wanted) GTEST_SKIP() << "needs " << wanted << " file descriptors; the hard limit is " << files.rlim_max;
  ServerConfig c = config_for_tests();
  c.head_timeout_ms = 60000;  // the held connections send nothing while the test runs
  Live live(c);
  const int port = live.server.port();
  struct Held {
    std::vector<int> fds;
    ~Held() {
      for (const int fd : fds) ::close(fd);
    }
  } held;
  for (int i = 0; i < per_client; ++i) {
    held.fds.push_back(connect_from("127.0.0.1", port));
    ASSERT_GE(held.fds.back(), 0) << "connection " << i;
  }
  // Once the server counts them all (each against its client first), the client's next is refused.
  const Clock::time_point until = Clock::now() + std::chrono::seconds(60);
  while (live.server.open_connections() < per_client && Clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_EQ(live.server.open_connections(), per_client);
  EXPECT_EQ(health_from("127.0.0.1", port), 429) << "the client's connection beyond its share";
  EXPECT_EQ(health_from("127.0.0.2", port), 200) << "another client is served";
  for (const int fd : held.fds) ::close(fd);
  held.fds.clear();
  int again = 0;
  const Clock::time_point later = Clock::now() + std::chrono::seconds(30);
  while ((again = health_from("127.0.0.1", port)) != 200 && Clock::now() < later)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_EQ(again, 200) << "its connections closed, the client is served again";
}

TEST(HttpConnections, PipelinedRequestsAreAllAnsweredInOrder) {
  Live live;
  const int fd = connect_to(live.server.port());
  send_text(fd, "GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n"
                "POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\nContent-Length: 2\r\n\r\n{}"
                "GET /nope HTTP/1.1\r\nHost: t\r\n\r\n" + get("/readyz"));
  EXPECT_EQ(statuses(read_all(fd, 5)), (std::vector<int>{200, 400, 404, 200}));
  ::close(fd);
}

TEST(HttpConnections, ATruncatedBodyIsAnswered408AndNeverPlanned) {
  Live live;
  for (const std::string& partial :
       {std::string("Content-Length: 5000\r\n\r\n{\"method\": \"direct\", \"start\": [0, 0, 0]"),
        std::string("Transfer-Encoding: chunked\r\n\r\n10\r\n{\"method\": \"dire")}) {
    const Clock::time_point t0 = Clock::now();
    const int fd = connect_to(live.server.port());
    send_text(fd, "POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Type: application/json\r\n" + partial);
    const std::string answer = read_all(fd, 5);
    ::close(fd);
    EXPECT_EQ(statuses(answer), std::vector<int>{408}) << partial;
    EXPECT_NE(answer.find("request_timeout"), std::string::npos);
    EXPECT_NEAR(seconds_since(t0), 0.6, 0.4) << "the body timeout is 600 ms";
  }
  EXPECT_EQ(live.server.pool().busy(), 0);
}

TEST(HttpConnections, ARefusedBodyIsNeverReadAsRequests) {
  Live live;
  const std::string hidden = "GET /v1/presets HTTP/1.1\r\nHost: t\r\n\r\n";
  std::string hiding;
  for (int i = 0; i < 100; ++i) hiding += hidden;
  // Over the limit by its chunks, by its Content-Length, and sent to a route that takes no body.
  for (const std::string& request :
       {"POST /v1/plan HTTP/1.1\r\nHost: t\r\nTransfer-Encoding: chunked\r\n\r\n200000\r\n" + hiding,
        "POST /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Length: 5000000\r\n\r\n" + hiding,
        "POST /healthz HTTP/1.1\r\nHost: t\r\nTransfer-Encoding: chunked\r\n\r\nC800000\r\n" + hiding,
        "PUT /v1/plan HTTP/1.1\r\nHost: t\r\nContent-Length: 3800\r\n\r\n" + hiding}) {
    const int fd = connect_to(live.server.port());
    send_text(fd, request);
    const std::vector<int> got = statuses(read_all(fd, 5));
    ::close(fd);
    ASSERT_EQ(got.size(), 1u) << request.substr(0, 60);
    EXPECT_TRUE(got[0] == 413 || got[0] == 405) << got[0];
  }
}

TEST(HttpConnections, EveryMethodOnAKnownPathThatItDoesNotServeIs405WithAllow) {
  Live live;
  for (const char* method : {"PUT", "PATCH", "TRACE", "DELETE", "FROB", "HEAD"}) {
    const int fd = connect_to(live.server.port());
    send_text(fd, std::string(method) + " /v1/plan HTTP/1.1\r\nHost: t\r\nConnection: close\r\n\r\n");
    const std::string answer = read_all(fd, 5);
    ::close(fd);
    EXPECT_EQ(statuses(answer), std::vector<int>{405}) << method;
    EXPECT_NE(answer.find("Allow: POST"), std::string::npos) << method;
    if (std::string(method) != "HEAD") {
      EXPECT_NE(answer.find(std::string(method) + " is not allowed"), std::string::npos) << answer;
    }
  }
}

TEST(HttpConnections, ADrainIsNotHeldBySlowClients) {
  ServerConfig c = config_for_tests();
  c.head_timeout_ms = 60000;  // the slow clients would hold for a minute
  Live live(c);
  std::vector<int> slow;
  for (int i = 0; i < 3; ++i) {
    slow.push_back(connect_to(live.server.port()));
    send_text(slow.back(), "GET /healthz HTTP/1.1\r\n");
  }
  const int idle = connect_to(live.server.port());  // a keep-alive client between requests
  send_text(idle, "GET /healthz HTTP/1.1\r\nHost: t\r\n\r\n");
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const Clock::time_point t0 = Clock::now();
  EXPECT_TRUE(live.server.shutdown());
  EXPECT_LT(seconds_since(t0), 1.5) << "drain timeout 2 s; nothing was in flight";
  for (const int fd : slow) ::close(fd);
  ::close(idle);
}

}  // namespace
}  // namespace armplan::server
