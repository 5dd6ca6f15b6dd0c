#pragma once
// Length-prefixed frames over a stream socket between the server and its worker processes.
// A frame is a 4-byte little-endian length, then that many bytes. Both ends are on one machine.

#include <chrono>
#include <cstdint>
#include <string>

namespace armplan::server {

enum class FrameStatus { ok, closed, timed_out, error };

// Writes the whole frame (retrying short writes and EINTR). Never raises SIGPIPE.
FrameStatus write_frame(int fd, const std::string& payload);

// Reads one whole frame, waiting at most until `deadline`; frames above `max_bytes` are an error.
FrameStatus read_frame(int fd, std::string& payload, std::chrono::steady_clock::time_point deadline,
                       std::uint32_t max_bytes = 64u << 20);

}  // namespace armplan::server
