find_package(GTest REQUIRED)
include(GoogleTest)

foreach(module solver kkt api plot cli server client contract scaleout deploy web package fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
