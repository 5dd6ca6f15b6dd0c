# Shared test helpers (problem catalogue, plan checks) used by every module's tests and the benchmarks.
add_library(armplan_test_support STATIC catalogue.cpp plan_checks.cpp)
target_include_directories(armplan_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(armplan_test_support PUBLIC armplan_solver)
armplan_warnings(armplan_test_support)

# The scale-out cluster (processes, nginx config) and its load (tests/scaleout), one library for
# the scale-out test and bench/'s armplan_scaleout.
add_library(armplan_scaleout_support STATIC ../scaleout/cluster.cpp ../scaleout/nginx_config.cpp ../scaleout/workload.cpp)
target_include_directories(armplan_scaleout_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(armplan_scaleout_support PUBLIC armplan_client armplan_test_support Threads::Threads)
armplan_warnings(armplan_scaleout_support)
