# Tests of the JSON contract layer (api/): the bad-request corpus, defaults, serialisation, the
# error table, and (contract_test.py) openapi.yaml against what the service really produces.
add_executable(api_tests
  bad_requests_test.cpp
  error_test.cpp
  plan_json_test.cpp
  request_test.cpp
  request_write_test.cpp
  response_test.cpp
  worker_meta_test.cpp)
target_link_libraries(api_tests PRIVATE armplan_api armplan_test_support GTest::gtest_main)
armplan_planning_executable(api_tests)
target_compile_definitions(api_tests PRIVATE
  ARMPLAN_API_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  ARMPLAN_SOURCE_DIR="${armplan_SOURCE_DIR}")
armplan_warnings(api_tests)
gtest_discover_tests(api_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Debian's python3-yaml and python3-jsonschema; the script exits 77 (skipped) when they are absent.
add_test(NAME api_contract
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/contract_test.py
          --source-dir ${armplan_SOURCE_DIR} --cli $<TARGET_FILE:armplan>)
set_tests_properties(api_contract PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
