# A tiny project that uses an installed binpick through find_package (built by the tests).
cmake_minimum_required(VERSION 3.22)
project(binpick_consumer LANGUAGES CXX)
find_package(binpick 0.1 REQUIRED)  # the core component (with io)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE binpick::binpick)
# README's C++ example, from its own file.
add_executable(picker_step ${CMAKE_CURRENT_SOURCE_DIR}/../../examples/picker_step.cpp)
target_link_libraries(picker_step PRIVATE binpick::binpick)
if(binpick_WITH_SIM)
  find_package(binpick 0.1 REQUIRED COMPONENTS sim)
  target_link_libraries(consumer PRIVATE binpick::sim)
  target_compile_definitions(consumer PRIVATE WITH_SIM)
endif()
