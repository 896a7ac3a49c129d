# A project that needs only binpick's files (cells, captures): the io component, which must
# load without PCL, OpenCV or any other of the core's dependencies.
cmake_minimum_required(VERSION 3.22)
project(binpick_io_consumer LANGUAGES CXX)
find_package(binpick 0.1 REQUIRED COMPONENTS io)
if(TARGET binpick::core OR PCL_FOUND OR OpenCV_FOUND OR TARGET embree)
  message(FATAL_ERROR "find_package(binpick COMPONENTS io) loaded the core component or its dependencies")
endif()
add_executable(io_consumer main.cpp)
target_link_libraries(io_consumer PRIVATE binpick::io)
