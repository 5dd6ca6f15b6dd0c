#pragma once

namespace armplan {

// Tunes glibc's allocator for solve loops: Ipopt and MUMPS allocate and free the same large
// blocks every iteration, and the default trimming/mmap thresholds hand that memory back to the
// kernel each time (page faults cost ~15% of a solve). Process-wide; call once from main()
// before threads start. A no-op where the C library is not glibc.
void configure_process_heap();

}  // namespace armplan
