add_executable(binpick_cli
  binpick.cpp
  cli_common.cpp
  commands/bench.cpp
  commands/eval.cpp
  commands/parts.cpp
  commands/plan_view.cpp
  commands/recognize.cpp
  commands/serve.cpp
  commands/step.cpp
  commands/views.cpp
)
if(BINPICK_WITH_SIM)
  target_sources(binpick_cli PRIVATE commands/run.cpp commands/simulate.cpp commands/train.cpp)
endif()
set_target_properties(binpick_cli PROPERTIES OUTPUT_NAME binpick RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(binpick_cli PRIVATE binpick::binpick CLI11::CLI11)
if(BINPICK_WITH_SIM)
  target_link_libraries(binpick_cli PRIVATE binpick::sim)
  target_compile_definitions(binpick_cli PRIVATE BINPICK_WITH_SIM)
endif()
binpick_set_warnings(binpick_cli)
install(TARGETS binpick_cli EXPORT binpickTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
