find_package(GTest REQUIRED)
include(GoogleTest)

# Paths the tests read, from a configured header rather than the working directory.
set(BINPICK_EXTERNAL_DATA_DEFAULT "${PROJECT_SOURCE_DIR}/../shared/data")
configure_file(test_paths.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/test_paths.hpp @ONLY)

function(binpick_add_test name)
  add_executable(${name} ${name}.cpp)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE binpick::binpick GTest::gtest_main ${ARGN})
  binpick_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

binpick_add_test(test_geometry assimp::assimp)
binpick_add_test(test_render)
binpick_add_test(test_io)
if(BINPICK_WITH_SIM)
  binpick_add_test(test_sim binpick::sim)
  binpick_add_test(test_sequence binpick::sim)
endif()
