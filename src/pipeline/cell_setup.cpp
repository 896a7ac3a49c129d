#include "binpick/pipeline/cell_setup.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "binpick/error.hpp"
#include "binpick/perception/segmentation.hpp"
#include "binpick/pipeline/view_planning.hpp"
#include "binpick/detail/parallel.hpp"

namespace binpick::pipeline {

namespace {

// The sensor's distance to the bin bottom [m].
double bin_distance(const io::CellConfig& cell) {
  return (cell.sensor.T_world_camera.translation() - cell.bin.T_world_bin.translation()).norm();
}

// The depth noise's standard deviation at the bin bottom [m] (0 without noise).
double bin_depth_sigma(const io::CellConfig& cell) {
  const auto& noise = cell.sensor.camera.noise;
  return noise.enabled ? geometry::axial_sigma(noise, bin_distance(cell)) : 0.0;
}

}  // namespace

perception::IncrementalParams recognition_params(const io::CellConfig& cell, const perception::ViewDatabase& views,
                                                 const std::optional<std::string>& segmenter) {
  const io::RecognitionConfig& r = cell.recognition;
  perception::IncrementalParams p;
  p.segmentation = perception::scaled_to_object(p.segmentation, views.object_diameter(),
                                                perception::oriented_extents(views.model_points()),
                                                bin_distance(cell) / cell.sensor.camera.intrinsics.fx, bin_depth_sigma(cell));
  p.segmentation.type = perception::segmenter_from_string(segmenter.value_or(r.segmenter));
  if (r.voxel_size) p.segmentation.voxel_size = *r.voxel_size;
  if (r.cluster_tolerance) p.segmentation.cluster_tolerance = *r.cluster_tolerance;
  p.segmentation.keep_flat_parts = r.keep_flat_parts;
  p.merge.min_distance = r.merge_min_distance;
  p.merge.threshold = r.merge_threshold;
  p.merge.voxel_size = p.segmentation.voxel_size;
  p.reuse_fraction = r.reuse_fraction;
  p.coverage_cell = static_cast<float>(1.5 / cell.sensor.camera.intrinsics.fx);
  return p;
}

perception::ViewDatabase cell_views(const io::CellConfig& cell, int threads) {
  perception::ViewDatabaseParams params;
  params.intrinsics = cell.sensor.camera.intrinsics;
  params.num_threads = threads;
  const auto object = io::load_object_model(cell.object, cell.limits);
  return perception::ViewDatabase::from_object(object, perception::scaled_to_object(params, object.mesh));
}

perception::EstimatorParams estimator_params(const io::CellConfig& cell, double object_diameter, int threads) {
  perception::EstimatorParams p;
  p.num_threads = threads;
  p.min_inlier_ratio = cell.recognition.min_inlier_ratio;
  p.hypotheses = perception::hypothesis_source_from_string(cell.recognition.hypotheses);
  // Point pairs sampled no finer than a pixel at the bin bottom.
  p.ppf.sampling = std::max(p.ppf.sampling, bin_distance(cell) / cell.sensor.camera.intrinsics.fx / object_diameter);
  return perception::scaled_to_object(p, object_diameter, bin_depth_sigma(cell));
}

io::CellConfig load_cell(const std::filesystem::path& path, double tolerance) {
  io::CellConfig cell = io::load_cell_config(path);
  if (!cell.robot) return cell;
  const auto placement = robot_placement(cell);
  const auto& gripper = placement.gripper;
  if (!gripper) return cell;
  auto& g = cell.gripper;
  if (g.geometry_in_file) {
    for (const auto& [field, member] : geometry::kGripperLengths) {
      const double given = g.geometry.*member, measured = gripper->geometry.*member;
      if (std::abs(given - measured) > tolerance)
        throw InputError(cell.source.string(), std::string("gripper.") + field,
                         std::to_string(given) + " m, but the URDF's fingers below " + cell.robot->tool_link + " measure " +
                             std::to_string(measured) + " m (leave the field out to take the URDF's)");
    }
  }
  g.geometry = gripper->geometry;
  g.finger_joints.clear();
  for (int j : gripper->finger_joints) g.finger_joints.push_back(placement.robot.joints()[static_cast<std::size_t>(j)].name);
  return cell;
}

std::vector<planning::Grasp> grasp_set(const io::CellConfig& cell, const planning::GraspSampler& sampler) {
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

void add_wall_grasps(const io::CellConfig& cell, const planning::GraspSampler& sampler, std::vector<planning::DetectedObject>& objects,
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

planning::GraspSelector grasp_selector(const io::CellConfig& cell, std::optional<planning::SweptVolumeDiscriminator> model, int threads,
                                       const planning::RobotPlacement* robot) {
  const auto& s = cell.grasp_selection;
  planning::GraspSelectionParams p;
  p.without_model = s.without_model == "clear_fingers_first" ? planning::ModelFreeRank::ClearFingersFirst : planning::ModelFreeRank::Highest;
  p.min_probability = s.min_probability;
  p.max_approach_deg = s.max_approach_deg;
  p.weight_probability = s.weight_probability;
  p.weight_height = s.weight_height;
  p.weight_verticality = s.weight_verticality;
  p.weight_clearance = s.weight_clearance;
  p.num_threads = threads;
  const planning::SweptVolumeParams grid = model ? model->feature_params() : planning::SweptVolumeParams{};
  return planning::GraspSelector(robot ? *robot : robot_placement(cell), cell.bin, cell.table, planning::SweptVolume(cell.gripper.geometry, cell.bin, grid), p,
                                 std::move(model));
}

std::vector<Eigen::Vector3f> grasp_scene(const std::vector<Eigen::Vector3f>& points_world, const io::CellConfig& cell) {
  perception::SegmentationParams p;
  if (cell.recognition.voxel_size) p.voxel_size = *cell.recognition.voxel_size;
  return perception::extract_object_points(points_world, cell.bin, p).points;
}

}  // namespace binpick::pipeline
