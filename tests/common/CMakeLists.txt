# Shared test helpers (problem catalogue, plan checks) used by every module's tests and the benchmarks.
add_library(armplan_test_support STATIC catalogue.cpp plan_checks.cpp)
target_include_directories(armplan_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(armplan_test_support PUBLIC armplan_solver)
armplan_warnings(armplan_test_support)
