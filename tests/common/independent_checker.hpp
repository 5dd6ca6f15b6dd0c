#pragma once
// The independent plan checker of ../shared/tools (verify_plan.py, written apart from armplan), found
// one way for every test: ARMPLAN_SHARED_DIR, which the tests' CMakeLists define as the folder beside
// the repository. Without it (or without numpy) a test skips on a developer's machine and fails
// under CI (CI=true): CI runs on a fresh clone with shared/ beside it, and a check that silently
// stops running is no check.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

namespace armplan::testing {

inline std::string shared_dir() { return ARMPLAN_SHARED_DIR; }
inline std::string independent_checker() { return shared_dir() + "/tools/verify_plan.py"; }

// Empty when the checker can run; else why not.
inline std::string independent_checker_problem() {
  if (!std::ifstream(independent_checker())) return "no " + independent_checker() + " (shared/ is not beside the repository)";
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0)
    return "/usr/bin/python3 with numpy is required (apt-get install python3-numpy)";
  return {};
}

inline bool under_ci() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

}  // namespace armplan::testing

// In a test body: skips (or, under CI, fails) the test when the independent checker cannot run.
#define ARMPLAN_NEED_INDEPENDENT_CHECKER()                                                     \
  do {                                                                                         \
    const std::string armplan_why_ = ::armplan::testing::independent_checker_problem();       \
    if (!armplan_why_.empty()) {                                                               \
      if (::armplan::testing::under_ci()) FAIL() << armplan_why_ << " (CI=true: the independent check must run)"; \
      GTEST_SKIP() << armplan_why_;                                                            \
    }                                                                                          \
  } while (0)
