#include "armplan/solver/heap.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace armplan {

void configure_process_heap() {
#if defined(__GLIBC__)
  // Keep up to 64 MiB of freed memory in the process rather than trimming it back every time,
  // and serve blocks up to 32 MiB from the heap instead of fresh mmaps. For glibc's malloc: the
  // default build links tcmalloc (top-level CMakeLists.txt), whose mallopt ignores these.
  mallopt(M_TRIM_THRESHOLD, 64 * 1024 * 1024);
  mallopt(M_TOP_PAD, 16 * 1024 * 1024);
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
#endif
}

}  // namespace armplan
