# armplan_client: the C++ client of armplan-server (POST /v1/plan with retries, backoff and request
# ids). cpp-httplib comes from Debian's libcpp-httplib-dev, a compiled library whose pkg-config file
# carries the feature macros (OpenSSL, zlib, brotli) its ABI was built with: they must match, so the
# pkg-config target is used rather than the bare header.

# OpenSSL::SSL (found at the top level): the bounded stream reads https itself.
add_library(armplan_client src/client.cpp src/attempt_watch.cpp src/bounded_http.cpp)
target_include_directories(armplan_client PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(armplan_client PUBLIC armplan_api PRIVATE PkgConfig::CPPHTTPLIB OpenSSL::SSL Threads::Threads)
target_compile_definitions(armplan_client PRIVATE ARMPLAN_VERSION="${armplan_VERSION}")
armplan_warnings(armplan_client)

# Plans examples/seed-direct.json against a running server and prints a summary.
add_executable(armplan_client_example examples/plan_seed.cpp)
target_link_libraries(armplan_client_example PRIVATE armplan_client)
target_compile_definitions(armplan_client_example PRIVATE ARMPLAN_SOURCE_DIR="${armplan_SOURCE_DIR}")
armplan_warnings(armplan_client_example)
