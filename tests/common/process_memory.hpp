#pragma once
// This test process's resident memory, KiB (VmRSS of /proc/self/status; -1 if unknown): what
// floods of bytes must not grow.
#include <fstream>
#include <string>

namespace armplan::testing {

inline long resident_kib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

}  // namespace armplan::testing
