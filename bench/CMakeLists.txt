add_executable(armplan_bench planner_bench.cpp)
target_link_libraries(armplan_bench PRIVATE armplan_solver armplan_test_support benchmark::benchmark)
armplan_warnings(armplan_bench)

add_executable(armplan_starts_study starts_study.cpp)
target_link_libraries(armplan_starts_study PRIVATE armplan_solver armplan_test_support)
armplan_warnings(armplan_starts_study)

add_executable(armplan_load load_generator.cpp)
target_link_libraries(armplan_load PRIVATE PkgConfig::CPPHTTPLIB nlohmann_json::nlohmann_json Threads::Threads)
armplan_warnings(armplan_load)

add_executable(armplan_workers_study workers_study.cpp)
target_link_libraries(armplan_workers_study PRIVATE armplan_solver armplan_test_support Threads::Threads)
armplan_warnings(armplan_workers_study)

# The same problems with MUMPS, beside the default (armplan_ldl) figures, in the same run.
target_sources(armplan_bench PRIVATE mumps_bench.cpp)
foreach(planning armplan_bench armplan_starts_study armplan_workers_study)
  armplan_use_hsl(${planning})
endforeach()

