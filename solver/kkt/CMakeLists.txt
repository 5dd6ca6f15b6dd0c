# armplan's KKT solver for Ipopt (issue #4): our sparse symmetric-indefinite LDL' (static core,
# reused by the tests) and libhsl.so, which exports MA27's Fortran entry points for Ipopt 3.11's
# linear-solver loader (linear_solver=ma27). No HSL code: the names are Ipopt's calling convention.
add_library(armplan_kkt STATIC src/ordering.cpp src/ldl.cpp src/ma27.cpp)
target_include_directories(armplan_kkt PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_compile_features(armplan_kkt PUBLIC cxx_std_17)
set_target_properties(armplan_kkt PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
armplan_warnings(armplan_kkt)

# Ipopt dlopen()s exactly "libhsl.so": no SONAME version, one directory for it in the build tree.
add_library(hsl SHARED src/hsl_entry.cpp)
set_target_properties(hsl PROPERTIES OUTPUT_NAME hsl
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_link_libraries(hsl PRIVATE armplan_kkt)
# Only the five entry points leave the library; references inside it bind inside it.
target_link_options(hsl PRIVATE "LINKER:--exclude-libs,ALL" "LINKER:--no-undefined" "LINKER:-Bsymbolic")
armplan_warnings(hsl)

# Tests only: the same library with every factorisation failing (INFO(1) = -10, fatal to Ipopt), in
# a directory of its own, so that the planner's fallback to MUMPS runs through a real Ipopt.
add_library(hsl_failing SHARED EXCLUDE_FROM_ALL src/hsl_entry.cpp)
set_target_properties(hsl_failing PROPERTIES OUTPUT_NAME hsl
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib-failing)
target_compile_definitions(hsl_failing PRIVATE ARMPLAN_KKT_FAIL_EVERY_FACTORISATION)
target_link_libraries(hsl_failing PRIVATE armplan_kkt)
target_link_options(hsl_failing PRIVATE "LINKER:--exclude-libs,ALL" "LINKER:--no-undefined" "LINKER:-Bsymbolic")
armplan_warnings(hsl_failing)

# libhsl.so for an executable (armplan_ldl is the default linear solver): Ipopt's loader (inside
# libipopt) finds it through the executable's DT_RPATH -- not DT_RUNPATH, which a dlopen() from a
# library does not search -- so link with --disable-new-dtags and an rpath to the build tree's
# library directory. Installed (and in the container image), libhsl.so goes to a directory on the
# system library path instead. Without the library a plan uses MUMPS and says so.
function(armplan_use_hsl target)
  set(library hsl)
  if(ARGC GREATER 1)
    set(library ${ARGV1})  # hsl_failing, for the fallback tests
  endif()
  add_dependencies(${target} ${library})
  target_link_options(${target} PRIVATE "LINKER:--disable-new-dtags" "LINKER:-rpath,$<TARGET_FILE_DIR:${library}>")
endfunction()

# What an executable that plans opts into, each a process-wide choice the libraries leave to it:
# libhsl.so (above), tcmalloc (top-level CMakeLists.txt) and Ipopt's cheap clocks
# (solver/src/ipopt_clocks.cpp). An optional second argument names the libhsl.so variant.
function(armplan_planning_executable target)
  armplan_use_hsl(${ARGV})
  armplan_use_tcmalloc(${target})
  target_link_libraries(${target} PRIVATE armplan_fast_ipopt_clocks)
endfunction()

include(GNUInstallDirs)
install(TARGETS hsl LIBRARY DESTINATION lib COMPONENT runtime)
