// io: cell YAML, PCD captures and labels, sequence JSON — round trips and every bad input.
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "../src/pipeline/write_png.hpp"
#include "binpick/error.hpp"
#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/io/atomic_file.hpp"
#include "binpick/geometry/sensor_profiles.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/io/detections_io.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/pipeline/cell.hpp"
#include "binpick/rigid_transform.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace bio = binpick::io;
using binpick::Pose;
using binpick::pipeline::read_cell;
using binpick::Vec3;

namespace {

const std::filesystem::path kDefaultCell = binpick::test::kDataDir / "cells" / "default.yaml";

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_text(const std::filesystem::path& p, const std::string& text) { std::ofstream(p) << text; }

// Replaces the first occurrence of `from` in the default cell and writes it to `dir/cell.yaml`.
std::filesystem::path edited_cell(const binpick::test::TempDir& dir, const std::string& from, const std::string& to) {
  std::string text = read_text(kDefaultCell);
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  // The robot's URDF is relative to the cell's folder: point at the bundled one.
  const std::string urdf = "urdf: ../robots/binpick_arm.urdf";
  if (const auto u = text.find(urdf); u != std::string::npos)
    text.replace(u, urdf.size(), "urdf: " + (binpick::test::kDataDir / "robots" / "binpick_arm.urdf").string());
  const auto path = dir.path() / "cell.yaml";
  write_text(path, text);
  return path;
}

// Expects load_cell_config to throw an InputError naming the file and `field`.
void expect_cell_error(const std::filesystem::path& path, const std::string& field) {
  try {
    read_cell(path);
    ADD_FAILURE() << "no error for field " << field;
  } catch (const binpick::InputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
}

Pose some_pose() {
  Pose T = Pose::Identity();
  T.rotate(Eigen::AngleAxisd(2.5, Vec3(0.3, -1, 0.2).normalized()));
  T.pretranslate(Vec3(0.1, -0.2, 0.9));
  return T;
}

}  // namespace

TEST(CellConfig, DefaultCellLoadsWithItsValues) {
  const auto cell = read_cell(kDefaultCell);
  EXPECT_TRUE(cell.bin.inner_size.isApprox(Vec3(0.40, 0.30, 0.15)));
  EXPECT_DOUBLE_EQ(cell.bin.wall_thickness, 0.01);
  EXPECT_EQ(cell.sensor.camera.intrinsics.width, 640);
  EXPECT_DOUBLE_EQ(cell.sensor.camera.noise.axial_b, 0.0019);
  // rpy_deg [180, 0, 0]: the optical axis looks straight down.
  EXPECT_TRUE((cell.sensor.T_world_camera.linear() * Vec3::UnitZ()).isApprox(-Vec3::UnitZ(), 1e-12));
  EXPECT_NEAR(cell.sensor.T_world_camera.translation().z(), 0.70, 1e-12);
  EXPECT_EQ(cell.object.part, "l_bracket");
  const auto model = bio::load_object_model(cell.object);
  EXPECT_TRUE(model.mesh.is_watertight());
  EXPECT_EQ(model.collision.size(), 2u);
}

// default.yaml's optional blocks say "the values shown are the defaults": they are the
// structs' defaults, but for what a line marks "(default ...)".
TEST(CellConfig, TheDefaultCellShowsTheDefaults) {
  const auto cell = read_cell(kDefaultCell);
  const binpick::pipeline::Cell defaults;
  const auto& g = defaults.grasp_selection;
  EXPECT_EQ(cell.grasp_selection.without_model, g.without_model);
  EXPECT_EQ(cell.grasp_selection.min_probability, g.min_probability);
  EXPECT_EQ(cell.grasp_selection.max_approach_deg, 75.0);  // "(default 60)"
  EXPECT_EQ(g.max_approach_deg, 60.0);
  EXPECT_EQ(cell.grasp_selection.weight_probability, g.weight_probability);
  EXPECT_EQ(cell.grasp_selection.weight_height, g.weight_height);
  EXPECT_EQ(cell.grasp_selection.weight_verticality, g.weight_verticality);
  EXPECT_EQ(cell.grasp_selection.weight_clearance, g.weight_clearance);
  const auto& r = defaults.recognition;
  EXPECT_EQ(cell.recognition.segmentation.type, r.segmentation.type);
  EXPECT_EQ(cell.estimator.hypotheses, defaults.estimator.hypotheses);
  EXPECT_EQ(cell.recognition.segmentation.keep_flat_parts, r.segmentation.keep_flat_parts);
  EXPECT_EQ(cell.estimator.min_inlier_ratio, defaults.estimator.min_inlier_ratio);
  EXPECT_EQ(cell.recognition.merge.min_distance, r.merge.min_distance);
  EXPECT_EQ(cell.recognition.merge.threshold, r.merge.threshold);
  EXPECT_EQ(cell.recognition.reuse_fraction, r.reuse_fraction);
  const auto& v = defaults.view_planning;
  EXPECT_EQ(cell.view_planning.faces, v.faces);
  EXPECT_EQ(cell.view_planning.distances, v.distances);
  EXPECT_EQ(cell.view_planning.rolls_deg, v.rolls_deg);
  EXPECT_EQ(cell.view_planning.neighbours, v.neighbours);
  EXPECT_EQ(cell.view_planning.neighbour_deg, v.neighbour_deg);
  EXPECT_EQ(cell.view_planning.min_object_share, v.min_object_share);
  EXPECT_EQ(cell.view_planning.switch_gain, v.switch_gain);
  EXPECT_EQ(cell.view_planning.switch_cells, v.switch_cells);
  EXPECT_EQ(cell.view_planning.min_height, v.min_height);
  EXPECT_EQ(cell.occupancy.resolution, defaults.occupancy.resolution);
  const bio::GripperConfig k;
  for (const auto& length : binpick::geometry::kGripperLengths)
    if (std::string(length.name) != "min_opening") {  // not in the file
      EXPECT_EQ(cell.gripper.geometry.*length.member, k.geometry.*length.member) << length.name;
    }
  EXPECT_EQ(cell.gripper.grip_force, k.grip_force);
  EXPECT_EQ(cell.gripper.closing_speed, k.closing_speed);
}

TEST(CellConfig, SaveLoadRoundTrip) {
  const binpick::test::TempDir dir;
  auto cell = read_cell(kDefaultCell);
  cell.sensor.T_world_camera = some_pose();
  cell.bin.T_world_bin = some_pose();
  cell.object.scale = 0.5;
  cell.recognition.segmentation.type = binpick::perception::SegmenterType::Euclidean;
  cell.estimator.hypotheses = binpick::perception::HypothesisSource::Ppf;
  cell.recognition.segmentation.cluster_tolerance = 0.008;
  cell.given.insert("recognition.cluster_tolerance");
  binpick::pipeline::save_cell(cell, dir.path() / "copy.yaml");
  const auto back = read_cell(dir.path() / "copy.yaml");
  EXPECT_TRUE(back.sensor.T_world_camera.isApprox(cell.sensor.T_world_camera, 1e-12));
  EXPECT_TRUE(back.bin.T_world_bin.isApprox(cell.bin.T_world_bin, 1e-12));
  EXPECT_TRUE(back.table.size.isApprox(cell.table.size));
  EXPECT_EQ(back.sensor.camera.intrinsics.height, cell.sensor.camera.intrinsics.height);
  EXPECT_DOUBLE_EQ(back.sensor.camera.noise.baseline, cell.sensor.camera.noise.baseline);
  EXPECT_EQ(back.object.part, "l_bracket");
  EXPECT_DOUBLE_EQ(back.object.scale, 0.5);
  EXPECT_EQ(back.recognition.segmentation.type, binpick::perception::SegmenterType::Euclidean);
  EXPECT_EQ(back.estimator.hypotheses, binpick::perception::HypothesisSource::Ppf);
  EXPECT_EQ(back.recognition.segmentation.cluster_tolerance, 0.008);
  EXPECT_TRUE(back.given.count("recognition.cluster_tolerance"));
  EXPECT_FALSE(back.given.count("recognition.voxel_size"));  // unset: derived from the object
  ASSERT_TRUE(back.robot.has_value());
  EXPECT_EQ(back.robot->urdf, cell.robot->urdf);
  EXPECT_TRUE(back.robot->T_world_base.isApprox(cell.robot->T_world_base, 1e-12));
  EXPECT_EQ(back.robot->sensor_link, "camera_link");
  EXPECT_EQ(back.robot->home_deg, cell.robot->home_deg);
  EXPECT_EQ(back.view_planning.distances, cell.view_planning.distances);
  EXPECT_EQ(back.view_planning.faces, 20);
  EXPECT_EQ(back.limits.max_points, cell.limits.max_points);
}

TEST(CellConfig, SensorModelGivesItsProfileWhichTheFieldsOverride) {
  // The default cell's sensor block replaced by a named model: its intrinsics, ranges and
  // noise; a noise field given overrides the profile's; the model and every artefact round trip.
  const binpick::test::TempDir dir;
  const std::string block = read_text(kDefaultCell);
  const auto from = block.find("  intrinsics:"), to = block.find("\nobject:");
  ASSERT_NE(from, std::string::npos);
  const std::string sensor = block.substr(from, to - from);
  const auto cell = read_cell(edited_cell(
      dir, sensor, "  model: time_of_flight\n  pose: {xyz: [0, 0, 0.70], rpy_deg: [180, 0, 0]}\n  noise: {multipath_bias: 0.004}\n"));
  const auto profile = binpick::geometry::sensor_profile("time_of_flight");
  EXPECT_EQ(cell.sensor.model, "time_of_flight");
  EXPECT_EQ(cell.sensor.camera.intrinsics.height, profile.intrinsics.height);
  EXPECT_EQ(cell.sensor.camera.min_range, profile.min_range);
  EXPECT_FALSE(cell.sensor.camera.noise.projector_shadow);
  EXPECT_EQ(cell.sensor.camera.noise.multipath_bias, 0.004);
  EXPECT_EQ(cell.sensor.camera.noise.flying_pixel_share, profile.noise.flying_pixel_share);
  binpick::pipeline::save_cell(cell, dir.path() / "again.yaml");
  const auto back = read_cell(dir.path() / "again.yaml");
  EXPECT_EQ(back.sensor.model, "time_of_flight");
  EXPECT_EQ(back.sensor.camera.noise.multipath_bias, 0.004);
  EXPECT_EQ(back.sensor.camera.noise.multipath_rays, profile.noise.multipath_rays);
  EXPECT_EQ(back.sensor.camera.noise.max_incidence_deg, profile.noise.max_incidence_deg);
  // Without a model, the intrinsics are required as before; an unknown model names the known ones.
  expect_cell_error(edited_cell(dir, sensor, "  pose: {xyz: [0, 0, 0.70], rpy_deg: [180, 0, 0]}\n"), "sensor.intrinsics");
  try {
    read_cell(edited_cell(dir, "  intrinsics:", "  model: lidar\n  intrinsics:"));
    ADD_FAILURE() << "no error";
  } catch (const binpick::InputError& e) {
    EXPECT_EQ(e.field(), "sensor.model");
    EXPECT_NE(std::string(e.what()).find("active_stereo"), std::string::npos) << e.what();
  }
  expect_cell_error(edited_cell(dir, "    projector_shadow: true", "    projector_shadow: true\n    max_incidence_deg: 120"),
                    "sensor.noise.max_incidence_deg");
  expect_cell_error(edited_cell(dir, "    projector_shadow: true", "    projector_shadow: true\n    multipath_rays: 0"),
                    "sensor.noise.multipath_rays");
}

TEST(CellConfig, LimitsBlock) {
  const binpick::test::TempDir dir;
  const auto cell = read_cell(edited_cell(
      dir, "format_version: 1", "format_version: 1\nlimits: {max_file_bytes: 1e6, max_points: 5000, max_triangles: 100}"));
  EXPECT_EQ(cell.limits.max_file_bytes, 1'000'000u);
  EXPECT_EQ(cell.limits.max_points, 5000u);
  EXPECT_EQ(cell.limits.max_triangles, 100u);
  expect_cell_error(edited_cell(dir, "format_version: 1", "format_version: 1\nlimits: {max_points: 2.5}"), "limits.max_points");
  expect_cell_error(edited_cell(dir, "format_version: 1", "format_version: 1\nlimits: {max_points: 0}"), "limits.max_points");
  expect_cell_error(edited_cell(dir, "format_version: 1", "format_version: 1\nlimits: {max_bytes: 10}"), "limits.max_bytes");
}

TEST(CellConfig, RobotAndViewPlanningBlocks) {
  const auto cell = read_cell(kDefaultCell);
  ASSERT_TRUE(cell.robot.has_value());
  EXPECT_TRUE(std::filesystem::is_regular_file(cell.robot->urdf));
  EXPECT_TRUE(cell.robot->urdf.is_absolute());
  EXPECT_TRUE(cell.robot->T_world_base.translation().isApprox(Vec3(0, -0.40, 0)));
  EXPECT_TRUE(cell.robot->T_world_base.linear().col(0).isApprox(Vec3(0, 1, 0), 1e-12));  // yaw 90 degrees
  EXPECT_EQ(cell.robot->tool_link, "tool_link");
  EXPECT_EQ(cell.robot->home_deg.size(), 8u);
  EXPECT_EQ(cell.view_planning.rolls_deg, std::vector<double>{0.0});
  EXPECT_DOUBLE_EQ(cell.occupancy.resolution, 0.01);
  EXPECT_DOUBLE_EQ(cell.view_planning.switch_gain, 0.2);
  EXPECT_EQ(cell.view_planning.switch_cells, 5);
  const binpick::test::TempDir dir;
  const std::string urdf = "urdf: " + (binpick::test::kDataDir / "robots" / "binpick_arm.urdf").string();
  expect_cell_error(edited_cell(dir, "urdf: ../robots/binpick_arm.urdf", "urdf: nowhere.urdf"), "robot.urdf");
  expect_cell_error(edited_cell(dir, "urdf: ../robots/binpick_arm.urdf", urdf + "\n  colour: red"), "robot.colour");
  expect_cell_error(edited_cell(dir, "packages: {}", "packages: {a: no_such_folder}"), "robot.packages.a");
  expect_cell_error(edited_cell(dir, "disabled_collisions: []", "disabled_collisions: [[a]]"), "robot.disabled_collisions[0]");
  expect_cell_error(edited_cell(dir, "faces: 20", "faces: 7"), "view_planning.faces");
  expect_cell_error(edited_cell(dir, "distances: [0.55, 0.65, 0.75]", "distances: []"), "view_planning.distances");
  expect_cell_error(edited_cell(dir, "occupancy_resolution: 0.01", "occupancy_resolution: 10"),
                    "view_planning.occupancy_resolution");
  expect_cell_error(edited_cell(dir, "switch_gain: 0.2", "switch_gain: -0.2"), "view_planning.switch_gain");
  expect_cell_error(edited_cell(dir, "switch_cells: 5", "switch_cells: -5"), "view_planning.switch_cells");
}

TEST(CellConfig, GripperGraspsAndGraspSelection) {
  const binpick::test::TempDir dir;
  const std::string grasps =
      "density: 2700\n  grasps:\n    - {position: [0, 0, 0.01], approach: [0, 0, -1], closing: [1, 0, 0], opening: 0.05}\n"
      "    - {position: [0.02, 0, 0], approach: [0, 0, -2], closing: [0, 3, 0], opening: 0.04}";
  const auto cell = read_cell(edited_cell(dir, "density: 2700", grasps));
  ASSERT_EQ(cell.object.grasps.size(), 2u);
  EXPECT_TRUE(cell.object.grasps[1].approach.isApprox(Vec3(0, 0, -1)));
  EXPECT_TRUE(cell.object.grasps[1].closing.isApprox(Vec3(0, 1, 0)));
  EXPECT_DOUBLE_EQ(cell.object.grasps[1].opening, 0.04);
  EXPECT_EQ(cell.gripper.finger_joints, (std::vector<std::string>{"left_finger_joint", "right_finger_joint"}));
  EXPECT_DOUBLE_EQ(cell.gripper.geometry.finger_thickness, 0.008);
  EXPECT_DOUBLE_EQ(cell.grasp_selection.weight_height, 0.5);
  // Round trip.
  auto changed = cell;
  changed.gripper.geometry.max_opening = 0.08;
  changed.grasp_selection.min_probability = 0.7;
  changed.grasp_selection.without_model = binpick::planning::ModelFreeRank::ClearFingersFirst;
  changed.view_planning.switch_gain = 0.35;
  changed.view_planning.switch_cells = 7;
  binpick::pipeline::save_cell(changed, dir.path() / "copy.yaml");
  const auto back = read_cell(dir.path() / "copy.yaml");
  ASSERT_EQ(back.object.grasps.size(), 2u);
  EXPECT_TRUE(back.object.grasps[0].position.isApprox(Vec3(0, 0, 0.01)));
  EXPECT_DOUBLE_EQ(back.gripper.geometry.max_opening, 0.08);
  EXPECT_EQ(back.gripper.finger_joints, cell.gripper.finger_joints);
  EXPECT_DOUBLE_EQ(back.grasp_selection.min_probability, 0.7);
  EXPECT_EQ(back.grasp_selection.without_model, binpick::planning::ModelFreeRank::ClearFingersFirst);
  EXPECT_DOUBLE_EQ(back.view_planning.switch_gain, 0.35);
  EXPECT_EQ(back.view_planning.switch_cells, 7);
  // A zero width, a width the gripper cannot open to, a closing along the approach.
  const auto one = [](const std::string& g) { return "density: 2700\n  grasps:\n    - " + g; };
  expect_cell_error(edited_cell(dir, "density: 2700", one("{position: [0, 0, 0], approach: [0, 0, -1], closing: [1, 0, 0], opening: 0}")),
                    "object.grasps[0].opening");
  expect_cell_error(edited_cell(dir, "density: 2700", one("{position: [0, 0, 0], approach: [0, 0, -1], closing: [1, 0, 0], opening: 0.3}")),
                    "object.grasps[0].opening");
  expect_cell_error(edited_cell(dir, "density: 2700", one("{position: [0, 0, 0], approach: [0, 0, -1], closing: [0, 0.1, 1], opening: 0.05}")),
                    "object.grasps[0].closing");
  expect_cell_error(edited_cell(dir, "finger_thickness: 0.008", "finger_thickness: -1"), "gripper.finger_thickness");
  expect_cell_error(edited_cell(dir, "finger_thickness: 0.008", "finger_thickness: 0.008\n  min_opening: 0.2"), "gripper.min_opening");
  expect_cell_error(edited_cell(dir, "grip_force: 25", "grip_force: 0"), "gripper.grip_force");
  expect_cell_error(edited_cell(dir, "closing_speed: 0.1", "closing_speed: .nan"), "gripper.closing_speed");
  expect_cell_error(edited_cell(dir, "grip_force: 25", "grip_forse: 25"), "gripper.grip_forse");
  expect_cell_error(edited_cell(dir, "min_probability: 0.5", "min_probability: 2"), "grasp_selection.min_probability");
  expect_cell_error(edited_cell(dir, "without_model: highest", "without_model: tallest"), "grasp_selection.without_model");
}

TEST(CellConfig, ScaledPartScalesMeshAndPrimitives) {
  auto cell = read_cell(kDefaultCell);
  const auto unit = bio::load_object_model(cell.object);
  cell.object.scale = 2.0;
  const auto big = bio::load_object_model(cell.object);
  EXPECT_NEAR(big.mesh.volume(), 8 * unit.mesh.volume(), 1e-12);
  EXPECT_TRUE(big.collision[0].size.isApprox(2 * unit.collision[0].size));
}

TEST(CellConfig, MeshObjectWithConvexDecomposition) {
  BINPICK_REQUIRE_REAL_DATA("objects/ycb/YcbPowerDrill/collision_vhacd.obj");
  const binpick::test::TempDir dir;
  const auto path = edited_cell(dir, "part: l_bracket",
                                "mesh: " + (external_path.parent_path() / "textured_simple_reoriented.obj").string() +
                                    "\n  collision_mesh: " + external_path.string());
  const auto model = bio::load_object_model(read_cell(path).object);
  EXPECT_GT(model.collision.size(), 3u);
  for (const auto& p : model.collision) EXPECT_EQ(p.shape, binpick::geometry::Primitive::Shape::ConvexHull);
}

// What loading an object notices is told (issue 42, item 7): a mesh that is not closed, a
// concave single mesh that the physics takes as its convex hull, a size that suggests units.
TEST(CellConfig, ObjectWarningsTellOpenMeshesConvexHullPhysicsAndUnits) {
  const binpick::test::TempDir dir;
  const auto has = [](const binpick::geometry::ObjectModel& m, const std::string& text) {
    for (const auto& w : m.warnings)
      if (w.find(text) != std::string::npos) return true;
    return false;
  };
  bio::ObjectConfig object;
  // A closed convex box: nothing to say.
  const auto box = binpick::geometry::box_mesh(Vec3(0.03, 0.02, 0.01));
  bio::save_stl(box, dir.path() / "box.stl");
  object.mesh = dir.path() / "box.stl";
  EXPECT_TRUE(bio::load_object_model(object).warnings.empty());
  // The same box in millimetres without object.scale.
  object.scale = 1000.0;
  const auto millimetres = bio::load_object_model(object);
  ASSERT_EQ(millimetres.warnings.size(), 1u);
  EXPECT_NE(millimetres.warnings[0].find("object.scale: the part measures 74.8"), std::string::npos) << millimetres.warnings[0];
  object.scale = 1.0;
  // The box without its top: open.
  auto open = box;
  open.triangles.resize(open.triangles.size() - 2);
  bio::save_stl(open, dir.path() / "open.stl");
  object.mesh = dir.path() / "open.stl";
  EXPECT_TRUE(has(bio::load_object_model(object), "open.stl: the mesh is not watertight"));
  // A concave single mesh (an L-bracket) gets convex-hull physics; with a collision mesh it
  // does not.
  bio::save_stl(binpick::geometry::make_part("l_bracket").mesh, dir.path() / "bracket.stl");
  object.mesh = dir.path() / "bracket.stl";
  const auto concave = bio::load_object_model(object);
  ASSERT_EQ(concave.warnings.size(), 1u);
  EXPECT_NE(concave.warnings[0].find("bracket.stl: concave, but simulated as its convex hull"), std::string::npos);
  EXPECT_NE(concave.warnings[0].find("object.collision_mesh"), std::string::npos);
  object.collision_mesh = dir.path() / "box.stl";
  EXPECT_TRUE(bio::load_object_model(object).warnings.empty());
}

TEST(CellConfig, BadInputsNameFileAndField) {
  const binpick::test::TempDir dir;
  expect_cell_error(dir.path() / "missing.yaml", "");
  write_text(dir.path() / "cell.yaml", "bin: [unclosed\n");
  expect_cell_error(dir.path() / "cell.yaml", "");
  expect_cell_error(edited_cell(dir, "format_version: 1", "format_version: 7"), "format_version");
  expect_cell_error(edited_cell(dir, "  wall_thickness: 0.01", "  wall_thikness: 0.01"), "bin.wall_thikness");
  expect_cell_error(edited_cell(dir, "  wall_thickness: 0.01\n", ""), "bin.wall_thickness");
  expect_cell_error(edited_cell(dir, "  wall_thickness: 0.01", "  wall_thickness: -0.01"), "bin.wall_thickness");
  expect_cell_error(edited_cell(dir, "[0.40, 0.30, 0.15]", "[0.40, .nan, 0.15]"), "bin.inner_size[1]");
  expect_cell_error(edited_cell(dir, "[0.40, 0.30, 0.15]", "[0.40, 0.30]"), "bin.inner_size");
  expect_cell_error(edited_cell(dir, "fx: 525.0", "fx: abc"), "sensor.intrinsics.fx");
  expect_cell_error(edited_cell(dir, "width: 640", "width: 0"), "sensor.intrinsics.width");
  expect_cell_error(edited_cell(dir, ", cy: 239.5}", "}"), "sensor.intrinsics.cy");  // all six without a model
  expect_cell_error(edited_cell(dir, "max_range: 2.0", "max_range: 0.2"), "sensor.max_range");
  expect_cell_error(edited_cell(dir, "rpy_deg: [180, 0, 0]", "rpy_deg: [180, 0]"), "sensor.pose.rpy_deg");
  expect_cell_error(edited_cell(dir, "baseline: 0.075", "baseline: -1"), "sensor.noise.baseline");
  expect_cell_error(edited_cell(dir, "part: l_bracket", "part: teapot"), "object.part");
  expect_cell_error(edited_cell(dir, "part: l_bracket", "mesh: nowhere.stl"), "object.mesh");
  expect_cell_error(edited_cell(dir, "part: l_bracket", "part: l_bracket\n  mesh: x.stl"), "object");
  expect_cell_error(edited_cell(dir, "  symmetric: false", "  symmetric: maybe"), "object.symmetric");
  expect_cell_error(edited_cell(dir, "  segmenter: region_growing", "  segmenter: watershed"), "recognition.segmenter");
  expect_cell_error(edited_cell(dir, "  hypotheses: cvfh+ppf", "  hypotheses: sift"), "recognition.hypotheses");
  expect_cell_error(edited_cell(dir, "  min_inlier_ratio: 0.7", "  min_inlier_ratio: 2"), "recognition.min_inlier_ratio");
  // A key given twice: yaml-cpp would keep one silently.
  expect_cell_error(edited_cell(dir, "  wall_thickness: 0.01", "  wall_thickness: 0.01\n  wall_thickness: 0.02"), "bin.wall_thickness");
}

// binpick's PNG encoder against OpenCV's decoder (the reference): every pixel, every channel.
TEST(Png, WhatBinpickWritesOpenCvReadsBack) {
  const binpick::test::TempDir dir;
  cv::Mat image(37, 53, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(256));
  image(cv::Rect(5, 5, 20, 10)).setTo(cv::Scalar(40, 180, 220));  // a flat patch deflate shrinks
  const auto path = dir.path() / "p.png";
  binpick::pipeline::detail::write_png(image, path);
  const cv::Mat back = cv::imread(path.string(), cv::IMREAD_COLOR);
  ASSERT_EQ(back.rows, image.rows);
  ASSERT_EQ(back.cols, image.cols);
  ASSERT_EQ(back.type(), CV_8UC3);
  EXPECT_EQ(cv::norm(back, image, cv::NORM_INF), 0.0);
  // A folder where the file should go: IoError naming it, nothing left behind.
  std::filesystem::create_directory(dir.path() / "taken.png");
  EXPECT_THROW(binpick::pipeline::detail::write_png(image, dir.path() / "taken.png"), binpick::IoError);
}

TEST(MeshIo, TriangleAndFileLimits) {
  const binpick::test::TempDir dir;
  binpick::geometry::TriangleMesh box;
  box.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  box.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};  // a tetrahedron
  bio::save_stl(box, dir.path() / "t.stl");
  bio::InputLimits limits;
  limits.max_triangles = 4;
  EXPECT_EQ(bio::load_mesh(dir.path() / "t.stl", 1.0, limits).triangles.size(), 4u);
  limits.max_triangles = 3;
  EXPECT_THROW(bio::load_mesh(dir.path() / "t.stl", 1.0, limits), binpick::InputError);
  limits = {};
  limits.max_file_bytes = 84 + 4 * 50 - 1;  // a binary STL: 84-byte header, 50 bytes per triangle
  EXPECT_THROW(bio::load_mesh(dir.path() / "t.stl", 1.0, limits), binpick::InputError);
}

TEST(SequenceIo, FrameTruthRoundTripAndErrors) {
  const binpick::test::TempDir dir;
  bio::FrameTruth t;
  t.frame = 3;
  t.cloud = "frame_003.pcd";
  t.labels = "frame_003_gt.pcd";
  t.T_world_camera = some_pose();
  t.picked_before = 5;
  t.pick_held = true;
  t.pick_touched = {1, 2};
  t.objects.push_back({7, some_pose().inverse(), 0.75, 1234});
  bio::ViewStats view;
  view.planned = true;
  view.occluded_cells = 40;
  view.revealed = 12;
  view.oracle = 15;
  view.rank_correlation = 0.5;
  view.candidates = {{0, 9, 8, 300}, {4, 14, 12, 250}};
  t.view = view;
  bio::save_frame_truth(t, dir.path() / "f.json");
  const auto back = bio::load_frame_truth(dir.path() / "f.json");
  ASSERT_TRUE(back.view.has_value());
  EXPECT_EQ(back.view->oracle, 15);
  ASSERT_EQ(back.view->candidates.size(), 2u);
  EXPECT_EQ(back.view->candidates[1].candidate, 4);
  EXPECT_EQ(back.view->candidates[1].predicted, 14);
  EXPECT_EQ(back.view->candidates[1].revealed, 12);
  EXPECT_EQ(back.view->candidates[1].object_cells, 250);
  EXPECT_EQ(back.frame, 3);
  EXPECT_EQ(back.picked_before, 5);
  EXPECT_EQ(back.pick_touched, t.pick_touched);
  ASSERT_EQ(back.objects.size(), 1u);
  EXPECT_TRUE(back.objects[0].T_world_object.isApprox(t.objects[0].T_world_object, 1e-12));
  EXPECT_DOUBLE_EQ(back.objects[0].visible_fraction, 0.75);

  std::string text = read_text(dir.path() / "f.json");
  auto expect_error = [&](const std::string& from, const std::string& to, const std::string& field) {
    std::string edited = text;
    const auto at = edited.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    edited.replace(at, from.size(), to);
    write_text(dir.path() / "bad.json", edited);
    try {
      bio::load_frame_truth(dir.path() / "bad.json");
      ADD_FAILURE() << field;
    } catch (const binpick::InputError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
  };
  expect_error("\"format_version\": 1", "\"format_version\": 2", "format_version");
  expect_error("\"frame\": 3,", "", "frame");
  expect_error("\"frame\": 3", "\"frame\": \"three\"", "frame");
  expect_error("\"visible_fraction\": 0.75", "\"visible_fraction\": \"x\"", "objects[0].visible_fraction");
  expect_error("\"object_cells\": 250", "\"object_cells\": \"many\"", "view.candidates[1].object_cells");
  expect_error("\"T_world_camera\": [", "\"T_world_camera\": [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], \"x\": [",
               "T_world_camera");
  write_text(dir.path() / "bad.json", "{ not json");
  EXPECT_THROW(bio::load_frame_truth(dir.path() / "bad.json"), binpick::InputError);
}

TEST(DetectionsIo, RoundTrip) {
  const binpick::test::TempDir dir;
  bio::DetectionsFile f;
  f.cloud = "frame_000.pcd";
  f.T_world_camera = some_pose();
  f.segments = 3;
  f.detections.push_back({2, some_pose().inverse(), 0.9, 0.9, 0.0012, 17, 0.0007, {some_pose(), some_pose().inverse()}});
  f.warnings.push_back("something odd");
  bio::save_detections(f, dir.path() / "d.json");
  const auto back = bio::load_detections(dir.path() / "d.json");
  EXPECT_EQ(back.segments, 3);
  ASSERT_EQ(back.detections.size(), 1u);
  EXPECT_EQ(back.detections[0].segment, 2);
  EXPECT_EQ(back.detections[0].view, 17);
  EXPECT_TRUE(back.detections[0].T_world_object.isApprox(f.detections[0].T_world_object, 1e-12));
  ASSERT_EQ(back.detections[0].alternatives.size(), 2u);
  EXPECT_TRUE(back.detections[0].alternatives[1].isApprox(some_pose().inverse(), 1e-12));
  EXPECT_EQ(back.detections[0].pose_sigma, 0.0007);
  EXPECT_EQ(back.warnings, f.warnings);
  write_text(dir.path() / "bad.json", R"({"format_version": 1, "cloud": "x", "segments": 1, "detections": []})");
  EXPECT_THROW(bio::load_detections(dir.path() / "bad.json"), binpick::InputError);  // no T_world_camera
  // An alternative that is not a rigid transform is named by its place.
  const std::string pose = "[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]";
  write_text(dir.path() / "bad.json", R"({"format_version": 1, "cloud": "x", "segments": 1, "T_world_camera": )" + pose +
                                          R"(, "detections": [{"segment": 0, "T_world_object": )" + pose +
                                          R"(, "score": 1, "inlier_ratio": 1, "rmse": 0, "view": 0, "alternatives": [)" + pose +
                                          R"(, [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]]}]})");
  try {
    bio::load_detections(dir.path() / "bad.json");
    ADD_FAILURE() << "no error";
  } catch (const binpick::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("detections[0].alternatives[1]"), std::string::npos) << e.what();
  }
}

TEST(AtomicFile, FileSystemFailuresAreIoErrorsAndLeaveTheTargetAsItWas) {
  // A target that is a folder holding a file: the rename fails (EISDIR), an IoError naming
  // it, not bad input; the folder and its file stay, and no temporary is left beside it.
  const binpick::test::TempDir dir;
  const auto target = dir.path() / "report.json";
  std::filesystem::create_directories(target);
  write_text(target / "kept.txt", "kept");
  bio::DetectionsFile f;
  f.cloud = "frame_000.pcd";
  try {
    bio::save_detections(f, target);
    ADD_FAILURE() << "no error";
  } catch (const binpick::IoError& e) {
    EXPECT_EQ(e.path(), target.string());
  }
  EXPECT_TRUE(std::filesystem::is_regular_file(target / "kept.txt"));
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path()), {}), 1) << "a temporary left behind";
  // A folder where a file should be created: an IoError too; a missing folder is bad input.
  EXPECT_THROW(bio::create_folder(target / "kept.txt" / "below"), binpick::IoError);
  EXPECT_THROW(bio::save_detections(f, dir.path() / "missing" / "d.json"), binpick::InputError);
}

TEST(CellConfig, BundledCellsLoad) {
  for (const auto& entry : std::filesystem::directory_iterator(binpick::test::kDataDir / "cells")) {
    SCOPED_TRACE(entry.path().string());
    const auto cell = binpick::io::load_cell_config(entry.path());
    EXPECT_GT(cell.bin.inner_size.minCoeff(), 0.05);
    // The sensor sees the whole bin bottom from above.
    EXPECT_GT(cell.sensor.T_world_camera.translation().z(), cell.bin.T_world_bin.translation().z() + cell.bin.inner_size.z());
  }
}

// Inputs the fuzz targets found (tests/fuzz/corpus/*/regression-*): each is an InputError
// naming the file, not an escaping third-party exception.
TEST(FuzzRegressions, ThirdPartyParserErrorsBecomeInputErrors) {
  const binpick::test::TempDir dir;
  const auto expect_input_error = [](const std::filesystem::path& path, const auto& load) {
    try {
      load(path);
      ADD_FAILURE() << path << " loaded";
    } catch (const binpick::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
  };
  // A JSON number too large for a double: nlohmann's out_of_range, not a parse_error.
  std::ofstream(dir.path() / "sequence.json") << "{\"format_version\": 0.02e69293217}";
  expect_input_error(dir.path() / "sequence.json", [](const auto& p) { binpick::io::load_sequence_info(p); });
  // A YAML map key that is a list.
  std::ofstream(dir.path() / "cell.yaml") << "format_version: 1\n[table]: 1\n";
  expect_input_error(dir.path() / "cell.yaml", [](const auto& p) { binpick::io::load_cell_config(p); });
  // A label PCD with a mangled header (PCL's reader throws std::out_of_range): the fuzz
  // input without its selector byte.
  std::ifstream in(binpick::test::kSourceDir / "tests/fuzz/corpus/pcd/regression-0c9b4a700deb", std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), {});
  ASSERT_GT(bytes.size(), 1u);
  std::ofstream(dir.path() / "labels.pcd", std::ios::binary) << bytes.substr(1);
  expect_input_error(dir.path() / "labels.pcd", [](const auto& p) { binpick::io::load_labels(p); });
  // A frame without its camera pose (nlohmann's out_of_range from at()).
  std::ofstream(dir.path() / "frame.json") << R"({"format_version": 1, "frame": 0, "cloud": "a", "labels": "b"})";
  expect_input_error(dir.path() / "frame.json", [](const auto& p) { binpick::io::load_frame_truth(p); });
  // An integer field holding 1e30 (nlohmann's cast from double to int is undefined there).
  std::ofstream(dir.path() / "frame2.json") << R"({"format_version": 1, "frame": 1e30, "cloud": "a", "labels": "b"})";
  try {
    binpick::io::load_frame_truth(dir.path() / "frame2.json");
    ADD_FAILURE() << "loaded";
  } catch (const binpick::InputError& e) {
    EXPECT_EQ(e.field(), "frame") << e.what();
  }
  // An optional field of the wrong type (nlohmann's type_error from value()).
  binpick::io::SequenceInfo info;
  info.frames = {"frame_000.json"};
  binpick::io::save_sequence_info(info, dir.path() / "sequence.json");
  std::string text = read_text(dir.path() / "sequence.json");
  text.replace(text.find("\"created_by\": \"\""), 16, "\"created_by\": 7");
  write_text(dir.path() / "sequence.json", text);
  expect_input_error(dir.path() / "sequence.json", [](const auto& p) { binpick::io::load_sequence_info(p); });
}

TEST(CellConfig, ZooPartSeedAndSymmetryOverride) {
  const binpick::test::TempDir dir;
  // A zoo part with drawn dimensions: the generator's part, its group found from the mesh.
  auto cell = read_cell(edited_cell(dir, "  part: l_bracket", "  part: hex_nut\n  seed: 7"));
  ASSERT_TRUE(cell.object.seed.has_value());
  EXPECT_EQ(*cell.object.seed, 7u);
  auto model = bio::load_object_model(cell.object);
  EXPECT_EQ(model.mesh.vertices, binpick::geometry::make_part("hex_nut", 7).mesh.vertices);
  EXPECT_EQ(model.symmetries.discrete.size(), 11u);
  // An override replaces it, and survives a save and load.
  cell = read_cell(edited_cell(
      dir, "  part: l_bracket",
      "  part: hex_nut\n  symmetries:\n    discrete: [[-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]]\n"
      "    continuous: [{axis: [0, 0, 2], offset: [0, 0, 0]}]"));
  model = bio::load_object_model(cell.object);
  ASSERT_EQ(model.symmetries.discrete.size(), 1u);
  EXPECT_TRUE(model.symmetries.discrete[0].linear().isApprox(Eigen::Vector3d(-1, -1, 1).asDiagonal().toDenseMatrix()));
  ASSERT_EQ(model.symmetries.continuous.size(), 1u);
  EXPECT_TRUE(model.symmetries.continuous[0].axis.isApprox(Vec3::UnitZ()));
  binpick::pipeline::save_cell(cell, dir.path() / "copy.yaml");
  const auto copy = read_cell(dir.path() / "copy.yaml");
  ASSERT_TRUE(copy.object.symmetries.has_value());
  EXPECT_TRUE(copy.object.symmetries->discrete[0].isApprox(model.symmetries.discrete[0]));
  // No symmetry at all is an override too.
  cell = read_cell(edited_cell(dir, "  part: l_bracket", "  part: hex_nut\n  symmetries: {discrete: [], continuous: []}"));
  EXPECT_TRUE(bio::load_object_model(cell.object).symmetries.empty());

  auto with = [&](const std::string& text) { return edited_cell(dir, "  part: l_bracket", "  part: hex_nut\n" + text); };
  expect_cell_error(with("  seed: -1"), "object.seed");
  expect_cell_error(with("  seed: 2.5"), "object.seed");
  expect_cell_error(with("  symmetries: {discrete: [[2, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]]}"),
                    "object.symmetries.discrete[0]");  // a scaling
  expect_cell_error(with("  symmetries: {discrete: [[-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]]}"),
                    "object.symmetries.discrete[0]");  // a mirror
  expect_cell_error(with("  symmetries: {discrete: [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0]]}"), "object.symmetries.discrete[0]");
  expect_cell_error(with("  symmetries: {discrete: [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 1]]}"),
                    "object.symmetries.discrete[0]");  // not a rigid transformation
  expect_cell_error(with("  symmetries: {continuous: [{axis: [0, 0, 0], offset: [0, 0, 0]}]}"),
                    "object.symmetries.continuous[0].axis");
  expect_cell_error(with("  symmetries: {continuous: [{axis: [0, 0, 1], offset: [0, 0, 0]}, {axis: [1, 0, 0], offset: [0, 0, 0]}]}"),
                    "object.symmetries.continuous");
  expect_cell_error(with("  symmetries: {turns: 6}"), "object.symmetries.turns");
}

TEST(RigidTransform, AControllersRoundedPoseIsReorthonormalizedAScaledOneRefused) {
  const binpick::Mat3 R = Eigen::AngleAxisd(0.7, binpick::Vec3(1, 2, 3).normalized()).toRotationMatrix();
  binpick::Mat4 m = binpick::Mat4::Identity();
  m.topLeftCorner<3, 3>() = R;
  m.topRightCorner<3, 1>() = binpick::Vec3(0.1, -0.2, 0.9);
  m(0, 1) += 2e-6, m(2, 0) -= 3e-6;  // float32 rounding and worse
  const binpick::Mat3 given = m.topLeftCorner<3, 3>();
  double deviation = -1;
  const binpick::Pose T = binpick::rigid_transform(m, "pose.json", "T_world_camera", &deviation);
  EXPECT_NEAR(deviation, (given.transpose() * given - binpick::Mat3::Identity()).norm(), 1e-15);
  EXPECT_GT(deviation, 1e-6);
  EXPECT_LT((T.linear().transpose() * T.linear() - binpick::Mat3::Identity()).norm(), 1e-12);
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
  // The nearest rotation (the polar factor): no farther from the given matrix than the true one.
  EXPECT_LE((T.linear() - given).norm(), (R - given).norm() + 1e-15);
  EXPECT_EQ(T.translation(), binpick::Vec3(0.1, -0.2, 0.9));
  const auto problem = [&](const binpick::Mat4& bad) {
    try {
      binpick::rigid_transform(bad, "pose.json", "T_world_camera");
    } catch (const binpick::InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("pose.json: T_world_camera: ", 0), 0u) << e.what();
      return e.problem();
    }
    return std::string("accepted");
  };
  binpick::Mat4 scaled = m;
  scaled.topLeftCorner<3, 3>() *= 1.001;
  EXPECT_NE(problem(scaled).find("0.0035 from orthonormal"), std::string::npos) << problem(scaled);
  binpick::Mat4 mirrored = m;
  mirrored.row(0) *= -1;
  EXPECT_NE(problem(mirrored).find("reflection"), std::string::npos);
  binpick::Mat4 projective = m;
  projective(3, 0) = 0.1;
  EXPECT_NE(problem(projective).find("last row"), std::string::npos);
  binpick::Mat4 nan = m;
  nan(1, 3) = std::nan("");
  EXPECT_NE(problem(nan).find("non-finite"), std::string::npos);
}
