# The deploy checks (issue #5): docker/ and deploy/k8s/ validated offline, with the npm packages
# pinned by tests/deploy/package-lock.json (scripts/setup runs npm ci) and Debian's docker-compose.
# Nothing here needs the network or a Docker engine. docker/check-image, which builds the image with
# buildah and runs it, is run by .ci/run after the tests (it downloads Debian packages, as root).
#
# Only in builds without sanitizers: the checks do not depend on the build type (they read files
# and ask the built server for its variables), so the sanitizer presets would only repeat them, and
# the image-layout check must see binaries like the image's (no sanitizer runtime libraries).
string(FIND "${CMAKE_CXX_FLAGS}" "-fsanitize" sanitized)
if(NOT sanitized EQUAL -1)
  message(STATUS "deploy tests: not in this build (sanitized; the release preset runs them)")
  return()
endif()

find_program(ARMPLAN_NODE NAMES node nodejs)
if(NOT ARMPLAN_NODE)
  message(WARNING "deploy tests: no node on PATH (scripts/setup installs Debian's nodejs); they will fail")
  set(ARMPLAN_NODE node)
endif()
set(dir ${CMAKE_CURRENT_SOURCE_DIR})

# The installed npm packages are the locked ones (else every check below would fail obscurely).
add_test(NAME deploy_node_modules COMMAND ${ARMPLAN_NODE} ${dir}/node_modules_check.mjs)
set_tests_properties(deploy_node_modules PROPERTIES FIXTURES_SETUP deploy_node_modules TIMEOUT 30 LABELS deploy)

add_test(NAME deploy_k8s_schemas COMMAND ${ARMPLAN_NODE} ${dir}/k8s_schemas.mjs $<TARGET_FILE:armplan-server>)
add_test(NAME deploy_compose COMMAND ${ARMPLAN_NODE} ${dir}/compose.mjs $<TARGET_FILE:armplan-server>)
add_test(NAME deploy_dockerfile_lint COMMAND ${ARMPLAN_NODE} ${dir}/dockerfile_lint.mjs)
# The image's layout and runtime libraries, on what this build installs (its runtime component).
add_test(NAME deploy_image_runtime_libs COMMAND ${ARMPLAN_NODE} ${dir}/runtime_libs.mjs ${CMAKE_BINARY_DIR})
set_tests_properties(deploy_k8s_schemas deploy_compose deploy_dockerfile_lint deploy_image_runtime_libs
                     PROPERTIES FIXTURES_REQUIRED deploy_node_modules TIMEOUT 120 LABELS deploy)
