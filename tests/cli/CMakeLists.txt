# Tests of the armplan CLI as a user runs it: exit codes, stdout/stderr discipline, stdin, help, --server
# (against a scripted server in the test process), and the independent check of the seed plans
# (shared/tools/verify_plan.py, skipped when shared/ is absent).
add_executable(cli_tests cli_test.cpp)
# The --server tests run tests/client/scripted_server.hpp (cpp-httplib) in the test process.
target_include_directories(cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(cli_tests PRIVATE nlohmann_json::nlohmann_json PkgConfig::CPPHTTPLIB Threads::Threads GTest::gtest_main)
target_compile_definitions(cli_tests PRIVATE
  ARMPLAN_CLI="$<TARGET_FILE:armplan>"
  ARMPLAN_SOURCE_DIR="${armplan_SOURCE_DIR}"
  ARMPLAN_SHARED_DIR="${armplan_SOURCE_DIR}/../shared"
  ARMPLAN_CLI_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(cli_tests armplan)
armplan_warnings(cli_tests)
gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
