add_executable(armplan_bench planner_bench.cpp)
target_link_libraries(armplan_bench PRIVATE armplan_solver armplan_test_support benchmark::benchmark)
armplan_warnings(armplan_bench)

add_executable(armplan_starts_study starts_study.cpp)
target_link_libraries(armplan_starts_study PRIVATE armplan_solver armplan_test_support)
armplan_warnings(armplan_starts_study)

add_executable(armplan_load load_generator.cpp)
target_link_libraries(armplan_load PRIVATE PkgConfig::CPPHTTPLIB nlohmann_json::nlohmann_json Threads::Threads)
armplan_warnings(armplan_load)

add_executable(armplan_mumps_threads_probe mumps_threads_probe.cpp)
target_link_libraries(armplan_mumps_threads_probe PRIVATE armplan_solver armplan_test_support Threads::Threads)
armplan_warnings(armplan_mumps_threads_probe)

# Ipopt with armplan's LDL' (solver/kkt's libhsl.so) beside the MUMPS figures, in the same run.
target_sources(armplan_bench PRIVATE kkt_bench.cpp)
armplan_use_hsl(armplan_bench)
