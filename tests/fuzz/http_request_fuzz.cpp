// Fuzz target: any bytes as what a client sends on a connection, through the connection layer's
// parsers (server/src/http_connection.hpp): the head up to its blank line, then a chunked body.
// Never a crash or a hang; decoding the body in two pieces gives what decoding it whole gives.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "http_connection.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace armplan::server;
  const std::string_view wire(reinterpret_cast<const char*>(data), size);
  ConnectionLimits limits;
  limits.max_body_bytes = 4096;
  limits.max_header_line_bytes = 512;
  limits.max_headers = 20;
  const size_t blank = wire.find("\r\n\r\n");
  const std::string_view head_text = wire.substr(0, blank == std::string_view::npos ? wire.size() : blank + 2);
  RequestHead head;
  std::string message;
  const HeadParse parsed = parse_request_head(head_text, limits, head, message);
  if (parsed != HeadParse::complete) {
    if (message.empty()) __builtin_trap();  // every refusal says why
    return 0;
  }
  if (head.content_length > limits.max_body_bytes) __builtin_trap();
  if (!head.chunked || blank == std::string_view::npos) return 0;
  const std::string_view body = wire.substr(blank + 4);
  ChunkedDecoder whole(limits.max_body_bytes, limits.max_header_line_bytes);
  const ChunkedDecoder::State all = whole.feed(body);
  ChunkedDecoder split(limits.max_body_bytes, limits.max_header_line_bytes);
  ChunkedDecoder::State state = split.feed(body.substr(0, body.size() / 2));
  if (state == ChunkedDecoder::State::need_more) state = split.feed(body);
  if (state != all) __builtin_trap();
  if (all == ChunkedDecoder::State::done && (split.body() != whole.body() || whole.consumed() > body.size())) __builtin_trap();
  if (whole.body().size() > limits.max_body_bytes) __builtin_trap();
  return 0;
}
