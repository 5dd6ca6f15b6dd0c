# armplan_api: the JSON contract (request parsing and validation, response and error bodies, the
# error-code table). The only library that knows JSON; the server and the CLI both go through it.
add_library(armplan_api
  src/arm_json.cpp
  src/error.cpp
  src/json_read.cpp
  src/plan_json.cpp
  src/presets.cpp
  src/request.cpp
  src/request_write.cpp
  src/response.cpp
  src/service_bodies.cpp
  src/worker_meta.cpp)
target_include_directories(armplan_api PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(armplan_api PUBLIC armplan_solver nlohmann_json::nlohmann_json)
armplan_warnings(armplan_api)
