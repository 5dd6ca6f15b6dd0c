add_executable(armplan_bench planner_bench.cpp)
target_link_libraries(armplan_bench PRIVATE armplan_solver armplan_test_support benchmark::benchmark)
armplan_warnings(armplan_bench)

# armplan's LDL' alone (no Ipopt) on KKT matrices with many inequality rows (bench/kkt_bench.cpp).
add_executable(armplan_kkt_bench kkt_bench.cpp)
target_link_libraries(armplan_kkt_bench PRIVATE armplan_kkt benchmark::benchmark)
target_include_directories(armplan_kkt_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # kkt/inequality_kkt.hpp
armplan_warnings(armplan_kkt_bench)

add_executable(armplan_starts_study starts_study.cpp)
target_link_libraries(armplan_starts_study PRIVATE armplan_solver armplan_test_support)
armplan_warnings(armplan_starts_study)

add_executable(armplan_mpc_study mpc_study.cpp)
target_link_libraries(armplan_mpc_study PRIVATE armplan_solver armplan_test_support)
armplan_warnings(armplan_mpc_study)

add_executable(armplan_load load_generator.cpp)
target_link_libraries(armplan_load PRIVATE PkgConfig::CPPHTTPLIB nlohmann_json::nlohmann_json Threads::Threads)
target_include_directories(armplan_load PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # common/percentile.hpp
armplan_warnings(armplan_load)

# The same exchange with a bare cpp-httplib service (no armplan code): the floor under armplan_load's edge.
add_executable(armplan_http_floor http_floor.cpp)
target_link_libraries(armplan_http_floor PRIVATE PkgConfig::CPPHTTPLIB Threads::Threads)
target_include_directories(armplan_http_floor PRIVATE ${PROJECT_SOURCE_DIR}/tests)  # common/percentile.hpp
armplan_warnings(armplan_http_floor)

add_executable(armplan_workers_study workers_study.cpp)
target_link_libraries(armplan_workers_study PRIVATE armplan_solver armplan_test_support Threads::Threads)
armplan_warnings(armplan_workers_study)

# The same problems with MUMPS, beside the default (armplan_ldl) figures, in the same run.
target_sources(armplan_bench PRIVATE mumps_bench.cpp)
foreach(planning armplan_bench armplan_starts_study armplan_mpc_study armplan_workers_study)
  armplan_planning_executable(${planning})
endforeach()

# N replicas behind nginx (docker/nginx.conf), the cluster and load of the scale-out test
# (tests/scaleout); bench/scaleout_table.sh runs it. It plans in-process to check every answer.
add_executable(armplan_scaleout scaleout_bench.cpp)
target_link_libraries(armplan_scaleout PRIVATE armplan_scaleout_support)
add_dependencies(armplan_scaleout armplan-server armplan-worker)
armplan_planning_executable(armplan_scaleout)
armplan_warnings(armplan_scaleout)
