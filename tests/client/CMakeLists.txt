# Tests of the C++ client (clients/cpp) against a scripted cpp-httplib server in the test process
# (scripted_server.hpp, shared with tests/cli), and end to end against armplan-server when it is built.
add_executable(client_tests client_test.cpp server_e2e_test.cpp)
# clients/cpp/src for the attempt watch, a detail of the client tested on its own.
target_include_directories(client_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/.. ${PROJECT_SOURCE_DIR}/clients/cpp/src)
target_link_libraries(client_tests PRIVATE armplan_client armplan_test_support PkgConfig::CPPHTTPLIB OpenSSL::SSL OpenSSL::Crypto Threads::Threads
                                           GTest::gtest_main)
armplan_planning_executable(client_tests)
armplan_warnings(client_tests)
gtest_discover_tests(client_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
# The end-to-end tests use armplan-server when this build has it and skip otherwise; no dependency
# on it, so that building the client's tests never builds the server.
if(TARGET armplan-server)
  target_compile_definitions(client_tests PRIVATE ARMPLAN_SERVER="$<TARGET_FILE:armplan-server>")
else()
  target_compile_definitions(client_tests PRIVATE ARMPLAN_SERVER="")
endif()
