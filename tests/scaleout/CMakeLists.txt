# The scale-out test (issue #5): nginx (Debian's package, from docker/nginx.conf) in front of three
# armplan-server processes on loopback, one of them killed under load, then a rolling restart.
#
# Release builds without sanitizers only (the release preset; CI runs it there). Under the sanitizer
# presets the solver is ~30x slower and the TSan build's server does not exit cleanly (see
# CMakePresets.json), so a throughput and failover test would measure the instrumentation; Debug is
# left out for the same reason. It also checks ARMPLAN_TEST_SANITIZED at run time.
string(FIND "${CMAKE_CXX_FLAGS}" "-fsanitize" sanitizer_flag)
if(NOT CMAKE_BUILD_TYPE STREQUAL "Release" OR NOT sanitizer_flag EQUAL -1 OR NOT TARGET armplan-server)
  message(STATUS "scaleout tests: not in this build (Release without sanitizers only)")
  return()
endif()

add_executable(scaleout_tests scaleout_test.cpp)
target_link_libraries(scaleout_tests PRIVATE armplan_scaleout_support GTest::gtest_main)
target_compile_definitions(scaleout_tests PRIVATE
  ARMPLAN_SERVER_PATH="$<TARGET_FILE:armplan-server>"
  ARMPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(scaleout_tests armplan-server armplan-worker)
# It plans in-process the plans the replicas must return: with the same linear solver library as
# armplan-worker (libhsl.so found through the rpath), or they would differ in the last bits.
armplan_planning_executable(scaleout_tests)
armplan_warnings(scaleout_tests)
# RUN_SERIAL: the test loads both cores itself and compares throughputs within its own run.
gtest_discover_tests(scaleout_tests DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE LABELS scaleout)
