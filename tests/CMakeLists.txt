find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers (problem catalogue, plan checks) used by every module's tests.
add_library(armplan_test_support STATIC common/catalogue.cpp common/plan_checks.cpp)
target_include_directories(armplan_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(armplan_test_support PUBLIC armplan_solver GTest::gtest)
armplan_warnings(armplan_test_support)

foreach(module solver api cli)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
