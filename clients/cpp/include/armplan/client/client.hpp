#pragma once
// armplan's C++ client: POST /v1/plan (and the GET endpoints) against an armplan-server, with
// retries, backoff and request ids, so that a caller holds a PlanRequest and a PlanResult and never
// writes JSON or HTTP by hand.
//
// Retry policy (one call = at most max_attempts attempts, all with the same X-Request-Id):
//   - retried: 429 overloaded and 503 shutting_down, 502 (a proxy in front of the service could not
//     reach a replica; its body need not be ours), and transport failures where no response came
//     (connection refused or reset, the server closing mid-request). A plan is a pure function of its
//     request and the service keeps no state between requests, so resending a POST can never do
//     anything twice that matters: it is safe.
//   - never retried: every other HTTP status (400, 404, 405, 413, 415, 422: the request itself is the
//     problem; 500: a worker crashed on it and may again; 504: the request's own time budget ran out,
//     and a second try would only spend it again), a 200 that is not a plan (invalid_response), a
//     response body longer than max_response_bytes (invalid_response: whatever sent it would again),
//     and a read timeout (the server was silent for longer than any plan may take, 60 s: resending
//     would only multiply the wait).
//   - wait before retry r (r = 1, 2, ...): "full jitter", uniform in [0, min(backoff_max_ms,
//     backoff_initial_ms * 2^(r-1))]. A Retry-After of s seconds (delta-seconds; an HTTP date is
//     ignored) is a floor: the wait is max(jittered, 1000 * s ms). When that floor exceeds backoff_max_ms
//     the client gives up at once with that response's error rather than retry before the server
//     asked or wait longer than the caller allowed (ClientError::retry_after_s says how long).
//
// Thread safety: a Client may be used from any number of threads at once. Each attempt opens its own
// connection (an httplib::Client per attempt); the only shared mutable state, the jitter generator,
// is behind a mutex, and the request-id counter is atomic.
//
// Signals: cpp-httplib 0.11 writes with plain send(), so a server closing early would raise SIGPIPE
// and kill the caller. Each attempt blocks SIGPIPE in the calling thread and discards one it raised;
// the process's signal dispositions are left alone.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

#include "armplan/api/error.hpp"
#include "armplan/api/limits.hpp"
#include "armplan/solver/planner.hpp"

namespace armplan {

// The default bound on a response body (ClientOptions::max_response_bytes), 8 MiB. The largest body
// the contract lets the service send is the plan of an MPC run of limits::kMaxMpcSteps (10000) steps
// of a limits::kMaxJoints (7) joint arm: per step 7 controls, 7 joints, 3 end-effector coordinates, a
// distance, an iteration count and a solve time, about 490 bytes with every number at its longest
// (17 significant digits and an exponent), ~4.9 MB in all; the arm (<= 64 transforms, 64 spheres)
// and 16 starts add tens of KiB (tests/client: Client.TheLargestPlanFitsTheResponseLimit). 8 MiB
// leaves room above that and keeps a client that meets a server which never stops sending at a few
// tens of MiB.
inline constexpr std::size_t kMaxResponseBytes = std::size_t{8} << 20;

struct ClientOptions {
  std::string base_url = "http://127.0.0.1:8080";  // scheme://host[:port][/path prefix]; http or https
  int connect_timeout_ms = 2000;
  // The whole of an attempt after its connection (not each read: a server sending a byte at a time
  // is cut at it too); must exceed the service's largest time limit (60 s).
  int read_timeout_ms = 70000;
  int max_attempts = 4;         // 1 try + 3 retries
  int backoff_initial_ms = 100;
  int backoff_max_ms = 5000;
  std::optional<std::uint64_t> jitter_seed;  // fixed jitter sequence (tests); otherwise random_device
  std::string request_id_prefix;             // generated ids are <prefix><16 hex digits>
  // A body larger than this is refused before sending (body_too_large, http_status 0), as the service
  // would; 0 = no check. The contract's bound by default. Sending it anyway would not even get the
  // service's 413 back: the service answers before reading the body and closes, and cpp-httplib's
  // client then only sees a broken pipe.
  std::size_t max_body_bytes = api::limits::kMaxBodyBytes;
  // A response body (after any Content-Encoding is undone) longer than this is not read further: the
  // attempt ends with invalid_response, details {"reason": "response_too_large", "limit_bytes",
  // "http_status"}, not retried. Bytes; at least 1. What the client holds of a response is bounded
  // by it, whatever the server sends: with its head, the connection may receive at most this plus
  // 64 KiB (endless header lines or 100 Continues end the same way, without http_status), and a
  // head of at most 64 KiB (a status line at most 1 KiB, a header line 8 KiB), counted byte by byte as they are
  // read, over http and https alike (an endless status line crashed the client: cpp-httplib
  // matches it with std::regex, whose recursion overflows the stack).
  std::size_t max_response_bytes = kMaxResponseBytes;
  // https: a PEM file of the certificate authorities that may sign the server's certificate, in
  // place of the system's ("": the system's). The certificate and its host name are always verified.
  std::string ca_cert_file;
};

// Empty when `options` can be used, otherwise what is wrong (the Client constructor throws it).
std::string validate_options(const ClientOptions& options);

// Codes a ClientError carries besides the service's own (api/error.hpp): client-side only, never on
// the wire from the service.
inline constexpr std::string_view kTransportError = "transport_error";    // no HTTP response at all
inline constexpr std::string_view kInvalidResponse = "invalid_response";  // a response outside the contract

struct ClientError {
  int http_status = 0;  // 0: no HTTP response (transport_error)
  std::string code;     // the error body's code, or transport_error / invalid_response
  std::string message;
  std::string field;    // the error body's JSON Pointer; empty when absent
  nlohmann::json details = nlohmann::json::object();  // the error body's details; for transport_error
                                                      // {"reason": "connection" | "read_timeout" | ...}
  std::string request_id;  // the response's (or, without one, the one sent)
  int attempts = 0;
  // Whether this kind of failure is transient (429, 503, transport failures other than a read
  // timeout): the client retried it, and the caller may try again later.
  bool retriable = false;
  std::optional<int> retry_after_s;  // the last response's Retry-After, when it had one
};

// {"error": {"code", "message", "field" (when not empty), "details"}} plus "request_id" (when known):
// the service's error body shape, for client-side errors too.
nlohmann::json client_error_body(const ClientError& error);
// The CLI exit code of an error: api's table for the service's codes, kExitFailed (3) for
// transport_error, invalid_response and codes the table does not know.
int exit_code(const ClientError& error);

struct PlanReply {
  PlanResult result;        // what the 200 body carries (see api::parse_plan_response)
  std::string request_id;   // the body's request_id (or the X-Request-Id header, or the id sent)
  double queue_ms = 0.0;    // the body's timing.queue_ms: time waiting for a worker (0 when absent)
  double round_trip_ms = 0.0;  // the successful attempt, request sent to response read
  double total_ms = 0.0;       // the whole call: every attempt and every backoff wait
  int attempts = 0;
  int http_status = 200;
};

// Any HTTP response, as it came: plan_body() and get() return these for every status.
struct RawReply {
  int http_status = 0;
  std::string body;
  std::string content_type;
  std::string request_id;  // the X-Request-Id response header (or, without one, the id sent)
  std::optional<int> retry_after_s;
  double round_trip_ms = 0.0;  // the last attempt
  double total_ms = 0.0;       // the whole call
  int attempts = 0;
};

// A value or the ClientError that prevented it.
template <class T>
using ClientResult = api::Expected<T, ClientError>;

// The error a non-200 response stands for: the parsed error body (tolerating the service's top-level
// request_id), or invalid_response when the body is not one. Also used by the CLI on raw replies.
ClientError error_from_reply(const RawReply& reply);

// A reply read as plan() reads it. A 200: the service's envelope (the body's request_id,
// timing.queue_ms) around api's 200 body, which api::parse_plan_response checks strictly; any other
// 200 body (not JSON, not an object, not a plan) is invalid_response, with details.response_field
// the JSON Pointer where it breaks the contract. Another status: the error it stands for
// (error_from_reply). round_trip_ms, total_ms and attempts are the reply's. Never throws.
ClientResult<PlanReply> plan_from_reply(const RawReply& reply);

// The backoff ceiling before retry `retry` (1-based): min(backoff_max_ms, backoff_initial_ms * 2^(retry-1)).
int backoff_ceiling_ms(const ClientOptions& options, int retry);
// A Retry-After header's delta-seconds (0 .. 1 day); nullopt for anything else (HTTP dates included).
std::optional<int> parse_retry_after(std::string_view value);

class Client {
 public:
  // Throws std::invalid_argument when validate_options(options) is not empty.
  explicit Client(ClientOptions options = {});
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  const ClientOptions& options() const { return options_; }

  // Plans `request` (serialised with api::serialize_plan_request). `request_id` empty: one is generated.
  // Never throws.
  ClientResult<PlanReply> plan(const PlanRequest& request, const std::string& request_id = {});

  // POSTs a body as it is and returns the response as it came, whatever its status, after the same
  // retries as plan(); the error is a transport_error, body_too_large (the request, before sending)
  // or invalid_response (a response longer than max_response_bytes). For callers that hold raw JSON
  // (the CLI); plan_from_reply() reads a 200 reply as plan() does.
  ClientResult<RawReply> plan_body(std::string json_body, const std::string& request_id = {});

  // GET `path` (e.g. "/healthz", "/readyz", "/v1/presets", "/metrics"), with the same retries.
  ClientResult<RawReply> get(const std::string& path, const std::string& request_id = {});

  // A fresh id, <request_id_prefix><16 hex digits>; unique within the process.
  std::string make_request_id();

 private:
  struct Endpoint;
  ClientResult<RawReply> call(bool post, const std::string& path, const std::string& body, const std::string& request_id);
  int jittered_ms(int ceiling_ms);

  ClientOptions options_;
  std::unique_ptr<Endpoint> endpoint_;
  std::mutex jitter_mutex_;
  std::mt19937_64 jitter_;
  std::uint64_t id_nonce_ = 0;
  std::atomic<std::uint64_t> id_counter_{0};
};

}  // namespace armplan
