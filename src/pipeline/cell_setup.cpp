#include "binpick/pipeline/cell_setup.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "binpick/error.hpp"
#include "binpick/geometry/point_set.hpp"
#include "binpick/perception/segmentation.hpp"
#include "binpick/pipeline/view_planning.hpp"
#include "binpick/detail/parallel.hpp"

namespace binpick::pipeline {

namespace {

// The sensor's distance to the bin bottom [m].
double bin_distance(const Cell& cell) {
  return (cell.sensor.T_world_camera.translation() - cell.bin.T_world_bin.translation()).norm();
}

// The depth noise's standard deviation at the bin bottom [m] (0 without noise).
double bin_depth_sigma(const Cell& cell) {
  const auto& noise = cell.sensor.camera.noise;
  return noise.enabled ? geometry::axial_sigma(noise, bin_distance(cell)) : 0.0;
}

}  // namespace

perception::IncrementalParams recognition_params(const Cell& cell, const perception::ViewDatabase& views,
                                                 std::optional<perception::SegmenterType> segmenter) {
  perception::IncrementalParams p;
  p.segmentation = perception::scaled_to_object(p.segmentation, views.object_diameter(),
                                                geometry::oriented_extents(views.model_points()),
                                                bin_distance(cell) / cell.sensor.camera.intrinsics.fx, bin_depth_sigma(cell));
  perception::IncrementalParams::schema().overlay(cell.recognition, p, cell.given, "recognition.");
  if (segmenter) p.segmentation.type = *segmenter;
  p.merge.voxel_size = p.segmentation.voxel_size;
  p.coverage_cell = static_cast<float>(1.5 / cell.sensor.camera.intrinsics.fx);
  return p;
}

perception::ViewDatabase cell_views(const Cell& cell, int threads) {
  perception::ViewDatabaseParams params;
  params.intrinsics = cell.sensor.camera.intrinsics;
  params.num_threads = threads;
  const auto object = io::load_object_model(cell.object, cell.limits);
  return perception::ViewDatabase::from_object(object, perception::scaled_to_object(params, object.mesh));
}

perception::EstimatorParams estimator_params(const Cell& cell, double object_diameter, int threads) {
  perception::EstimatorParams p;
  p.num_threads = threads;
  // Point pairs sampled no finer than a pixel at the bin bottom.
  p.ppf.sampling = std::max(p.ppf.sampling, bin_distance(cell) / cell.sensor.camera.intrinsics.fx / object_diameter);
  p = perception::scaled_to_object(p, object_diameter, bin_depth_sigma(cell));
  perception::EstimatorParams::schema().overlay(cell.estimator, p, cell.given, "recognition.");
  return p;
}

std::vector<planning::Grasp> grasp_set(const Cell& cell, const planning::GraspSampler& sampler) {
  std::vector<planning::Grasp> grasps;
  for (std::size_t i = 0; i < cell.object.grasps.size(); ++i) {
    const auto& g = cell.object.grasps[i];
    grasps.push_back({planning::tool_pose(g.position, g.approach, g.closing, cell.source.string()), g.opening});
  }
  if (grasps.empty()) grasps = sampler.antipodal(cell.gripper.geometry);
  if (grasps.empty())
    throw InputError(cell.source.string(), "object.grasps", "none given, and the mesh has no antipodal grasp for this gripper");
  planning::validate_grasps(grasps, cell.gripper.geometry, cell.source.string());
  return grasps;
}

void add_wall_grasps(const Cell& cell, const planning::GraspSampler& sampler, std::vector<planning::DetectedObject>& objects,
                     int threads) {
  binpick::detail::parallel_for(static_cast<int>(objects.size()), threads, [&](int k) {
    auto& o = objects[static_cast<std::size_t>(k)];
    o.own_grasps = sampler.wall_grasps(cell.gripper.geometry, cell.bin, o.T_world_object);
  });
}

std::vector<Eigen::Vector3f> grasp_model_points(const geometry::ObjectModel& object) {
  std::vector<Eigen::Vector3f> points;
  for (const auto& p : object.mesh.surface_points(0.003)) points.push_back(p.cast<float>());
  return points;
}

planning::GraspSelector grasp_selector(const Cell& cell, std::optional<planning::SweptVolumeDiscriminator> model, int threads,
                                       const planning::RobotPlacement* robot) {
  planning::GraspSelectionParams p = cell.grasp_selection;
  p.num_threads = threads;
  const planning::SweptVolumeParams grid = model ? model->feature_params() : planning::SweptVolumeParams{};
  return planning::GraspSelector(robot ? *robot : robot_placement(cell), cell.bin, cell.table, planning::SweptVolume(cell.gripper.geometry, cell.bin, grid), p,
                                 std::move(model));
}

std::vector<Eigen::Vector3f> grasp_scene(const std::vector<Eigen::Vector3f>& points_world, const Cell& cell) {
  perception::SegmentationParams p;
  if (cell.given.count("recognition.voxel_size")) p.voxel_size = cell.recognition.segmentation.voxel_size;
  return perception::extract_object_points(points_world, cell.bin, p).points;
}

}  // namespace binpick::pipeline
