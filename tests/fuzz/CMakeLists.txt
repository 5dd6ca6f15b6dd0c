# Fuzz targets (tests/fuzz/README.md). Every build replays the seeds and the kept crash inputs
# through each target (ctest fuzz_replay_*); with ARMPLAN_FUZZ (the fuzz preset, clang) the same
# targets are also built as libFuzzer binaries, which scripts/fuzz runs for a bounded time.
set(ARMPLAN_FUZZ_TARGETS plan_request http_request)
set(plan_request_libs armplan_api)
set(http_request_libs armplan_server_core)
foreach(target ${ARMPLAN_FUZZ_TARGETS})
  add_executable(fuzz_replay_${target} ${target}_fuzz.cpp replay_main.cpp)
  target_include_directories(fuzz_replay_${target} PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
  target_link_libraries(fuzz_replay_${target} PRIVATE ${${target}_libs})
  armplan_warnings(fuzz_replay_${target})
  add_test(NAME fuzz_replay_${target}
           COMMAND fuzz_replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${target}
                   ${CMAKE_CURRENT_SOURCE_DIR}/seeds/${target})
  if(ARMPLAN_FUZZ)
    add_executable(fuzz_${target} ${target}_fuzz.cpp)
    target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
    target_link_libraries(fuzz_${target} PRIVATE ${${target}_libs})
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
# The committed seeds are what make_seeds.py writes from today's examples and bad-input corpus.
add_test(NAME fuzz_seeds_current COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.py --check)
set_tests_properties(fuzz_seeds_current PROPERTIES SKIP_RETURN_CODE 77)  # the corpus's Python packages absent
