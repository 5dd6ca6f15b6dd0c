# armplan: the command-line client. Plans in-process through armplan_api's plan_json(), so it answers
# exactly as the server will, or (--server URL) through armplan_client against an armplan-server.
add_executable(armplan main.cpp)
target_link_libraries(armplan PRIVATE armplan_api armplan_client armplan_plot)
target_compile_definitions(armplan PRIVATE ARMPLAN_VERSION="${armplan_VERSION}")
armplan_planning_executable(armplan)
armplan_warnings(armplan)
install(TARGETS armplan RUNTIME DESTINATION bin COMPONENT runtime)
