add_executable(kkt_tests ldl_test.cpp ipopt_ldl_test.cpp)
target_link_libraries(kkt_tests PRIVATE armplan_kkt armplan_solver armplan_test_support Eigen3::Eigen Threads::Threads
                                        GTest::gtest_main ${CMAKE_DL_LIBS})
target_compile_definitions(kkt_tests PRIVATE ARMPLAN_HSL_PATH="$<TARGET_FILE:hsl>")
armplan_planning_executable(kkt_tests)
armplan_warnings(kkt_tests)
gtest_discover_tests(kkt_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

# Deliberately without armplan_use_hsl: Ipopt cannot find libhsl.so from this one.
add_executable(kkt_unavailable_tests unavailable_test.cpp)
target_link_libraries(kkt_unavailable_tests PRIVATE armplan_solver armplan_test_support GTest::gtest_main ${CMAKE_DL_LIBS})
armplan_warnings(kkt_unavailable_tests)
gtest_discover_tests(kkt_unavailable_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Against the test build of libhsl.so that fails every factorisation: the fallback to MUMPS.
add_executable(kkt_fallback_tests fallback_test.cpp)
target_link_libraries(kkt_fallback_tests PRIVATE armplan_solver armplan_test_support GTest::gtest_main ${CMAKE_DL_LIBS})
armplan_planning_executable(kkt_fallback_tests hsl_failing)
armplan_warnings(kkt_fallback_tests)
gtest_discover_tests(kkt_fallback_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The analysis' leaf rows (inequality rows with their slacks): the routines directly, no Ipopt.
add_executable(kkt_leaf_tests leaf_rows_test.cpp)
target_link_libraries(kkt_leaf_tests PRIVATE armplan_kkt GTest::gtest_main)
armplan_warnings(kkt_leaf_tests)
gtest_discover_tests(kkt_leaf_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# libhsl.so through its exported entry points, loaded as Ipopt loads it (no Ipopt): what a
# factorisation that did not fit leaves for the solve. Small, so that it builds quickly under the
# sanitizers, which are what tell a read past the arrays.
add_executable(kkt_entry_tests hsl_entry_test.cpp)
target_link_libraries(kkt_entry_tests PRIVATE GTest::gtest_main ${CMAKE_DL_LIBS})
target_compile_definitions(kkt_entry_tests PRIVATE ARMPLAN_HSL_PATH="$<TARGET_FILE:hsl>")
add_dependencies(kkt_entry_tests hsl)
armplan_warnings(kkt_entry_tests)
gtest_discover_tests(kkt_entry_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
