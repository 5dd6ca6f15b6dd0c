add_library(armplan_solver STATIC
  src/kinematics.cpp
  src/arm.cpp
  src/chain_builder.cpp
  src/arm_presets.cpp
  src/urdf_arm.cpp
  src/collision.cpp
  src/clearance_rows.cpp
  src/problem.cpp
  src/trajectory.cpp
  src/initial_guess.cpp
  src/shooting_nlp.cpp
  src/planner.cpp
  src/ipopt_options.cpp
  src/ipopt_outcome.cpp
  src/linear_solver.cpp
  src/heap.cpp)
target_include_directories(armplan_solver PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(armplan_solver PUBLIC Eigen3::Eigen PRIVATE PkgConfig::IPOPT PkgConfig::URDFDOM ${CMAKE_DL_LIBS})
target_compile_features(armplan_solver PUBLIC cxx_std_17)
armplan_warnings(armplan_solver)

# Ipopt's process clocks replaced (src/ipopt_clocks.cpp): a process-wide change, so not part of the
# library. A program opts in by linking this object (armplan_planning_executable does), and then
# exports the definitions that libipopt resolves.
add_library(armplan_fast_ipopt_clocks OBJECT src/ipopt_clocks.cpp)
target_link_libraries(armplan_fast_ipopt_clocks PRIVATE PkgConfig::IPOPT)
armplan_warnings(armplan_fast_ipopt_clocks)
