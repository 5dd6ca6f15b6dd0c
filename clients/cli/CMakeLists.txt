# armplan: the command-line client. Plans in-process through armplan_api's plan_json(), so it answers
# exactly as the server will.
add_executable(armplan main.cpp)
target_link_libraries(armplan PRIVATE armplan_api)
target_compile_definitions(armplan PRIVATE ARMPLAN_VERSION="${armplan_VERSION}")
armplan_warnings(armplan)
