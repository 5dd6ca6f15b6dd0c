add_executable(solver_tests
  kinematics_test.cpp
  collision_test.cpp
  self_collision_test.cpp
  catalogue_test.cpp
  planner_test.cpp
  property_test.cpp
  screening_test.cpp
  ipopt_clocks_test.cpp
  presets_test.cpp
  urdf_test.cpp)
# collision_test.cpp checks the NLP's derivatives, an internal of the solver library.
target_include_directories(solver_tests PRIVATE ${PROJECT_SOURCE_DIR}/solver/src)
target_compile_definitions(solver_tests PRIVATE ARMPLAN_SOURCE_DIR="${armplan_SOURCE_DIR}")
target_link_libraries(solver_tests PRIVATE armplan_solver armplan_test_support PkgConfig::IPOPT GTest::gtest_main)
armplan_planning_executable(solver_tests)
armplan_warnings(solver_tests)
gtest_discover_tests(solver_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
