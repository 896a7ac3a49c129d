#pragma once
/// @file
/// The library's components configured from a cell file: recognition settings, the grasp set,
/// the swept volume and the grasp selector. The CLI and the simulated loop share these.

#include <optional>
#include <string>
#include <vector>

#include "binpick/io/cell_config.hpp"
#include "binpick/perception/cvfh_crh_icp_estimator.hpp"
#include "binpick/perception/incremental_recognizer.hpp"
#include "binpick/planning/grasp_selection.hpp"

namespace binpick::pipeline {

/// Reads a cell file (io::load_cell_config) and, when its robot's URDF has fingers that move
/// below the tool link (robot::find_urdf_gripper), takes the gripper from them: the finger
/// dimensions, the opening range and the finger joints, so that grasp planning, the swept
/// volume and the simulated fingers match the URDF. The file's gripper block, where it gives
/// dimensions, must agree with the URDF's within `tolerance`.
/// @throws InputError naming the field: a tool frame that does not fit the fingers
///         (robot.tool_link), a gripper dimension that disagrees (gripper.FIELD), or any error
///         of load_cell_config() and robot_placement()
io::CellConfig load_cell(const std::filesystem::path& path, double tolerance = 0.003);

/// The view database of the cell's object, rendered (ViewDatabase::from_mesh) with the cell's
/// sensor intrinsics and the distances scaled to the object, on `threads` threads (0: all
/// cores; the same database for any count).
/// @throws InputError for an object mesh that cannot be read
perception::ViewDatabase cell_views(const io::CellConfig& cell, int threads = 2);

/// Segmentation, Algorithm 1 and reuse settings for the cell's object (its view database):
/// segmentation scaled to the object's size and the sensor's noise and pixel at the bin bottom
/// (perception::scaled_to_object), then what the cell's recognition block sets (a given
/// segmenter name overrides the cell's); the ViewCoverage cell from the sensor's focal length.
perception::IncrementalParams recognition_params(const io::CellConfig& cell, const perception::ViewDatabase& views,
                                                 const std::optional<std::string>& segmenter = std::nullopt);

/// The estimator's settings for the cell's object (its view database's diameter): the cell's
/// acceptance threshold, distances scaled to the object and the sensor's depth noise at the
/// bin bottom (perception::scaled_to_object).
perception::EstimatorParams estimator_params(const io::CellConfig& cell, double object_diameter, int threads);

/// The cell's grasps of its object (object.grasps), or antipodal grasps of the part's mesh
/// (GraspSampler::antipodal with its default AntipodalParams: up to 32, seed 1; `sampler`
/// holds the mesh).
/// @throws InputError when the mesh gives none for this gripper
std::vector<planning::Grasp> grasp_set(const io::CellConfig& cell, const planning::GraspSampler& sampler);

/// Gives each object lying near a bin wall its wall grasps (GraspSampler::wall_grasps of the
/// part, with the cell's gripper) as its own grasps; objects on `threads` threads (0: all cores), the same
/// grasps for any count.
void add_wall_grasps(const io::CellConfig& cell, const planning::GraspSampler& sampler, std::vector<planning::DetectedObject>& objects,
                     int threads = 1);

/// The object's surface every 3 mm (object frame): the points the swept volume leaves out
/// around a target, and its height in the pile.
std::vector<Eigen::Vector3f> grasp_model_points(const geometry::ObjectModel& object);

/// The grasp selector of the cell (its robot, bin, table, gripper and grasp_selection block);
/// the swept-volume grid is the model's, or the default one. `robot`: the cell's robot when
/// already loaded (e.g. a ViewPlanner's), else loaded from the cell.
/// @throws InputError when the cell has no robot block
planning::GraspSelector grasp_selector(const io::CellConfig& cell, std::optional<planning::SweptVolumeDiscriminator> model,
                                       int threads = 2, const planning::RobotPlacement* robot = nullptr);

/// The points the swept volume counts: a world-frame cloud cropped to the bin, downsampled and
/// without the bin bottom (what segmentation starts from).
std::vector<Eigen::Vector3f> grasp_scene(const std::vector<Eigen::Vector3f>& points_world, const io::CellConfig& cell);

}  // namespace binpick::pipeline
