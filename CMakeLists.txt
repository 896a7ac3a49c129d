cmake_minimum_required(VERSION 3.22)
project(binpick VERSION 0.1.0 DESCRIPTION "Iterative visual recognition for learning-based randomized bin-picking" LANGUAGES CXX)

option(BINPICK_WITH_SIM "Build binpick::sim (MuJoCo bin cell) and the simulate command" ON)
option(BINPICK_BUILD_TESTS "Build the GoogleTest suites" ON)
option(BINPICK_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
set(BINPICK_SANITIZE "" CACHE STRING "Build everything with these sanitizers (-fsanitize=): address,undefined or thread")
option(BINPICK_WITH_PYTHON "Build the Python package (pybind11; needs BINPICK_WITH_SIM)" ON)
option(BINPICK_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; with BINPICK_SANITIZE=address,undefined)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

find_program(BINPICK_CCACHE ccache)
if(BINPICK_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${BINPICK_CCACHE})
endif()

if(BINPICK_SANITIZE)
  add_compile_options(-fsanitize=${BINPICK_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${BINPICK_SANITIZE})
endif()
if(BINPICK_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "BINPICK_FUZZ needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for libFuzzer in everything it calls
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(BinpickWarnings)
include(BinpickDependencies)
include(GNUInstallDirs)

add_subdirectory(src)
add_subdirectory(tools)

if(BINPICK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BINPICK_WITH_PYTHON)
  if(NOT BINPICK_WITH_SIM)
    message(FATAL_ERROR "BINPICK_WITH_PYTHON needs BINPICK_WITH_SIM (binpick.simulate)")
  endif()
  add_subdirectory(python)
endif()

# --- install and package export ------------------------------------------------------
include(CMakePackageConfigHelpers)
install(DIRECTORY include/binpick DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
# One export file per component (binpick-io-targets.cmake, ...): the package config loads
# only those asked for, and finds only their dependencies.
install(EXPORT binpickIoTargets NAMESPACE binpick:: FILE binpick-io-targets.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/binpick)
install(EXPORT binpickCoreTargets NAMESPACE binpick:: FILE binpick-core-targets.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/binpick)
install(EXPORT binpickEvalTargets NAMESPACE binpick:: FILE binpick-eval-targets.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/binpick)
if(BINPICK_WITH_SIM)
  install(EXPORT binpickSimTargets NAMESPACE binpick:: FILE binpick-sim-targets.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/binpick)
endif()
configure_package_config_file(cmake/binpickConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/binpickConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/binpick)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/binpickConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/binpickConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/binpickConfigVersion.cmake
  cmake/binpick-mpi-workaround.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/binpick)
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/binpick)
