find_package(spdlog REQUIRED)

# The browser viewer (server/web, served at / and /viewer/): its modules and three.js bundled by
# esbuild (both from npm, pinned by server/web/package-lock.json and installed by scripts/setup),
# then compiled in with the page, its style and the request examples; and openapi.yaml, so that
# GET /openapi.yaml serves exactly the contract this build has.
set(web ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(web_out ${CMAKE_CURRENT_BINARY_DIR}/web)
set(esbuild ${web}/node_modules/esbuild/bin/esbuild)
if(NOT EXISTS ${esbuild} OR NOT EXISTS ${web}/node_modules/three/package.json)
  message(FATAL_ERROR "the viewer's npm packages are missing from server/web/node_modules: run scripts/setup")
endif()
file(GLOB web_modules CONFIGURE_DEPENDS ${web}/src/*.js)
add_custom_command(OUTPUT ${web_out}/viewer.js
  COMMAND ${esbuild} ${web}/src/main.js --bundle --minify --format=esm --target=es2020 --log-level=warning
          --outfile=${web_out}/viewer.js
  DEPENDS ${web_modules} ${web}/package-lock.json
  WORKING_DIRECTORY ${web}
  COMMENT "Bundling the viewer (esbuild)"
  VERBATIM)
file(GLOB example_requests CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/*.json)
set(asset_lines "/=${web}/index.html\n/viewer/viewer.css=${web}/viewer.css\n/viewer/viewer.js=${web_out}/viewer.js\n")
set(example_names "")
foreach(example IN LISTS example_requests)
  get_filename_component(name ${example} NAME_WE)
  string(APPEND asset_lines "/viewer/examples/${name}.json=${example}\n")
  list(APPEND example_names "\"${name}\"")
endforeach()
list(JOIN example_names ", " example_names)
file(CONFIGURE OUTPUT ${web_out}/examples.json CONTENT "[${example_names}]\n" @ONLY)
string(APPEND asset_lines "/viewer/examples.json=${web_out}/examples.json\n/openapi.yaml=${PROJECT_SOURCE_DIR}/openapi.yaml\n")
file(CONFIGURE OUTPUT ${web_out}/assets.list CONTENT "${asset_lines}" @ONLY)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp -DLIST=${web_out}/assets.list
          -P ${web}/embed_assets.cmake
  DEPENDS ${web}/embed_assets.cmake ${web}/index.html ${web}/viewer.css ${web_out}/viewer.js ${example_requests}
          ${PROJECT_SOURCE_DIR}/openapi.yaml ${web_out}/assets.list
  COMMENT "Embedding the viewer's files"
  VERBATIM)

add_library(armplan_server_core STATIC
  src/frame.cpp
  src/metrics.cpp
  src/config.cpp
  src/log.cpp
  src/worker_pool.cpp
  src/http_connection.cpp
  src/http_server.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/web_assets.cpp)
target_include_directories(armplan_server_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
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
