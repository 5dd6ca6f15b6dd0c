# A project of someone else's, built against an installed armplan (tests/package/consumer_test.sh):
# it sees armplan only through find_package, never this source tree.
cmake_minimum_required(VERSION 3.22)
project(armplan_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(armplan 0.1 REQUIRED)
add_executable(armplan_consumer main.cpp)
target_link_libraries(armplan_consumer PRIVATE armplan::api armplan::client armplan::plot armplan::fast_ipopt_clocks)
target_compile_options(armplan_consumer PRIVATE -Wall -Wextra)
# armplan_ldl is the installed libhsl.so, found through the rpath the package's helper sets.
armplan_use_hsl(armplan_consumer)
