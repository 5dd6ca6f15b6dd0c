#include "armplan/client/client.hpp"

#include <httplib.h>
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <regex>
#include <stdexcept>
#include <thread>

#include "armplan/api/api.hpp"
#include "attempt_watch.hpp"
#include "bounded_http.hpp"

#ifndef ARMPLAN_VERSION
#define ARMPLAN_VERSION "0"
#endif

namespace armplan {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr int kMaxRetryAfterS = 86400;  // a Retry-After beyond a day is not a delay we parse
// What a response may send beyond max_response_bytes: its status line and headers (the server's own
// are under 1 KiB).
constexpr std::uint64_t kMaxResponseHeadBytes = 64 * 1024;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// scheme://host[:port][/prefix] split into the origin httplib connects to and the path prefix that
// precedes every request path (for a service mounted below a reverse proxy's path).
struct ParsedUrl {
  std::string origin;
  std::string prefix;
  bool tls = false;
  std::string host;  // without an IPv6 address's brackets
  int port = 0;
  std::string authority;  // host[:port] as the URL gives it (the Host header; IPv6 in brackets)
};

std::optional<ParsedUrl> parse_base_url(const std::string& url) {
  // A scheme is optional (http by default), as in a browser's address bar; IPv6 hosts in brackets.
  static const std::regex re(R"(^(?:(http|https)://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+)(?::([0-9]{1,5}))?(/[^?#\s]*)?$)");
  std::smatch m;
  if (!std::regex_match(url, m, re)) return std::nullopt;
  const std::string scheme = m[1].matched ? m[1].str() : "http";
  if (m[3].matched && std::stoi(m[3].str()) > 65535) return std::nullopt;
  ParsedUrl out;
  out.origin = scheme + "://" + m[2].str() + (m[3].matched ? ":" + m[3].str() : "");
  out.prefix = m[4].matched ? m[4].str() : "";
  out.tls = scheme == "https";
  out.host = m[2].str();
  if (out.host.front() == '[') out.host = out.host.substr(1, out.host.size() - 2);
  out.port = m[3].matched ? std::stoi(m[3].str()) : (out.tls ? 443 : 80);
  out.authority = m[2].str() + (m[3].matched ? ":" + m[3].str() : "");
  while (!out.prefix.empty() && out.prefix.back() == '/') out.prefix.pop_back();
  return out;
}

bool is_retriable_status(int status) { return status == 429 || status == 502 || status == 503; }

// The transport failures that mean "no response came, the request may never have been seen": retried.
// TLS set-up errors, cancellation and the like are configuration problems that a retry cannot fix.
bool is_retriable_transport(httplib::Error error) {
  switch (error) {
    case httplib::Error::Connection:
    case httplib::Error::ConnectionTimeout:
    case httplib::Error::Read:
    case httplib::Error::Write: return true;
    default: return false;
  }
}

const char* transport_reason(httplib::Error error) {
  switch (error) {
    case httplib::Error::Connection: return "connection";
    case httplib::Error::ConnectionTimeout: return "connect_timeout";
    case httplib::Error::Read: return "read";
    case httplib::Error::Write: return "write";
    case httplib::Error::SSLConnection:
    case httplib::Error::SSLLoadingCerts:
    case httplib::Error::SSLServerVerification: return "tls";
    default: return "other";
  }
}

ClientError make_client_error(std::string code, std::string message, json details, int attempts) {
  ClientError e;
  e.code = std::move(code);
  e.message = std::move(message);
  e.details = details.is_object() ? std::move(details) : json::object();
  e.attempts = attempts;
  return e;
}

std::string excerpt(const std::string& body) {
  constexpr std::size_t kMax = 200;
  return body.size() <= kMax ? body : body.substr(0, kMax) + "...";
}

// Blocks SIGPIPE in this thread for its lifetime and discards a SIGPIPE raised meanwhile (a write to
// a connection the server closed), unless one was already pending before.
class SigpipeBlock {
 public:
  SigpipeBlock() {
    sigemptyset(&pipe_);
    sigaddset(&pipe_, SIGPIPE);
    sigset_t pending;
    sigemptyset(&pending);
    sigpending(&pending);
    was_pending_ = sigismember(&pending, SIGPIPE) == 1;
    blocked_ = pthread_sigmask(SIG_BLOCK, &pipe_, &old_) == 0;
  }
  ~SigpipeBlock() {
    if (!blocked_) return;
    if (!was_pending_) {
      sigset_t pending;
      sigemptyset(&pending);
      sigpending(&pending);
      if (sigismember(&pending, SIGPIPE) == 1) {
        const timespec zero{0, 0};
        (void)sigtimedwait(&pipe_, nullptr, &zero);
      }
    }
    pthread_sigmask(SIG_SETMASK, &old_, nullptr);
  }
  SigpipeBlock(const SigpipeBlock&) = delete;
  SigpipeBlock& operator=(const SigpipeBlock&) = delete;

 private:
  sigset_t pipe_;
  sigset_t old_;
  bool was_pending_ = false;
  bool blocked_ = false;
};

}  // namespace

struct Client::Endpoint {
  ParsedUrl url;
};

std::string validate_options(const ClientOptions& o) {
  if (!parse_base_url(o.base_url)) {
    return "base_url \"" + o.base_url + "\" is not scheme://host[:port][/path] with scheme http or https";
  }
  if (o.connect_timeout_ms < 1) return "connect_timeout_ms must be at least 1";
  if (o.read_timeout_ms < 1) return "read_timeout_ms must be at least 1";
  if (o.max_attempts < 1) return "max_attempts must be at least 1";
  if (o.backoff_initial_ms < 0) return "backoff_initial_ms must not be negative";
  if (o.backoff_max_ms < o.backoff_initial_ms) return "backoff_max_ms must be at least backoff_initial_ms";
  if (o.max_response_bytes < 1) return "max_response_bytes must be at least 1";
  if (o.max_response_bytes > (std::size_t{1} << 40)) return "max_response_bytes must be at most 2^40";
  if (!o.ca_cert_file.empty()) {
    if (std::FILE* f = std::fopen(o.ca_cert_file.c_str(), "rb")) {
      std::fclose(f);
    } else {
      return "ca_cert_file \"" + o.ca_cert_file + "\" cannot be read";
    }
  }
  return {};
}

nlohmann::json client_error_body(const ClientError& error) {
  return api::error_body(error.code, error.message, error.field, error.details, error.request_id);
}

int exit_code(const ClientError& error) {
  if (const auto code = api::error_code_from_string(error.code)) return api::exit_code(*code);
  return api::kExitFailed;
}

ClientError error_from_reply(const RawReply& reply) {
  api::ServiceEnvelope envelope;
  const std::optional<api::ApiError> parsed =
      reply.http_status == 200 ? std::nullopt : api::parse_service_error(reply.body, &envelope);
  ClientError e;
  if (parsed) {
    e.code = std::string(api::to_string(parsed->code));
    e.message = parsed->message;
    e.field = parsed->field;
    e.details = parsed->details;
  } else {
    e = make_client_error(std::string(kInvalidResponse),
                          "HTTP " + std::to_string(reply.http_status) + " response whose body is not " +
                              (reply.http_status == 200 ? "a plan" : "an error body"),
                          {{"http_status", reply.http_status}, {"body", excerpt(reply.body)}}, reply.attempts);
  }
  e.http_status = reply.http_status;
  e.request_id = !envelope.request_id.empty() ? envelope.request_id : reply.request_id;
  e.attempts = reply.attempts;
  // A proxy's 502 carries the proxy's body, not ours: still transient.
  e.retriable = (parsed || reply.http_status == 502) && is_retriable_status(reply.http_status);
  e.retry_after_s = reply.retry_after_s;
  return e;
}

int backoff_ceiling_ms(const ClientOptions& options, int retry) {
  // Doubling in floating point cannot overflow; the cap applies before the conversion back.
  double ceiling = options.backoff_initial_ms;
  for (int i = 1; i < retry && ceiling < options.backoff_max_ms; ++i) ceiling *= 2.0;
  return static_cast<int>(std::min<double>(ceiling, options.backoff_max_ms));
}

std::optional<int> parse_retry_after(std::string_view value) {
  while (!value.empty() && (value.front() == ' ' || value.front() == '\t')) value.remove_prefix(1);
  while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.remove_suffix(1);
  if (value.empty() || value.size() > 9) return std::nullopt;
  int seconds = 0;
  for (const char c : value) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return std::nullopt;
    seconds = seconds * 10 + (c - '0');
  }
  if (seconds > kMaxRetryAfterS) return std::nullopt;
  return seconds;
}

Client::Client(ClientOptions options) : options_(std::move(options)) {
  if (const std::string why = validate_options(options_); !why.empty()) throw std::invalid_argument(why);
  endpoint_ = std::make_unique<Endpoint>(Endpoint{*parse_base_url(options_.base_url)});
  const std::uint64_t seed = options_.jitter_seed ? *options_.jitter_seed
                                                  : (static_cast<std::uint64_t>(std::random_device{}()) << 32) ^
                                                        std::random_device{}();
  jitter_.seed(seed);
  // The id nonce tells the ids of two clients (or two runs) apart; it comes from the same generator,
  // so a fixed jitter_seed gives fixed ids too.
  id_nonce_ = jitter_() & 0xffffffffULL;
}

Client::~Client() = default;

std::string Client::make_request_id() {
  const std::uint64_t n = id_counter_.fetch_add(1, std::memory_order_relaxed);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%08llx%08llx", static_cast<unsigned long long>(id_nonce_),
                static_cast<unsigned long long>(n & 0xffffffffULL));
  return options_.request_id_prefix + hex;
}

int Client::jittered_ms(int ceiling_ms) {
  if (ceiling_ms <= 0) return 0;
  std::uniform_int_distribution<int> uniform(0, ceiling_ms);
  const std::lock_guard<std::mutex> lock(jitter_mutex_);
  return uniform(jitter_);
}

ClientResult<RawReply> Client::call(bool post, const std::string& path, const std::string& body,
                                    const std::string& request_id) {
  const std::string id = request_id.empty() ? make_request_id() : request_id;
  const std::string full_path = endpoint_->url.prefix + path;
  const Clock::time_point call_start = Clock::now();
  // Host as the URL gives it: cpp-httplib's own drops an IPv6 address's brackets on ports 80 and 443.
  const httplib::Headers headers = {{"Host", endpoint_->url.authority},
                                    {"X-Request-Id", id},
                                    {"Accept", "application/json"},
                                    {"User-Agent", std::string("armplan-client/") + ARMPLAN_VERSION}};
  for (int attempt = 1;; ++attempt) {
    // A fresh connection per attempt: nothing is shared between threads, and a retry never inherits
    // a connection the failure may have left half-used. The attempt as a whole, head included,
    // stays within max_response_bytes + kMaxResponseHeadBytes and read_timeout_ms (cpp-httplib
    // bounds neither), exactly by the stream of bounded_http.hpp; over https the deadline also by
    // the watch of attempt_watch.hpp, which shuts the socket down (a TLS read can block inside a
    // record).
    const Clock::time_point deadline = Clock::now() + std::chrono::milliseconds(options_.connect_timeout_ms) +
                                       std::chrono::milliseconds(options_.read_timeout_ms);
    detail::ResponseBudget::Limits limits;
    limits.total_bytes = options_.max_response_bytes + kMaxResponseHeadBytes;
    limits.head_bytes = kMaxResponseHeadBytes;
    limits.deadline = deadline;
    detail::ResponseBudget budget(limits);
    std::optional<detail::AttemptWatch> watch;
    std::unique_ptr<httplib::ClientImpl> http;
    if (endpoint_->url.tls) {
      auto https = std::make_unique<detail::BoundedHttpsClient>(endpoint_->url.host, endpoint_->url.port, budget);
      if (!options_.ca_cert_file.empty()) https->set_ca_cert_path(options_.ca_cert_file);
      http = std::move(https);
      watch.emplace(limits.total_bytes, deadline);
      http->set_socket_options([&watch](socket_t fd) {
        httplib::default_socket_options(fd);
        watch->watch(fd);
      });
    } else {
      http = std::make_unique<detail::BoundedHttpClient>(endpoint_->url.host, endpoint_->url.port, budget);
    }
    http->set_keep_alive(false);
    http->set_follow_location(false);
    http->set_connection_timeout(std::chrono::milliseconds(options_.connect_timeout_ms));
    http->set_read_timeout(std::chrono::milliseconds(options_.read_timeout_ms));
    // Sending at most 1 MiB never takes long unless the server stopped reading; bound it as the read.
    http->set_write_timeout(std::chrono::milliseconds(options_.read_timeout_ms));

    httplib::Request request;
    request.method = post ? "POST" : "GET";
    request.path = full_path;
    request.headers = headers;
    if (post) {
      request.headers.emplace("Content-Type", "application/json");
      request.body = body;
    }
    // httplib would append a body to its Response without limit (a server that never stops sending
    // took the CLI to 5.8 GB in 40 s, issue #13): the body is received here instead, and the first
    // byte beyond max_response_bytes cancels the read (the connection is then closed).
    request.response_handler = [&budget](const httplib::Response&) {
      budget.end_head();
      return true;
    };
    std::string received;
    bool too_large = false;
    request.content_receiver = [&](const char* data, std::size_t size, std::uint64_t, std::uint64_t) {
      if (size > options_.max_response_bytes - received.size()) {
        too_large = true;
        return false;
      }
      received.append(data, size);
      return true;
    };
    httplib::Response response;
    httplib::Error error = httplib::Error::Success;
    const Clock::time_point attempt_start = Clock::now();
    const bool answered = [&] {
      const SigpipeBlock no_sigpipe;
      return http->send(request, response, error);
    }();
    const detail::ResponseBudget::Refusal refusal =
        budget.refusal() == detail::ResponseBudget::Refusal::none && watch && watch->over_limit()
            ? detail::ResponseBudget::Refusal::total
            : budget.refusal();
    const bool past_deadline = budget.past_deadline() || (watch && watch->past_deadline());
    const double attempt_ms = ms_since(attempt_start);
    const std::string reply_id = response.has_header("X-Request-Id") ? response.get_header_value("X-Request-Id") : id;

    if (refusal != detail::ResponseBudget::Refusal::none && !too_large) {
      using Refusal = detail::ResponseBudget::Refusal;
      const std::uint64_t limit = refusal == Refusal::status_line ? limits.status_line_bytes
                                  : refusal == Refusal::head_line ? limits.head_line_bytes
                                  : refusal == Refusal::head      ? limits.head_bytes
                                                                  : limits.total_bytes;
      const char* what = refusal == Refusal::status_line ? "its status line"
                         : refusal == Refusal::head_line ? "a line of its head"
                         : refusal == Refusal::head      ? "its head"
                                                         : "its head and body";
      ClientError e = make_client_error(
          std::string(kInvalidResponse),
          "the response from " + endpoint_->url.origin + " passed " + std::to_string(limit) + " bytes in " + what +
              ", not read further",
          {{"reason", "response_too_large"}, {"limit_bytes", limit}}, attempt);
      e.request_id = id;
      return e;
    }
    if (past_deadline && !answered) {
      ClientError e = make_client_error(
          std::string(kTransportError),
          "no whole response from " + endpoint_->url.origin + " within " + std::to_string(options_.read_timeout_ms) + " ms",
          {{"reason", "read_timeout"}, {"url", endpoint_->url.origin + full_path}, {"elapsed_ms", attempt_ms}}, attempt);
      e.request_id = id;
      return e;
    }
    if (too_large) {
      ClientError e = make_client_error(
          std::string(kInvalidResponse),
          "HTTP " + std::to_string(response.status) + " response longer than " +
              std::to_string(options_.max_response_bytes) + " bytes, not read further",
          {{"reason", "response_too_large"},
           {"limit_bytes", options_.max_response_bytes},
           {"http_status", response.status}},
          attempt);
      e.http_status = response.status;
      e.request_id = reply_id;
      return e;
    }
    int wait_ms = 0;
    if (answered) {
      RawReply reply;
      reply.http_status = response.status;
      reply.body = std::move(received);
      reply.content_type = response.get_header_value("Content-Type");
      reply.request_id = reply_id;
      if (response.has_header("Retry-After")) reply.retry_after_s = parse_retry_after(response.get_header_value("Retry-After"));
      reply.round_trip_ms = attempt_ms;
      reply.attempts = attempt;
      reply.total_ms = ms_since(call_start);
      if (!is_retriable_status(reply.http_status) || attempt >= options_.max_attempts) return reply;
      wait_ms = jittered_ms(backoff_ceiling_ms(options_, attempt));
      if (reply.retry_after_s) {
        const int floor_ms = *reply.retry_after_s * 1000;
        // The server asked for longer than the caller is willing to wait: hand its answer back now.
        if (floor_ms > options_.backoff_max_ms) return reply;
        wait_ms = std::max(wait_ms, floor_ms);
      }
    } else {
      // httplib reports a read timeout as a plain read error; the elapsed time tells them apart
      // (select() waits at least the timeout).
      const bool read_timeout = error == httplib::Error::Read && attempt_ms >= options_.read_timeout_ms;
      ClientError e = make_client_error(
          std::string(kTransportError),
          read_timeout ? "no response from " + endpoint_->url.origin + " within " +
                             std::to_string(options_.read_timeout_ms) + " ms"
                       : "request to " + endpoint_->url.origin + full_path + " failed: " + httplib::to_string(error),
          {{"reason", read_timeout ? "read_timeout" : transport_reason(error)},
           {"url", endpoint_->url.origin + full_path},
           {"elapsed_ms", attempt_ms}},
          attempt);
      e.request_id = id;
      e.retriable = !read_timeout && is_retriable_transport(error);
      if (!e.retriable || attempt >= options_.max_attempts) return e;
      wait_ms = jittered_ms(backoff_ceiling_ms(options_, attempt));
    }
    if (wait_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
  }
}

ClientResult<RawReply> Client::plan_body(std::string json_body, const std::string& request_id) {
  try {
    if (options_.max_body_bytes > 0 && json_body.size() > options_.max_body_bytes) {
      // The service's own words for it (api's parse_plan_request says the same in-process).
      ClientError e = make_client_error(
          std::string(api::to_string(api::ErrorCode::body_too_large)),
          "request body is " + std::to_string(json_body.size()) + " bytes, more than the " +
              std::to_string(options_.max_body_bytes) + " accepted",
          {{"limit_bytes", options_.max_body_bytes}, {"actual_bytes", json_body.size()}}, 0);
      e.request_id = request_id.empty() ? make_request_id() : request_id;
      return e;
    }
    return call(true, "/v1/plan", json_body, request_id);
  } catch (const std::exception& e) {
    return make_client_error("internal_error", std::string("client failure: ") + e.what(), json::object(), 0);
  }
}

ClientResult<RawReply> Client::get(const std::string& path, const std::string& request_id) {
  try {
    return call(false, path.empty() || path[0] != '/' ? "/" + path : path, {}, request_id);
  } catch (const std::exception& e) {
    return make_client_error("internal_error", std::string("client failure: ") + e.what(), json::object(), 0);
  }
}

ClientResult<PlanReply> plan_from_reply(const RawReply& raw) {
  try {
    if (raw.http_status != 200) return error_from_reply(raw);
    api::ServiceEnvelope envelope;
    api::Expected<PlanResult> result = api::parse_service_plan(raw.body, &envelope);
    PlanReply reply;
    reply.request_id = !envelope.request_id.empty() ? envelope.request_id : raw.request_id;
    if (envelope.queue_ms) reply.queue_ms = *envelope.queue_ms;
    if (!result) {
      ClientError e = error_from_reply(raw);  // invalid_response with the status and an excerpt
      e.message = "HTTP 200 response that is not a plan: " + result.error().message;
      // Where the body breaks the contract; `field` stays for the request's members, as in the service.
      e.details["response_field"] = result.error().field;
      return e;
    }
    reply.result = std::move(result).value();
    reply.round_trip_ms = raw.round_trip_ms;
    reply.total_ms = raw.total_ms;
    reply.attempts = raw.attempts;
    reply.http_status = raw.http_status;
    return reply;
  } catch (const std::exception& e) {
    return make_client_error("internal_error", std::string("client failure: ") + e.what(), json::object(), 0);
  }
}

ClientResult<PlanReply> Client::plan(const PlanRequest& request, const std::string& request_id) {
  try {
    ClientResult<RawReply> raw = plan_body(api::dump_json(api::serialize_plan_request(request)), request_id);
    if (!raw) return std::move(raw).error();
    return plan_from_reply(*raw);
  } catch (const std::exception& e) {
    return make_client_error("internal_error", std::string("client failure: ") + e.what(), json::object(), 0);
  }
}

}  // namespace armplan
