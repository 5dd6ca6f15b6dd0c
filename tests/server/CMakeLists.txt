add_executable(server_tests server_test.cpp binary_test.cpp)
target_link_libraries(server_tests PRIVATE armplan_server_core armplan_test_support GTest::gtest_main)
target_compile_definitions(server_tests PRIVATE
  ARMPLAN_WORKER_PATH="$<TARGET_FILE:armplan-worker>"
  ARMPLAN_SERVER_PATH="$<TARGET_FILE:armplan-server>"
  ARMPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(server_tests armplan-worker armplan-server)
armplan_warnings(server_tests)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
