# The command line: `binpick` (the entry point, linked with nothing) executes the program that
# holds the command (command_table.hpp). Each program links only the libraries its commands
# use (--as-needed drops the others), so binpick-vision loads neither VTK nor MuJoCo.
add_executable(binpick_cli binpick.cpp)
set_target_properties(binpick_cli PROPERTIES OUTPUT_NAME binpick RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_include_directories(binpick_cli PRIVATE ${PROJECT_BINARY_DIR}/include)
binpick_set_warnings(binpick_cli)
install(TARGETS binpick_cli EXPORT binpickTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

add_library(binpick_cli_common STATIC cli_common.cpp program.cpp)
target_link_libraries(binpick_cli_common PUBLIC binpick::binpick CLI11::CLI11)
binpick_set_warnings(binpick_cli_common)

# binpick_program(NAME SOURCES...): binpick-NAME (target binpick_program_NAME), beside `binpick` in the build tree and in
# libexec/binpick when installed.
function(binpick_program name)
  add_executable(binpick_program_${name} programs/${name}.cpp ${ARGN})
  set_target_properties(binpick_program_${name} PROPERTIES OUTPUT_NAME binpick-${name} RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
  target_link_libraries(binpick_program_${name} PRIVATE binpick_cli_common)
  target_link_options(binpick_program_${name} PRIVATE -Wl,--as-needed)
  binpick_set_warnings(binpick_program_${name})
  add_dependencies(binpick_cli binpick_program_${name})
  install(TARGETS binpick_program_${name} RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR}/binpick)
endfunction()

# `binpick show`'s page and the three.js it inlines (third_party/three), as C++ strings.
set(show_assets ${CMAKE_CURRENT_SOURCE_DIR}/show/step_page.html ${PROJECT_SOURCE_DIR}/third_party/three/three.min.js)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/show_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/show_assets.cpp -DNAMESPACE=binpick::cli
          "-DNAMES=kStepPage;kThreeJs" "-DFILES=${show_assets}" -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${show_assets} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake VERBATIM)
binpick_program(vision commands/bench.cpp commands/cell.cpp commands/parts.cpp commands/plan_view.cpp commands/recognize.cpp
                commands/serve.cpp commands/show.cpp commands/step.cpp commands/views.cpp ${CMAKE_CURRENT_BINARY_DIR}/show_assets.cpp)
# (a page template and a minified script: ISO C++'s 64 KiB minimum for string literals is not a limit of GCC or Clang)
set_source_files_properties(${CMAKE_CURRENT_BINARY_DIR}/show_assets.cpp PROPERTIES COMPILE_OPTIONS "-Wno-overlength-strings")
binpick_program(eval commands/eval.cpp)
target_link_libraries(binpick_program_eval PRIVATE binpick::eval)
if(BINPICK_WITH_SIM)
  binpick_program(sim commands/run.cpp commands/simulate.cpp commands/train.cpp)
  target_link_libraries(binpick_program_sim PRIVATE binpick::sim binpick::eval)
  target_compile_definitions(binpick_program_sim PRIVATE BINPICK_WITH_SIM)
endif()
