# The installed libraries as another project uses them (issue #16): find_package(armplan) from an
# installed tree, a program built with it, planning the seed. Release builds without sanitizers
# only: a sanitized library would need the consumer to link the sanitizer runtimes too.
string(FIND "${CMAKE_CXX_FLAGS}" "-fsanitize" sanitized)
if(NOT sanitized EQUAL -1)
  message(STATUS "package test: not in this build (sanitized; the release preset runs it)")
  return()
endif()
add_test(NAME package_consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/consumer)
# It compiles a program itself: run alone, so as not to time the other tests' plans against it.
set_tests_properties(package_consumer PROPERTIES TIMEOUT 600 LABELS package RUN_SERIAL TRUE)
