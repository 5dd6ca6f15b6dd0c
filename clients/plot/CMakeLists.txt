# armplan_plot: plans drawn as SVG figures (armplan plot). Plain structs in (api's PlannedSetting and
# the solver's PlanResult), SVG text out; no JSON.
add_library(armplan_plot src/svg.cpp src/figures.cpp)
target_include_directories(armplan_plot PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(armplan_plot PUBLIC armplan_api armplan_solver)
armplan_warnings(armplan_plot)
