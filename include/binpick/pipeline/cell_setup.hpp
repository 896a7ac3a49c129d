#pragma once
/// @file
/// The library's components configured from a cell file: recognition settings, the grasp set,
/// the swept volume and the grasp selector. The CLI and the simulated loop share these.

#include <optional>
#include <string>
#include <vector>

#include "binpick/perception/cvfh_crh_icp_estimator.hpp"
#include "binpick/pipeline/cell.hpp"
#include "binpick/perception/incremental_recognizer.hpp"
#include "binpick/planning/grasp_selection.hpp"

namespace binpick::pipeline {

/// The view database of the cell's object, rendered (ViewDatabase::from_mesh) with the cell's
/// sensor intrinsics and the distances scaled to the object, on `threads` threads (0: all
/// cores; the same database for any count).
/// @throws InputError for an object mesh that cannot be read
perception::ViewDatabase cell_views(const Cell& cell, int threads = 2);

/// Segmentation, Algorithm 1 and reuse settings for the cell's object (its view database):
/// segmentation scaled to the object's size and the sensor's noise and pixel at the bin bottom
/// (perception::scaled_to_object), then what the cell's recognition block sets (a given
/// segmenter name overrides the cell's); the ViewCoverage cell from the sensor's focal length.
perception::IncrementalParams recognition_params(const Cell& cell, const perception::ViewDatabase& views,
                                                 std::optional<perception::SegmenterType> segmenter = std::nullopt);

/// The estimator's settings for the cell's object (its view database's diameter): the cell's
/// acceptance threshold, distances scaled to the object and the sensor's depth noise at the
/// bin bottom (perception::scaled_to_object).
perception::EstimatorParams estimator_params(const Cell& cell, double object_diameter, int threads);

/// The cell's grasps of its object (object.grasps), or antipodal grasps of the part's mesh
/// (GraspSampler::antipodal with its default AntipodalParams: up to 32, seed 1; `sampler`
/// holds the mesh).
/// @throws InputError when the mesh gives none for this gripper
std::vector<planning::Grasp> grasp_set(const Cell& cell, const planning::GraspSampler& sampler);

/// Gives each object lying near a bin wall its wall grasps (GraspSampler::wall_grasps of the
/// part, with the cell's gripper) as its own grasps; objects on `threads` threads (0: all cores), the same
/// grasps for any count.
void add_wall_grasps(const Cell& cell, const planning::GraspSampler& sampler, std::vector<planning::DetectedObject>& objects,
                     int threads = 1);

/// The object's surface every 3 mm (object frame): the points the swept volume leaves out
/// around a target, and its height in the pile.
std::vector<Eigen::Vector3f> grasp_model_points(const geometry::ObjectModel& object);

/// The grasp selector of the cell (its robot, bin, table, gripper and grasp_selection block);
/// the swept-volume grid is the model's, or the default one. `robot`: the cell's robot when
/// already loaded (e.g. a ViewPlanner's), else loaded from the cell.
/// @throws InputError when the cell has no robot block
planning::GraspSelector grasp_selector(const Cell& cell, std::optional<planning::SweptVolumeDiscriminator> model,
                                       int threads = 2, const planning::RobotPlacement* robot = nullptr);

/// The points the swept volume counts: a world-frame cloud cropped to the bin, downsampled and
/// without the bin bottom (what segmentation starts from).
std::vector<Eigen::Vector3f> grasp_scene(const std::vector<Eigen::Vector3f>& points_world, const Cell& cell);

}  // namespace binpick::pipeline
