#pragma once
// Length-prefixed frames over a stream socket between the server and its worker processes.
// A frame is a 4-byte little-endian length, then that many bytes. Both ends are on one machine.
//
// A worker says it is ready once, when it has started: one frame, kWorkerHello. Until then the
// server neither counts it alive nor gives it a job (a worker that cannot start, or dies as it
// starts, must not make the service look ready).
// A job is two frames to the worker (metadata, request body); the worker answers with a receipt
// as soon as it has read them, then, once it has planned, possibly a notice (the worker's CPU in
// decimal, or -1: the answer is near, it is being written), then two frames (metadata, a JSON
// object, and the response body).

#include <chrono>
#include <cstdint>
#include <string>

namespace armplan::server {

enum class FrameStatus { ok, closed, timed_out, error };

// Writes the whole frame (retrying short writes and EINTR). Never raises SIGPIPE.
FrameStatus write_frame(int fd, const std::string& payload);

inline constexpr std::uint32_t kMaxFrameBytes = 64u << 20;
// After a notice, how long the server waits for the answer without sleeping before it sleeps as
// before: a typical answer is written within ~0.1 ms.
inline constexpr std::chrono::microseconds kAnswerSpin{300};

// Reads one whole frame, waiting at most until `deadline`; frames above `max_bytes` are an error.
// Until `spin_until` it waits without sleeping (and without yielding: read_answer, why).
FrameStatus read_frame(int fd, std::string& payload, std::chrono::steady_clock::time_point deadline,
                       std::uint32_t max_bytes = kMaxFrameBytes, std::chrono::steady_clock::time_point spin_until = {});

// The server's side of a job: sends it and waits (until `deadline`) for the worker's receipt, an
// empty frame. `closed` means that the worker ended before the receipt, so it never had the job,
// which may then go to another worker; after the receipt, the job is the one the worker failed on.
// Anything but an empty frame where the receipt belongs is an error.
FrameStatus send_job(int fd, const std::string& meta, const std::string& body,
                     std::chrono::steady_clock::time_point deadline);
// The answer: its metadata and body, after at most one notice; a second notice is an error.
FrameStatus read_answer(int fd, std::string& meta, std::string& body,
                        std::chrono::steady_clock::time_point deadline);

inline constexpr const char* kWorkerHello = "armplan-worker ready";
// The server's side of a start: ok once the worker's hello has come by `deadline`; error for a
// frame that is not the hello.
FrameStatus read_hello(int fd, std::chrono::steady_clock::time_point deadline);

// The worker's side: says it is ready (once, first).
FrameStatus send_hello(int fd);
// Waits for a job and sends its receipt; then answers it.
FrameStatus take_job(int fd, std::string& meta, std::string& body);
// The notice, sent when the plan is done and before its answer is serialised.
FrameStatus send_notice(int fd);
FrameStatus send_answer(int fd, const std::string& meta, const std::string& body);

}  // namespace armplan::server
