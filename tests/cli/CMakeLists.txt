# Tests of the armplan CLI as a user runs it: exit codes, stdout/stderr discipline, stdin, help, and
# the independent check of the seed plans (shared/tools/verify_plan.py, skipped when shared/ is absent).
add_executable(cli_tests cli_test.cpp)
target_link_libraries(cli_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(cli_tests PRIVATE
  ARMPLAN_CLI="$<TARGET_FILE:armplan>"
  ARMPLAN_SOURCE_DIR="${armplan_SOURCE_DIR}"
  ARMPLAN_SHARED_DIR="${armplan_SOURCE_DIR}/../shared"
  ARMPLAN_CLI_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
add_dependencies(cli_tests armplan)
armplan_warnings(cli_tests)
gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
