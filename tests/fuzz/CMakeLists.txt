# Fuzz targets for every reader of outside data (tests/fuzz/run.sh runs them). With
# BINPICK_FUZZ they are libFuzzer executables; without, a driver that replays the corpus.
# Either way each runs its corpus once as a ctest, so that every input that once crashed
# stays a test.
set(BINPICK_FUZZ_TARGETS cell_config step_state view_database discriminator_model json_files pcd)
foreach(name ${BINPICK_FUZZ_TARGETS})
  if(BINPICK_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set(args -runs=0 -rss_limit_mb=2048)
  else()
    add_executable(fuzz_${name} fuzz_${name}.cpp replay_main.cpp)
    set(args)
  endif()
  target_link_libraries(fuzz_${name} PRIVATE binpick::binpick)
  binpick_set_warnings(fuzz_${name})
  add_test(NAME fuzz_${name}_corpus COMMAND fuzz_${name} ${args} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
endforeach()

add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE binpick::binpick)
binpick_set_warnings(fuzz_make_seeds)
