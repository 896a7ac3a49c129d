# Four libraries, each a component of the installed package (find_package(binpick
# COMPONENTS io core eval sim)), each finding only its own dependencies there:
#   binpick::io    geometry and files: meshes, cell YAML, PCD, sequences, detections
#                  (assimp, yaml-cpp, nlohmann-json)
#   binpick::core  rendering, recognition, robot model, planning, the Picker (PCL, FLANN,
#                  OpenCV, Embree, urdfdom, KDL, FCL, OctoMap, zlib); needs binpick::io
#   binpick::eval  evaluation against ground truth and the PCL reference recognition
#                  (PCL recognition and registration); needs binpick::core
#   binpick::sim   the simulated cell (MuJoCo) and the experiments in it; needs binpick::core
# binpick::binpick is binpick::core (the name earlier releases had). Every public header
# needs Eigen and the standard library only.

# Shared by the four: the include paths, and src/ for the internal helpers (internal/:
# JSON, checksummed binary files, seeded random numbers, included as "internal/...").
function(binpick_library target export_name)
  add_library(${target} ${ARGN})
  add_library(binpick::${export_name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  binpick_set_warnings(${target})
endfunction()

binpick_library(binpick_io io
  params.cpp
  rigid_transform.cpp
  geometry/camera.cpp
  geometry/cell_geometry.cpp
  geometry/gripper.cpp
  geometry/object_model.cpp
  geometry/industrial_parts.cpp
  geometry/part_builders.cpp
  geometry/point_set.cpp
  geometry/polyhedron.cpp
  geometry/primitive.cpp
  geometry/profile_parts.cpp
  geometry/revolved_parts.cpp
  geometry/symmetry.cpp
  geometry/triangle_mesh.cpp
  io/atomic_file.cpp
  io/folder_lock.cpp
  io/cell_config.cpp
  io/detections_io.cpp
  io/input_limits.cpp
  io/lzf.cpp
  io/mesh_io.cpp
  io/pcd_format.cpp
  io/pcd_io.cpp
  io/scan_list.cpp
  io/sequence_io.cpp
)
target_include_directories(binpick_io PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(binpick_io PUBLIC cxx_std_17)
# Debian's PCL 1.13 is built as C++14, where its classes carry Eigen's own aligned operator
# new; in C++17 Eigen drops that operator, so a PCL object made inside PCL and deleted here (or
# the other way round) went through two allocators (AddressSanitizer: alloc-dealloc-mismatch
# in pcl::PapazovHV). PCL 1.14's own CMake config sets this for its C++17 users (PCL PR 5793).
# On the lowest library, so that every binpick target and user agrees on it.
target_compile_definitions(binpick_io PUBLIC EIGEN_HAS_CXX17_OVERALIGN=0)
target_link_libraries(binpick_io
  PUBLIC Eigen3::Eigen
  PRIVATE assimp::assimp yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)
configure_file(${PROJECT_SOURCE_DIR}/include/binpick/version.hpp.in ${PROJECT_BINARY_DIR}/include/binpick/version.hpp @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/include/binpick/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/binpick)

binpick_library(binpick_core core
  perception/bin_crop.cpp
  perception/cvfh_crh_icp_estimator.cpp
  perception/global_descriptors.cpp
  perception/incremental_recognizer.cpp
  perception/nearest_neighbors.cpp
  perception/point_to_point_icp.cpp
  perception/ppf_matcher.cpp
  perception/roll_alignment.cpp
  perception/segment_refinement.cpp
  perception/segmentation.cpp
  perception/segmenters.cpp
  perception/segmentation_agreement.cpp
  perception/unchanged_segments.cpp
  perception/view_coverage.cpp
  perception/view_database.cpp
  planning/grasp.cpp
  planning/drag_planning.cpp
  planning/grasp_selection.cpp
  planning/occupancy_map.cpp
  planning/reveal_prediction.cpp
  planning/swept_volume.cpp
  planning/swept_volume_discriminator.cpp
  planning/training_set.cpp
  planning/view_planner.cpp
  pipeline/cell.cpp
  pipeline/cell_setup.cpp
  pipeline/pick_step.cpp
  pipeline/picker.cpp
  pipeline/serve.cpp
  pipeline/step_picture.cpp
  pipeline/top_view.cpp
  pipeline/step_state.cpp
  pipeline/view_planning.cpp
  pipeline/write_png.cpp
  render/depth_camera.cpp
  render/ray_caster.cpp
  robot/robot_model.cpp
  robot/srdf.cpp
  robot/urdf_gripper.cpp
)
target_link_libraries(binpick_core
  PUBLIC binpick_io
  PRIVATE pcl_common pcl_features pcl_filters pcl_search pcl_kdtree pcl_segmentation pcl_sample_consensus flann::flann_cpp opencv_core opencv_imgproc opencv_ml ZLIB::ZLIB PkgConfig::LZ4 embree
          nlohmann_json::nlohmann_json ${urdfdom_LIBRARIES} ${orocos_kdl_LIBRARIES} fcl ${OCTOMAP_LIBRARIES} PkgConfig::TINYXML Threads::Threads)
add_library(binpick::binpick ALIAS binpick_core)

# binpick::eval: recognition and grasp prediction measured against ground truth, and the
# PCL reference recognition (PCL's recognition and registration modules) they are compared with.
binpick_library(binpick_eval eval
  eval/curve_picture.cpp
  eval/discriminator_evaluation.cpp
  eval/pcl_reference_estimator.cpp
  eval/pose_metrics.cpp
  eval/sequence_evaluation.cpp
)
target_link_libraries(binpick_eval
  PUBLIC binpick_core
  PRIVATE pcl_common pcl_features pcl_filters pcl_search pcl_kdtree pcl_registration pcl_recognition flann::flann_cpp
          opencv_core opencv_imgproc nlohmann_json::nlohmann_json Threads::Threads)
# GCC 12 reports a false -Warray-bounds inside PCL's SVD registration header (Eigen SSE loads).
set_source_files_properties(eval/pcl_reference_estimator.cpp PROPERTIES COMPILE_OPTIONS $<$<CXX_COMPILER_ID:GNU>:-Wno-array-bounds>)

install(TARGETS binpick_io EXPORT binpickIoTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS binpick_core EXPORT binpickCoreTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS binpick_eval EXPORT binpickEvalTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})

# binpick::sim: the simulated bin cell (MuJoCo) and the experiments run in it. Two modules:
# sim, the world (piles, picks, pushes; the scene the sensor sees), below harness (grasp
# trials, recorded sequences, the closed picking loop and its learning curve), which runs the
# pipeline in that world.
if(BINPICK_WITH_SIM)
  binpick_library(binpick_sim sim
    sim/bin_physics.cpp
    sim/cell_scene.cpp
    harness/picking.cpp
    harness/planned_views.cpp
    harness/sequence.cpp
  )
  target_link_libraries(binpick_sim PUBLIC binpick_core PRIVATE mujoco::mujoco nlohmann_json::nlohmann_json)
  install(TARGETS binpick_sim EXPORT binpickSimTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
