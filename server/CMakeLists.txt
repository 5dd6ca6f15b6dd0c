find_package(spdlog REQUIRED)

# openapi.yaml is compiled in, so that GET /openapi.yaml serves exactly the contract this build has.
file(READ ${PROJECT_SOURCE_DIR}/openapi.yaml ARMPLAN_OPENAPI_YAML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/openapi.yaml)
configure_file(src/openapi_embed.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_embed.cpp @ONLY)

add_library(armplan_server_core STATIC
  src/frame.cpp
  src/metrics.cpp
  src/config.cpp
  src/log.cpp
  src/worker_pool.cpp
  src/http_connection.cpp
  src/http_server.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/openapi_embed.cpp)
target_include_directories(armplan_server_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armplan_server_core PUBLIC armplan_api PkgConfig::CPPHTTPLIB spdlog::spdlog Threads::Threads)
armplan_warnings(armplan_server_core)

add_executable(armplan-worker src/worker_main.cpp)
target_link_libraries(armplan-worker PRIVATE armplan_server_core)
armplan_planning_executable(armplan-worker)
armplan_warnings(armplan-worker)

add_executable(armplan-server src/main.cpp)
target_link_libraries(armplan-server PRIVATE armplan_server_core)
add_dependencies(armplan-server armplan-worker)
# Plans nothing itself (no Ipopt clocks), but reports whether its workers can use armplan_ldl.
armplan_use_hsl(armplan-server)
armplan_use_tcmalloc(armplan-server)
armplan_warnings(armplan-server)

# bin/armplan-server finds bin/armplan-worker beside itself; both find lib/libhsl.so.
install(TARGETS armplan-server armplan-worker RUNTIME DESTINATION bin COMPONENT runtime)
