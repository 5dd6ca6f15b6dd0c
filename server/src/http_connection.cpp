#include "http_connection.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <thread>

namespace armplan::server {
namespace {

using Clock = std::chrono::steady_clock;

// Set by the server's post-routing handler when the response it is about to write closes the
// connection (e.g. a 413 from the handler): the connection loop must not read on.
thread_local bool close_requested = false;

char lower(char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); }

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (lower(a[i]) != lower(b[i])) return false;
  return true;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// RFC 9110 tchar.
bool is_token_char(char c) {
  if (std::isalnum(static_cast<unsigned char>(c))) return true;
  return std::strchr("!#$%&'*+-.^_`|~", c) != nullptr && c != '\0';
}

bool is_token(std::string_view s) { return !s.empty() && std::all_of(s.begin(), s.end(), is_token_char); }

// Comma-separated list elements, trimmed and lower-cased, empty ones dropped.
std::vector<std::string> list_elements(std::string_view value) {
  std::vector<std::string> out;
  while (!value.empty()) {
    const std::size_t comma = value.find(',');
    const std::string_view item = trim(value.substr(0, comma));
    if (!item.empty()) {
      std::string s(item);
      for (char& c : s) c = lower(c);
      out.push_back(std::move(s));
    }
    if (comma == std::string_view::npos) break;
    value.remove_prefix(comma + 1);
  }
  return out;
}

const char* reason_phrase(int status) {
  switch (status) {
    case 100: return "Continue";
    case 200: return "OK";
    case 400: return "Bad Request";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 408: return "Request Timeout";
    case 413: return "Payload Too Large";
    case 415: return "Unsupported Media Type";
    case 429: return "Too Many Requests";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 501: return "Not Implemented";
    case 503: return "Service Unavailable";
    case 505: return "HTTP Version Not Supported";
    default: return "Error";
  }
}

int millis_until(Clock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return static_cast<int>(std::clamp<long long>(left, 0, 1 << 30));
}

enum class Wait { data, timeout, closed, stopped };

// Blocks until the socket has bytes (appended to `buffer`), the deadline passes, the peer closes,
// or the server stops.
Wait receive(int fd, std::string& buffer, Clock::time_point deadline, int stop_fd) {
  for (;;) {
    pollfd fds[2] = {{fd, POLLIN, 0}, {stop_fd, POLLIN, 0}};
    const int ready = ::poll(fds, 2, millis_until(deadline));
    if (ready < 0) {
      if (errno == EINTR) continue;
      return Wait::closed;
    }
    if (fds[1].revents != 0) return Wait::stopped;
    if (ready == 0) return Wait::timeout;
    char chunk[16384];
    const ssize_t n = ::recv(fd, chunk, sizeof chunk, MSG_DONTWAIT);
    if (n > 0) {
      buffer.append(chunk, static_cast<std::size_t>(n));
      return Wait::data;
    }
    if (n == 0) return Wait::closed;
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return Wait::closed;
  }
}

bool send_all(int fd, const char* data, std::size_t size, Clock::time_point deadline, int stop_fd) {
  while (size > 0) {
    const ssize_t n = ::send(fd, data, size, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n > 0) {
      data += n;
      size -= static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) return false;
    pollfd fds[2] = {{fd, POLLOUT, 0}, {stop_fd, POLLIN, 0}};
    const int ready = ::poll(fds, 2, millis_until(deadline));
    if (ready <= 0 && !(ready < 0 && errno == EINTR)) return false;
    if (fds[1].revents != 0) return false;
  }
  return true;
}

// One request for cpp-httplib: reads come from the canonical request, writes go to the socket.
// cpp-httplib writes a response's head and its body separately; they are gathered (up to
// kGatherBytes) and sent in one send() by flush(), so that the client wakes once for the whole
// answer and the server makes one system call instead of two.
class RequestStream final : public httplib::Stream {
 public:
  RequestStream(int fd, std::string request, Clock::time_point write_deadline, int stop_fd)
      : fd_(fd), request_(std::move(request)), write_deadline_(write_deadline), stop_fd_(stop_fd) {}
  bool is_readable() const override { return position_ < request_.size(); }
  bool is_writable() const override {
    pollfd p{fd_, POLLOUT, 0};
    return ::poll(&p, 1, millis_until(write_deadline_)) > 0 && (p.revents & POLLOUT) != 0;
  }
  ssize_t read(char* ptr, std::size_t size) override {
    const std::size_t n = std::min(size, request_.size() - position_);
    std::memcpy(ptr, request_.data() + position_, n);
    position_ += n;
    return static_cast<ssize_t>(n);
  }
  ssize_t write(const char* ptr, std::size_t size) override {
    if (pending_.size() + size <= kGatherBytes) {
      pending_.append(ptr, size);
      return static_cast<ssize_t>(size);
    }
    if (!flush()) return -1;
    return send_all(fd_, ptr, size, write_deadline_, stop_fd_) ? static_cast<ssize_t>(size) : -1;
  }
  // Sends what write() gathered; false if the connection failed (or the write deadline passed).
  bool flush() {
    const bool sent = send_all(fd_, pending_.data(), pending_.size(), write_deadline_, stop_fd_);
    pending_.clear();
    return sent;
  }
  void get_remote_ip_and_port(std::string& ip, int& port) const override { address(false, ip, port); }
  void get_local_ip_and_port(std::string& ip, int& port) const override { address(true, ip, port); }
  socket_t socket() const override { return fd_; }

 private:
  void address(bool local, std::string& ip, int& port) const {
    sockaddr_storage addr{};
    socklen_t len = sizeof addr;
    const int rc = local ? ::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len)
                         : ::getpeername(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
    if (rc != 0) return;
    char text[INET6_ADDRSTRLEN] = {};
    if (addr.ss_family == AF_INET) {
      const auto* a = reinterpret_cast<const sockaddr_in*>(&addr);
      ::inet_ntop(AF_INET, &a->sin_addr, text, sizeof text);
      port = ntohs(a->sin_port);
    } else if (addr.ss_family == AF_INET6) {
      const auto* a = reinterpret_cast<const sockaddr_in6*>(&addr);
      ::inet_ntop(AF_INET6, &a->sin6_addr, text, sizeof text);
      port = ntohs(a->sin6_port);
    }
    ip = text;
  }

  static constexpr std::size_t kGatherBytes = 64 * 1024;
  int fd_;
  std::string request_;
  std::string pending_;
  std::size_t position_ = 0;
  Clock::time_point write_deadline_;
  int stop_fd_;
};

std::string serialize(const EarlyAnswer& answer, bool close, bool head_only) {
  std::string out = "HTTP/1.1 " + std::to_string(answer.status) + " " + reason_phrase(answer.status) + "\r\n";
  out += "Content-Type: " + answer.content_type + "\r\n";
  out += "Content-Length: " + std::to_string(answer.body.size()) + "\r\n";
  for (const auto& [name, value] : answer.headers) out += name + ": " + value + "\r\n";
  out += close ? "Connection: close\r\n" : "Connection: keep-alive\r\n";
  out += "\r\n";
  if (!head_only) out += answer.body;
  return out;
}

// Where the head's blank line ends (one past it), or npos; leading empty lines (RFC 9112 2.2)
// are counted in `skip`. `scanned`: how much of the buffer an earlier call searched (kept between
// the calls of one head), so that a head arriving a byte at a time is searched once, not once
// per byte.
std::size_t head_end(const std::string& buffer, std::size_t& skip, std::size_t& scanned) {
  skip = 0;
  while (buffer.compare(skip, 2, "\r\n") == 0) skip += 2;
  const std::size_t from = std::max(skip, scanned < 3 ? 0 : scanned - 3);
  scanned = buffer.size();
  const std::size_t blank = buffer.find("\r\n\r\n", from);
  return blank == std::string::npos ? blank : blank + 4;
}

}  // namespace

std::string RequestHead::header(std::string_view name) const {
  for (const auto& [n, v] : headers)
    if (iequals(n, name)) return v;
  return {};
}

HeadParse parse_request_head(std::string_view text, const ConnectionLimits& limits, RequestHead& head,
                             std::string& message) {
  std::vector<std::string_view> lines;
  while (!text.empty()) {
    const std::size_t eol = text.find("\r\n");
    lines.push_back(text.substr(0, eol));
    if (eol == std::string_view::npos) break;
    text.remove_prefix(eol + 2);
  }
  while (!lines.empty() && lines.back().empty()) lines.pop_back();
  if (lines.empty()) {
    message = "no request line";
    return HeadParse::malformed;
  }
  // Request line: method SP request-target SP HTTP-version. The same limit as a header line's
  // (431): cpp-httplib would answer a longer one 414, which the contract does not have.
  const std::string_view line = lines[0];
  if (line.size() > limits.max_header_line_bytes) {
    message = "the request line is longer than " + std::to_string(limits.max_header_line_bytes) + " bytes";
    return HeadParse::too_large;
  }
  const std::size_t sp1 = line.find(' ');
  const std::size_t sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
  if (sp2 == std::string_view::npos || line.find(' ', sp2 + 1) != std::string_view::npos) {
    message = "the request line is not 'METHOD target HTTP/1.1'";
    return HeadParse::malformed;
  }
  head.method = std::string(line.substr(0, sp1));
  head.target = std::string(line.substr(sp1 + 1, sp2 - sp1 - 1));
  head.version = std::string(line.substr(sp2 + 1));
  head.path = head.target.substr(0, head.target.find('?'));
  const bool target_ok =
      !head.target.empty() &&
      std::none_of(head.target.begin(), head.target.end(), [](char c) { return c <= 0x20 || c == 0x7f; });
  if (!is_token(head.method) || !target_ok) {
    message = "the request line has a malformed method or target";
    return HeadParse::malformed;
  }
  const std::string& v = head.version;
  if (v != "HTTP/1.1" && v != "HTTP/1.0") {
    const bool well_formed = v.size() == 8 && v.compare(0, 5, "HTTP/") == 0 && std::isdigit(static_cast<unsigned char>(v[5])) &&
                             v[6] == '.' && std::isdigit(static_cast<unsigned char>(v[7]));
    message = well_formed ? v + " is not supported (HTTP/1.1 and HTTP/1.0 are)" : "malformed HTTP version \"" + v + "\"";
    return well_formed ? HeadParse::version_unsupported : HeadParse::malformed;
  }
  if (static_cast<int>(lines.size()) - 1 > limits.max_headers) {
    message = "more than " + std::to_string(limits.max_headers) + " header fields";
    return HeadParse::too_large;
  }
  head.keep_alive = v == "HTTP/1.1";
  std::optional<unsigned long long> length;
  bool length_too_large = false;
  std::vector<std::string> codings;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    const std::string_view h = lines[i];
    if (h.size() > limits.max_header_line_bytes) {
      message = "a header line is longer than " + std::to_string(limits.max_header_line_bytes) + " bytes";
      return HeadParse::too_large;
    }
    if (h.empty() || h.front() == ' ' || h.front() == '\t') {
      message = "line folding (obs-fold) is not accepted";
      return HeadParse::malformed;
    }
    const std::size_t colon = h.find(':');
    const std::string_view name = h.substr(0, colon);
    if (colon == std::string_view::npos || !is_token(name)) {
      message = "a header line is not 'name: value'";
      return HeadParse::malformed;
    }
    const std::string_view value = trim(h.substr(colon + 1));
    if (std::any_of(value.begin(), value.end(),
                    [](char c) { return (static_cast<unsigned char>(c) < 0x20 && c != '\t') || c == 0x7f; })) {
      message = "a header value has a control character";
      return HeadParse::malformed;
    }
    head.headers.emplace_back(std::string(name), std::string(value));
    if (iequals(name, "Content-Length")) {
      if (value.empty() || !std::all_of(value.begin(), value.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        message = "Content-Length must be a non-negative decimal integer";
        return HeadParse::malformed;
      }
      const std::string_view digits = value.substr(std::min(value.find_first_not_of('0'), value.size() - 1));
      unsigned long long n = 0;
      if (digits.size() > 18) {
        length_too_large = true;
        n = ~0ULL;
      } else {
        for (char c : digits) n = n * 10 + static_cast<unsigned>(c - '0');
      }
      if (length && *length != n) {
        message = "Content-Length is given twice with different values";
        return HeadParse::malformed;
      }
      length = n;
    } else if (iequals(name, "Transfer-Encoding")) {
      for (std::string& c : list_elements(value)) codings.push_back(std::move(c));
    } else if (iequals(name, "Connection")) {
      for (const std::string& option : list_elements(value)) {
        if (option == "close") head.keep_alive = false;
        if (option == "keep-alive") head.keep_alive = true;
      }
    } else if (iequals(name, "Expect")) {
      if (!iequals(value, "100-continue")) {
        message = "Expect: only 100-continue is understood";
        return HeadParse::malformed;
      }
      head.expect_continue = true;
    }
  }
  if (!codings.empty()) {
    if (length) {
      message = "Transfer-Encoding and Content-Length together";
      return HeadParse::malformed;
    }
    if (codings.back() != "chunked" || std::count(codings.begin(), codings.end(), "chunked") > 1) {
      message = "chunked must be the final transfer coding, once";
      return HeadParse::malformed;
    }
    if (codings.size() > 1) {
      message = "transfer coding \"" + codings.front() + "\" is not supported (only chunked is)";
      return HeadParse::coding_unsupported;
    }
    head.chunked = true;
  }
  if (length_too_large || (length && *length > limits.max_body_bytes)) {
    head.content_length = length_too_large ? ~static_cast<std::size_t>(0) : static_cast<std::size_t>(*length);
    message = "the body has " + (length_too_large ? std::string("more than 10^18") : std::to_string(*length)) +
              " bytes; the limit is " + std::to_string(limits.max_body_bytes);
    return HeadParse::body_too_large;
  }
  head.content_length = length ? static_cast<std::size_t>(*length) : 0;
  return HeadParse::complete;
}

ChunkedDecoder::State ChunkedDecoder::feed(std::string_view data) {
  for (;;) {
    if (pos_ > max_body_) {
      error_ = "the chunked body, its framing included, is larger than " + std::to_string(max_body_) + " bytes";
      return State::too_large;
    }
    const std::size_t eol = data.find("\r\n", pos_);
    if (eol == std::string_view::npos) {
      // A line of max_line_ bytes may be followed by its '\r' before the '\n' arrives.
      if (data.size() - pos_ > max_line_ + 1) {
        error_ = in_trailers_ ? "a trailer line is too long" : "a chunk-size line is too long";
        return State::malformed;
      }
      return State::need_more;
    }
    // The same limit whether the line arrived whole or in pieces.
    if (eol - pos_ > max_line_) {
      error_ = in_trailers_ ? "a trailer line is too long" : "a chunk-size line is too long";
      return State::malformed;
    }
    const std::string_view line = data.substr(pos_, eol - pos_);
    if (in_trailers_) {
      pos_ = eol + 2;
      if (line.empty()) return State::done;
      continue;
    }
    std::string_view size_text = line.substr(0, line.find(';'));
    while (!size_text.empty() && (size_text.back() == ' ' || size_text.back() == '\t')) size_text.remove_suffix(1);
    if (size_text.empty() || size_text.size() > 16 ||
        !std::all_of(size_text.begin(), size_text.end(), [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); })) {
      error_ = "a chunk size is not a hexadecimal number";
      return State::malformed;
    }
    unsigned long long size = 0;
    for (char c : size_text) {
      if (size > (~0ULL >> 4)) {
        error_ = "a chunk is larger than the body limit";
        return State::too_large;
      }
      size = size * 16 + static_cast<unsigned>(std::isdigit(static_cast<unsigned char>(c)) ? c - '0' : lower(c) - 'a' + 10);
    }
    if (size > max_body_ - body_.size()) {
      error_ = "the body is larger than " + std::to_string(max_body_) + " bytes";
      return State::too_large;
    }
    if (size == 0) {
      pos_ = eol + 2;
      in_trailers_ = true;
      continue;
    }
    const std::size_t data_begin = eol + 2;
    if (data.size() < data_begin + size + 2) return State::need_more;
    if (data.compare(data_begin + size, 2, "\r\n") != 0) {
      error_ = "a chunk's data does not end with CRLF";
      return State::malformed;
    }
    body_.append(data.substr(data_begin, size));
    pos_ = data_begin + size + 2;
  }
}

HardenedServer::HardenedServer() { stop_fd_ = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK); }

HardenedServer::~HardenedServer() {
  if (stop_fd_ >= 0) ::close(stop_fd_);
}

void HardenedServer::set_connection_handling(ConnectionLimits limits, HeadScreen screen, RefusalAnswer refusal) {
  limits_ = limits;
  screen_ = std::move(screen);
  refusal_ = std::move(refusal);
  // What cpp-httplib writes in its Keep-Alive header.
  keep_alive_max_count_ = static_cast<std::size_t>(limits.max_requests_per_connection);
  keep_alive_timeout_sec_ = static_cast<time_t>(limits.idle_timeout.count() / 1000);
}

namespace {
thread_local int serving_fd = -1;  // the connection this thread serves, while in process_request
thread_local const std::string* serving_client = nullptr;  // its client_of_socket, while it is served
}  // namespace

int HardenedServer::current_client_fd() { return serving_fd; }

const std::string& HardenedServer::current_client() {
  static const std::string unknown;
  return serving_client ? *serving_client : unknown;
}

void HardenedServer::begin_closing() { closing_ = true; }

void HardenedServer::stop_connections() {
  begin_closing();
  const uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(stop_fd_, &one, sizeof one);
}

void HardenedServer::request_close_after_response() { close_requested = true; }

std::string client_of_socket(int fd) {
  sockaddr_storage a{};
  socklen_t length = sizeof a;
  if (fd < 0 || ::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &length) != 0) return {};
  char text[INET6_ADDRSTRLEN] = {};
  if (a.ss_family == AF_INET) {
    ::inet_ntop(AF_INET, &reinterpret_cast<const sockaddr_in*>(&a)->sin_addr, text, sizeof text);
    return text;
  }
  if (a.ss_family != AF_INET6) return {};
  in6_addr v6 = reinterpret_cast<const sockaddr_in6*>(&a)->sin6_addr;
  if (IN6_IS_ADDR_V4MAPPED(&v6)) {
    ::inet_ntop(AF_INET, &v6.s6_addr[12], text, sizeof text);
    return text;
  }
  std::fill(v6.s6_addr + 8, v6.s6_addr + 16, 0);
  ::inet_ntop(AF_INET6, &v6, text, sizeof text);
  return std::string(text) + "/64";
}

bool HardenedServer::process_and_close_socket(socket_t sock) {
  const std::string client = client_of_socket(sock);
  int from_client = 0;
  if (!client.empty()) {
    std::lock_guard<std::mutex> lock(clients_mutex_);
    from_client = ++connections_by_client_[client];
  }
  // After the client's count: open_connections() then never counts a connection its client's
  // count does not have yet.
  const int open = ++open_connections_;
  const char* refused = open > limits_.max_connections ? "too many open connections; retry later"
                        : from_client > limits_.max_connections_per_client
                            ? "too many open connections from this client; close some, or retry later"
                            : nullptr;
  if (refused) {
    const std::string text = serialize(refusal_(Refusal::overloaded, refused, nullptr), true, false);
    send_all(sock, text.data(), text.size(), Clock::now() + std::chrono::seconds(1), stop_fd_);
  } else {
    serving_client = &client;
    serve_connection(sock);
    serving_client = nullptr;
  }
  ::shutdown(sock, SHUT_RDWR);
  ::close(sock);
  if (!client.empty()) {
    std::lock_guard<std::mutex> lock(clients_mutex_);
    if (const auto it = connections_by_client_.find(client); it != connections_by_client_.end() && --it->second <= 0)
      connections_by_client_.erase(it);
  }
  --open_connections_;
  return true;
}

void HardenedServer::serve_connection(int fd) {
  std::string buffer;
  for (int served = 0; served < limits_.max_requests_per_connection; ++served) {
    // The next request's first byte: an idle keep-alive connection ends quietly when it does not come.
    if (buffer.empty()) {
      const auto wait = served == 0 ? limits_.head_timeout : limits_.idle_timeout;
      if (receive(fd, buffer, Clock::now() + wait, stop_fd_) != Wait::data) return;
    }
    auto refuse = [&](Refusal why, const std::string& message, const RequestHead* head) {
      const std::string text = serialize(refusal_(why, message, head), true, head && head->method == "HEAD");
      send_all(fd, text.data(), text.size(), Clock::now() + limits_.write_timeout, stop_fd_);
    };
    // The head, within its own deadline and size.
    const Clock::time_point head_deadline = Clock::now() + limits_.head_timeout;
    // Leading empty lines count toward the head's size: they are bytes the server must read and
    // keep (4 MiB of CRLFs before a request line was read whole, at quadratic cost).
    std::size_t skip = 0, end = 0, scanned = 0;
    while ((end = head_end(buffer, skip, scanned)) == std::string::npos) {
      if (buffer.size() > limits_.max_head_bytes) {
        return refuse(Refusal::head_too_large,
                      "the request head is larger than " + std::to_string(limits_.max_head_bytes) + " bytes", nullptr);
      }
      const Wait w = receive(fd, buffer, head_deadline, stop_fd_);
      if (w == Wait::timeout) return refuse(Refusal::timeout, "the request head did not arrive in time", nullptr);
      if (w != Wait::data) return;
    }
    if (end > limits_.max_head_bytes) {
      return refuse(Refusal::head_too_large,
                    "the request head is larger than " + std::to_string(limits_.max_head_bytes) + " bytes", nullptr);
    }
    RequestHead head;
    std::string message;
    const HeadParse parsed = parse_request_head(std::string_view(buffer).substr(skip, end - skip), limits_, head, message);
    switch (parsed) {
      case HeadParse::complete: break;
      case HeadParse::malformed: return refuse(Refusal::malformed, message, nullptr);
      case HeadParse::too_large: return refuse(Refusal::head_too_large, message, nullptr);
      case HeadParse::version_unsupported: return refuse(Refusal::version_unsupported, message, &head);
      case HeadParse::coding_unsupported: return refuse(Refusal::coding_unsupported, message, &head);
      case HeadParse::body_too_large: return refuse(Refusal::body_too_large, message, &head);
    }
    const bool head_only = head.method == "HEAD";
    if (std::optional<EarlyAnswer> early = screen_(head)) {
      // A body that is not read must not be read as the next request: close then.
      const bool close = head.has_body() || !head.keep_alive || closing_.load();
      const std::string text = serialize(*early, close, head_only);
      if (!send_all(fd, text.data(), text.size(), Clock::now() + limits_.write_timeout, stop_fd_) || close) return;
      buffer.erase(0, end);
      continue;
    }
    // The body, within its deadline and the limit.
    if (head.expect_continue && head.has_body()) {
      static constexpr char kContinue[] = "HTTP/1.1 100 Continue\r\n\r\n";
      if (!send_all(fd, kContinue, sizeof kContinue - 1, Clock::now() + limits_.write_timeout, stop_fd_)) return;
    }
    const Clock::time_point body_deadline = Clock::now() + limits_.body_timeout;
    std::string body;
    std::size_t consumed = end;
    if (head.chunked) {
      ChunkedDecoder decoder(limits_.max_body_bytes, limits_.max_header_line_bytes);
      for (;;) {
        const ChunkedDecoder::State state = decoder.feed(std::string_view(buffer).substr(end));
        if (state == ChunkedDecoder::State::done) break;
        if (state == ChunkedDecoder::State::malformed) return refuse(Refusal::malformed, decoder.error(), &head);
        if (state == ChunkedDecoder::State::too_large) return refuse(Refusal::body_too_large, decoder.error(), &head);
        const Wait w = receive(fd, buffer, body_deadline, stop_fd_);
        if (w == Wait::timeout) return refuse(Refusal::timeout, "the chunked body did not end in time", &head);
        if (w != Wait::data) return;
      }
      body = decoder.body();
      consumed = end + decoder.consumed();
    } else {
      while (buffer.size() - end < head.content_length) {
        const Wait w = receive(fd, buffer, body_deadline, stop_fd_);
        if (w == Wait::timeout) {
          return refuse(Refusal::timeout,
                        "the body did not arrive in time (" + std::to_string(buffer.size() - end) + " of " +
                            std::to_string(head.content_length) + " bytes)",
                        &head);
        }
        if (w != Wait::data) return;
      }
      body = buffer.substr(end, head.content_length);
      consumed = end + head.content_length;
    }
    // The canonical request: framing resolved, exactly one request for cpp-httplib to read.
    std::string request = head.method + " " + head.target + " " + head.version + "\r\n";
    // Framing is resolved here. Range and If-Range are dropped: cpp-httplib would cut any answer,
    // a plan or an error, to the range asked (a 206 of a JSON fragment, a 416 after planning),
    // and a server may ignore them (RFC 9110 14.2); every answer is whole. Connection is given
    // as cpp-httplib compares it (case-sensitively), from what this layer decided: an HTTP/1.0
    // "keep-alive" in lower case kept the connection here but closed it there, and the next
    // pipelined request was lost.
    for (const auto& [name, value] : head.headers) {
      if (iequals(name, "Content-Length") || iequals(name, "Transfer-Encoding") || iequals(name, "Expect") ||
          iequals(name, "Range") || iequals(name, "If-Range") || iequals(name, "Connection"))
        continue;
      request += name + ": " + value + "\r\n";
    }
    request += head.keep_alive ? "Connection: Keep-Alive\r\n" : "Connection: close\r\n";
    if (!body.empty() || head.method == "POST" || head.method == "PUT" || head.method == "PATCH")
      request += "Content-Length: " + std::to_string(body.size()) + "\r\n";
    request += "\r\n";
    request += body;
    buffer.erase(0, consumed);
    const bool last = served + 1 == limits_.max_requests_per_connection || !head.keep_alive || closing_.load();
    close_requested = false;
    bool connection_closed = false;
    RequestStream stream(fd, std::move(request), Clock::now() + limits_.write_timeout, stop_fd_);
    serving_fd = fd;
    const bool processed = process_request(stream, last, connection_closed, nullptr);
    serving_fd = -1;
    const bool written = stream.flush() && processed;
    if (!written || last || connection_closed || close_requested) return;
  }
}

ConnectionThreads::~ConnectionThreads() { shutdown(); }

void ConnectionThreads::enqueue(std::function<void()> fn) {
  std::lock_guard<std::mutex> lock(mutex_);
  tasks_.push_back(std::move(fn));
  // An idle thread that was notified but has not taken its task yet still counts as idle: a task
  // beyond the idle threads gets a thread of its own, or it would wait behind a long request.
  if (tasks_.size() > idle_ && threads_.size() < max_threads_) threads_.emplace_back([this] { run(); });
  ready_.notify_one();
}

void ConnectionThreads::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    ++idle_;
    ready_.wait(lock, [this] { return !tasks_.empty() || shutting_down_; });
    --idle_;
    if (tasks_.empty()) return;  // shutting down, nothing left
    std::function<void()> task = std::move(tasks_.front());
    tasks_.pop_front();
    lock.unlock();
    task();
    lock.lock();
  }
}

void ConnectionThreads::shutdown() {
  std::vector<std::thread> threads;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    shutting_down_ = true;
    threads.swap(threads_);
  }
  ready_.notify_all();
  for (std::thread& t : threads) t.join();
}

}  // namespace armplan::server
