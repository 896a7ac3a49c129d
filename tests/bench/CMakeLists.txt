find_package(benchmark REQUIRED)
add_executable(bench_cell bench_cell.cpp)
target_include_directories(bench_cell PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/..)
target_link_libraries(bench_cell PRIVATE binpick::binpick binpick::sim benchmark::benchmark)
binpick_set_warnings(bench_cell)

add_executable(bench_recognition bench_recognition.cpp)
target_include_directories(bench_recognition PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/..)
target_link_libraries(bench_recognition PRIVATE binpick::binpick benchmark::benchmark)
binpick_set_warnings(bench_recognition)

add_executable(bench_incremental bench_incremental.cpp)
target_link_libraries(bench_incremental PRIVATE binpick::binpick flann::flann_cpp PkgConfig::LZ4 benchmark::benchmark)
binpick_set_warnings(bench_incremental)

add_executable(bench_planning bench_planning.cpp)
target_include_directories(bench_planning PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/..)
target_link_libraries(bench_planning PRIVATE binpick::binpick benchmark::benchmark)
binpick_set_warnings(bench_planning)

add_executable(bench_grasping bench_grasping.cpp)
target_include_directories(bench_grasping PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/..)
target_link_libraries(bench_grasping PRIVATE binpick::binpick benchmark::benchmark)
binpick_set_warnings(bench_grasping)
