cmake_minimum_required(VERSION 3.22)
project(armplan VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(ARMPLAN_WERROR "Treat warnings as errors on armplan's own targets" OFF)
option(ARMPLAN_BUILD_TESTS "Build the test suite" ON)
option(ARMPLAN_BUILD_BENCH "Build the benchmarks" ON)
option(ARMPLAN_TCMALLOC "Link planning executables with tcmalloc (off in the sanitizer presets)" ON)
option(ARMPLAN_FUZZ "Also build the libFuzzer targets of tests/fuzz (needs clang; the fuzz preset)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# Debian's cpp-httplib is a compiled library with a pkg-config file (no CMake package).
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
# libssl-dev (a dependency of libcpp-httplib-dev): the C++ client reads https through its own stream.
find_package(OpenSSL REQUIRED)
# URDF arms (solver/src/urdf_arm.cpp): Debian's urdfdom and the TinyXML it parses with.
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom tinyxml)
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

# Ipopt allocates and frees its small vectors and cached results at every iteration: with glibc's
# malloc that is a fifth of a warm MPC step's instructions. tcmalloc (Debian's libtcmalloc-minimal4)
# takes 14% off them (docs/performance.md). Linked by file name (the runtime package has no
# unversioned .so) and --no-as-needed, as nothing references it by symbol.
if(ARMPLAN_TCMALLOC)
  find_library(ARMPLAN_TCMALLOC_LIBRARY NAMES libtcmalloc_minimal.so.4 tcmalloc_minimal)
  if(NOT ARMPLAN_TCMALLOC_LIBRARY)
    message(FATAL_ERROR "tcmalloc not found: install Debian's libtcmalloc-minimal4 (scripts/setup does) or configure with -DARMPLAN_TCMALLOC=OFF")
  endif()
endif()
function(armplan_use_tcmalloc target)
  if(ARMPLAN_TCMALLOC)
    target_link_libraries(${target} PRIVATE "-Wl,--push-state,--no-as-needed" ${ARMPLAN_TCMALLOC_LIBRARY} "-Wl,--pop-state")
  endif()
endfunction()

add_subdirectory(solver)
add_subdirectory(solver/kkt)
add_subdirectory(api)
add_subdirectory(clients/cpp)
add_subdirectory(clients/plot)
add_subdirectory(clients/cli)
add_subdirectory(server)

# The libraries for other CMake projects (component "development"): find_package(armplan) and
# armplan::solver, ::kkt, ::api, ::client, ::plot, ::fast_ipopt_clocks (cmake/armplanConfig.cmake.in
# says what each is). tests/package builds a small project against an installed tree.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(armplan_libraries armplan_solver armplan_kkt armplan_api armplan_client armplan_plot armplan_fast_ipopt_clocks)
foreach(library IN LISTS armplan_libraries)
  string(REGEX REPLACE "^armplan_" "" name ${library})
  set_target_properties(${library} PROPERTIES EXPORT_NAME ${name})
endforeach()
install(TARGETS ${armplan_libraries} EXPORT armplanTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
        OBJECTS DESTINATION ${CMAKE_INSTALL_LIBDIR}/armplan-objects COMPONENT development
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY solver/include/ solver/kkt/include/ api/include/ clients/cpp/include/ clients/plot/include/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT development)
set(armplan_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/armplan)
install(EXPORT armplanTargets NAMESPACE armplan:: DESTINATION ${armplan_cmake_dir} COMPONENT development)
configure_package_config_file(cmake/armplanConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/armplanConfig.cmake
                              INSTALL_DESTINATION ${armplan_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/armplanConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/armplanConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/armplanConfigVersion.cmake
        DESTINATION ${armplan_cmake_dir} COMPONENT development)

if(ARMPLAN_BUILD_TESTS OR ARMPLAN_BUILD_BENCH)
  add_subdirectory(tests/common)
endif()
if(ARMPLAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(ARMPLAN_BUILD_BENCH)
  # Google Benchmark (Debian's libbenchmark-dev, in scripts/setup) only for bench/: a configure
  # without it builds everything else and says so.
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(WARNING "Google Benchmark not found: bench/ is not built (install libbenchmark-dev, or -DARMPLAN_BUILD_BENCH=OFF)")
  endif()
endif()
