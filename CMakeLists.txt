cmake_minimum_required(VERSION 3.22)
project(armplan VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ARMPLAN_WERROR "Treat warnings as errors on armplan's own targets" OFF)
option(ARMPLAN_BUILD_TESTS "Build the test suite" ON)
option(ARMPLAN_BUILD_BENCH "Build the benchmarks" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# Debian's cpp-httplib is a compiled library with a pkg-config file (no CMake package).
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)

# Warnings are applied per target (PRIVATE) so that third-party headers and
# flags never leak into consumers.
function(armplan_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
  if(ARMPLAN_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

add_subdirectory(solver)
add_subdirectory(solver/kkt)
add_subdirectory(api)
add_subdirectory(clients/cpp)
add_subdirectory(clients/cli)
add_subdirectory(server)

if(ARMPLAN_BUILD_TESTS OR ARMPLAN_BUILD_BENCH)
  add_subdirectory(tests/common)
endif()
if(ARMPLAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ARMPLAN_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
