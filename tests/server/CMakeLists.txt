# armplan-worker against the test build of libhsl.so that fails every factorisation: the server's
# view of the fallback to MUMPS (answers and /metrics).
add_executable(armplan-worker-failing-kkt ${PROJECT_SOURCE_DIR}/server/src/worker_main.cpp)
target_link_libraries(armplan-worker-failing-kkt PRIVATE armplan_server_core)
armplan_planning_executable(armplan-worker-failing-kkt hsl_failing)
armplan_warnings(armplan-worker-failing-kkt)

# A worker that answers with malformed metadata: the server answers 500 and keeps serving.
add_executable(armplan-worker-malformed malformed_worker.cpp)
target_link_libraries(armplan-worker-malformed PRIVATE armplan_server_core)
armplan_warnings(armplan-worker-malformed)

add_executable(server_tests server_test.cpp binary_test.cpp http_connection_test.cpp config_test.cpp frame_test.cpp)
# http_connection_test.cpp tests the connection layer's parsers, internal to the server library.
target_include_directories(server_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
target_link_libraries(server_tests PRIVATE armplan_server_core armplan_test_support GTest::gtest_main)
armplan_planning_executable(server_tests)
target_compile_definitions(server_tests PRIVATE
  ARMPLAN_WORKER_PATH="$<TARGET_FILE:armplan-worker>"
  ARMPLAN_FAILING_KKT_WORKER_PATH="$<TARGET_FILE:armplan-worker-failing-kkt>"
  ARMPLAN_MALFORMED_WORKER_PATH="$<TARGET_FILE:armplan-worker-malformed>"
  ARMPLAN_SERVER_PATH="$<TARGET_FILE:armplan-server>"
  ARMPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  ARMPLAN_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
add_dependencies(server_tests armplan-worker armplan-server armplan-worker-failing-kkt armplan-worker-malformed)
armplan_warnings(server_tests)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
