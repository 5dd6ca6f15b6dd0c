# The browser viewer end to end (issue #15): armplan-server on a free port, the page in Debian's
# headless chromium driven by playwright-core (tests/web/package-lock.json, installed by
# scripts/setup). Screenshots land in this build's tests/web/screenshots for a person to look at.
find_program(ARMPLAN_NODE NAMES node nodejs)
find_program(ARMPLAN_CHROMIUM NAMES chromium)
if(NOT ARMPLAN_NODE OR NOT ARMPLAN_CHROMIUM)
  message(WARNING "viewer test: node or chromium not on PATH (scripts/setup installs both); it will fail")
endif()
add_test(NAME web_viewer
         COMMAND ${ARMPLAN_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/viewer_test.mjs $<TARGET_FILE:armplan-server>
                 ${CMAKE_CURRENT_BINARY_DIR}/screenshots)
set_tests_properties(web_viewer PROPERTIES TIMEOUT 240 LABELS web
                     ENVIRONMENT "ARMPLAN_CHROMIUM=${ARMPLAN_CHROMIUM}")
