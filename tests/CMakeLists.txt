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
binpick_add_test(test_symmetry binpick::eval)
binpick_add_test(test_render)
binpick_add_test(test_io opencv_imgcodecs)  # OpenCV's PNG decoder as the reference
binpick_add_test(test_pcd pcl_io)  # PCL's PCD reader and writer as the reference
binpick_add_test(test_perception pcl_features)  # PCL's CRH as the reference
binpick_add_test(test_zoo binpick::eval)
binpick_add_test(test_segmentation pcl_segmentation pcl_sample_consensus)  # real_scan.hpp: the table by PCL RANSAC
binpick_add_test(test_ppf binpick::eval)
binpick_add_test(test_estimator binpick::eval pcl_segmentation pcl_sample_consensus pcl_registration)
binpick_add_test(test_incremental pcl_segmentation pcl_sample_consensus opencv_imgcodecs)  # OpenCV's PNG decoder reads the pictures
binpick_add_test(test_robot)
binpick_add_test(test_robot_cells)
binpick_add_test(test_planning)
binpick_add_test(test_reveal_prediction)
binpick_add_test(test_point_access pcl_common)  # a PCL point type among the users' own
binpick_add_test(test_grasping binpick::eval nlohmann_json::nlohmann_json opencv_ml)  # OpenCV: the reference predictions
# GCC 12 reports a false -Warray-bounds inside PCL's SVD registration header (Eigen SSE loads).
target_compile_options(test_estimator PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds>)
if(BINPICK_WITH_SIM)
  binpick_add_test(test_sim binpick::sim nlohmann_json::nlohmann_json)
  binpick_add_test(test_sequence binpick::sim binpick::eval)
  binpick_add_test(test_cli nlohmann_json::nlohmann_json)
  target_compile_definitions(test_cli PRIVATE BINPICK_CLI="$<TARGET_FILE:binpick_cli>")
  add_dependencies(test_cli binpick_cli)
  binpick_add_test(test_faults nlohmann_json::nlohmann_json)
  target_compile_definitions(test_faults PRIVATE BINPICK_CLI="$<TARGET_FILE:binpick_cli>")
  add_dependencies(test_faults binpick_cli)
  # Trial collection as a 4-task Slurm array on a single-node Slurm the test starts (skipped,
  # with the reason, where Slurm is not installed or cannot start).
  add_test(NAME Slurm.FourShardsThroughSbatchAreTheUnshardedTrialsAndTrain
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_slurm_collection.sh $<TARGET_FILE:binpick_cli> ${PROJECT_SOURCE_DIR})
  set_tests_properties(Slurm.FourShardsThroughSbatchAreTheUnshardedTrialsAndTrain PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
endif()

# The installed package works for a downstream project (find_package(binpick)).
add_test(NAME consumer_project_builds_against_install
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(consumer_project_builds_against_install PROPERTIES TIMEOUT 600)

add_test(NAME Show.APageRenderedHeadlessDrawsTheStep
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/show/test_show_page.sh $<TARGET_FILE:binpick_cli> ${PROJECT_SOURCE_DIR})
set_tests_properties(Show.APageRenderedHeadlessDrawsTheStep PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)

add_test(NAME Docs.TheCellReferenceIsTheSchemas
  COMMAND ${CMAKE_COMMAND} -DBINPICK=$<TARGET_FILE:binpick_cli> -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/docs/cell_reference.cmake)
add_test(NAME Docs.TheLibraryPageHoldsTheExamplesAsTheirFilesDo
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/docs/library_examples.cmake)

# The house's rules: modules include only what docs/architecture.md lets them use; no function
# body over 80 lines.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME Docs.ModulesIncludeOnlyWhatTheyMayUse COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/docs/layering.py ${PROJECT_SOURCE_DIR})
add_test(NAME Docs.NoFunctionBodyOverEightyLines
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/docs/function_length.py ${PROJECT_SOURCE_DIR} 80)

add_subdirectory(fuzz)

if(BINPICK_BUILD_BENCHMARKS AND BINPICK_WITH_SIM)
  add_subdirectory(bench)
endif()
