// armplan-worker: one planning process of the server's pool. It owns one Planner (its Ipopt
// application and NLP structures) and answers plan frames on fd 3 until the server closes it.
//
// Why a process and not a thread (docs/design.md): a process contains a crash -- the server
// answers that one request and respawns -- and Debian's MUMPS, the fallback linear solver, is not
// reentrant.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <malloc.h>
#include <memory>
#include <string>

#include "armplan/api/worker_meta.hpp"
#include "armplan/server/frame.hpp"
#include "armplan/solver/heap.hpp"

// tcmalloc's C entry point, when the worker is linked with it (weak: absent in sanitizer builds).
extern "C" void MallocExtension_ReleaseFreeMemory(void) __attribute__((weak));

namespace {

constexpr int kChannelFd = 3;

// Resident memory of this process, bytes (0 if unknown). Read after every plan, before the answer
// goes out: one pread of a file kept open (its text is made anew at each read from offset 0), not
// fopen/fscanf/fclose (~25 us of every answer's latency here).
long resident_bytes() {
  static int statm = -1;  // opened again at the next plan if it could not be (too many files, say)
  static const long page_bytes = ::sysconf(_SC_PAGESIZE);
  if (statm < 0) statm = ::open("/proc/self/statm", O_RDONLY | O_CLOEXEC);
  char text[128];
  const ssize_t n = statm < 0 ? -1 : ::pread(statm, text, sizeof text - 1, 0);
  if (n <= 0) return 0;
  text[n] = '\0';
  long pages_total = 0, pages_resident = 0;  // "size resident shared ..."
  if (std::sscanf(text, "%ld %ld", &pages_total, &pages_resident) != 2) return 0;
  return pages_resident * page_bytes;
}

// Hands freed memory back to the system: tcmalloc keeps it in its page heap otherwise, glibc at
// the top of its arenas.
void release_free_memory() {
  if (MallocExtension_ReleaseFreeMemory) MallocExtension_ReleaseFreeMemory();
#if defined(__GLIBC__)
  ::malloc_trim(0);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  // Die with the server, and leave SIGINT/SIGTERM to it: a Ctrl-C reaches the whole process group,
  // and the server drains its requests before it closes our channel.
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (argc > 1 && std::atol(argv[1]) != static_cast<long>(::getppid())) return 1;  // the server is already gone
  // argv[2]: resident memory (bytes) above which the worker gives memory back after a plan; 0: never.
  const long memory_limit_bytes = argc > 2 ? std::atol(argv[2]) : 0;
  // argv[3]: added to the niceness (ServerConfig::worker_nice, why). Raising it needs no privilege;
  // should it fail, the worker plans at the server's priority, as with 0.
  if (const int nice_increment = argc > 3 ? std::atoi(argv[3]) : 0; nice_increment > 0) (void)::nice(nice_increment);
  ::signal(SIGINT, SIG_IGN);
  ::signal(SIGTERM, SIG_IGN);
  ::signal(SIGPIPE, SIG_IGN);
  armplan::configure_process_heap();
  auto planner = std::make_unique<armplan::Planner>();
  using armplan::server::FrameStatus;
  if (armplan::server::send_hello(kChannelFd) != FrameStatus::ok) return 0;
  std::string meta_text, body;
  for (;;) {
    if (armplan::server::take_job(kChannelFd, meta_text, body) != FrameStatus::ok) return 0;
    const auto received = std::chrono::steady_clock::now();
    // The notice lets the server's thread be awake when the answer arrives (frame.hpp); a failed
    // write shows again when the answer is sent.
    armplan::api::WorkerAnswer answer = armplan::api::answer_worker_job(
        meta_text, body, *planner, [] { armplan::server::send_notice(kChannelFd); });
    // Memory: a large plan leaves its planner's structures (sized for it) and the allocator's free
    // pages behind. Above the limit, both go back to the system before the answer is sent (the
    // server counts this worker busy until then); a worker still above it says so and ends, and
    // the server replaces it.
    if (memory_limit_bytes > 0 && resident_bytes() > memory_limit_bytes) {
      planner = std::make_unique<armplan::Planner>();
      release_free_memory();
      answer.meta.recycle = resident_bytes() > memory_limit_bytes;
    }
    answer.meta.worker_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - received).count();
    if (armplan::server::send_answer(kChannelFd, armplan::api::worker_answer_meta_text(answer.meta), answer.body) !=
        FrameStatus::ok)
      return 0;
    if (answer.meta.recycle) return 0;
  }
}
