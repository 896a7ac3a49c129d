// Segmentation against the renderer's ground-truth instance ids.
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "binpick/error.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/geometry/point_set.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/pipeline/cell.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/perception/segmentation.hpp"
#include "binpick/perception/segmentation_agreement.hpp"
#include "binpick/render/depth_camera.hpp"
#include "real_scan.hpp"
#include "test_paths.hpp"

namespace bp = binpick::perception;
namespace bg = binpick::geometry;
using binpick::Pose;
using binpick::Vec3;

namespace {

struct Scene {
  std::vector<Eigen::Vector3f> points_world;
  std::vector<int> ids;
  int objects = 0;
};

// `n` parts on a grid over the bin floor, separated by at least 2 cm, randomly turned (or,
// `lying_flat`, only about the vertical: on the face they were modelled on), rendered by the
// cell's sensor.
Scene separated_scene(const bg::TriangleMesh& mesh, int n, bool noise, unsigned seed, bool lying_flat = false) {
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  binpick::render::RayCaster scene;
  scene.add(cell.bin.mesh(), Pose::Identity(), binpick::kBackground);
  scene.add(cell.table.mesh(), Pose::Identity(), binpick::kBackground);
  const double spacing = mesh.diameter() + 0.02;
  const int columns = static_cast<int>(cell.bin.inner_size.x() / spacing);
  std::srand(seed);
  for (int i = 0; i < n; ++i) {
    Pose T = Pose::Identity();
    const Vec3 axis = lying_flat ? Vec3::UnitZ() : Vec3::Random().normalized();
    T.rotate(Eigen::AngleAxisd(6.28 * std::rand() / RAND_MAX, axis));
    const auto placed = mesh.transformed(T);
    const double lift = -placed.bounds().min().z() + (lying_flat ? 0.0001 : 0.002);  // resting, or just above
    T.pretranslate(Vec3((i % columns + 0.5) * spacing - cell.bin.inner_size.x() / 2 + 0.01,
                        (i / columns + 0.5) * spacing - cell.bin.inner_size.y() / 2 + 0.01, lift));
    scene.add(mesh, cell.bin.T_world_bin * T, i);
  }
  scene.commit();
  auto params = cell.sensor.camera;
  params.noise.enabled = noise;
  const auto frame = binpick::render::DepthCamera(params).render(scene, cell.sensor.T_world_camera, seed);
  Scene s;
  s.objects = n;
  s.ids = frame.ids;
  for (const auto& p : frame.points) s.points_world.push_back(cell.sensor.T_world_camera.cast<float>() * p);
  return s;
}

bg::Bin default_bin() { return binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml").bin; }

struct Case {
  std::string part;
  bp::SegmenterType type;
  bool noise;
};

}  // namespace

class SeparatedObjectsTest : public ::testing::TestWithParam<Case> {};

TEST_P(SeparatedObjectsTest, OneSegmentPerObject) {
  const auto& c = GetParam();
  const Scene scene = separated_scene(bg::make_part(c.part).mesh, 6, c.noise, 3);
  bp::SegmentationParams params;
  params.type = c.type;
  params.object_diameter = bg::make_part(c.part).mesh.diameter();
  const auto result = bp::segment_cloud(scene.points_world, default_bin(), params);
  ASSERT_EQ(result.segments.size(), static_cast<std::size_t>(scene.objects));
  // Every segment is one object, and every object is one segment.
  std::map<int, std::map<int, int>> votes;  // segment -> gt id -> pixels
  for (std::size_t i = 0; i < result.labels.size(); ++i)
    if (result.labels[i] >= 0) ++votes[result.labels[i]][scene.ids[i]];
  std::map<int, int> object_of_segment;
  for (const auto& [segment, ids] : votes) {
    int total = 0, best = 0, best_id = -100;
    for (const auto& [id, count] : ids) {
      total += count;
      if (count > best) best = count, best_id = id;
    }
    EXPECT_GE(best_id, 0) << "segment " << segment << " is mostly background";
    EXPECT_GT(best, 0.95 * total) << "segment " << segment << " mixes objects";
    object_of_segment[segment] = best_id;
  }
  std::set<int> objects;
  for (const auto& [segment, id] : object_of_segment) objects.insert(id);
  EXPECT_EQ(objects.size(), static_cast<std::size_t>(scene.objects));
  EXPECT_GT(result.bottom_points, 10000);
  // The fitted bottom is the bin's inner bottom (world z = 0.01, normal up).
  const Eigen::Vector3d bottom_centre = default_bin().T_world_bin.translation();
  EXPECT_GT(result.floor_world.z(), std::cos(1.0 * M_PI / 180.0));
  EXPECT_NEAR(result.floor_world.head<3>().dot(bottom_centre) + result.floor_world.w(), 0.0, 0.0015);
}

INSTANTIATE_TEST_SUITE_P(
    PartsAndSegmenters, SeparatedObjectsTest,
    ::testing::Values(Case{"l_bracket", bp::SegmenterType::Euclidean, false}, Case{"l_bracket", bp::SegmenterType::Euclidean, true},
                      Case{"hex_bolt", bp::SegmenterType::Euclidean, true}, Case{"pipe_elbow", bp::SegmenterType::Euclidean, true},
                      Case{"flanged_cylinder", bp::SegmenterType::Euclidean, true},
                      Case{"l_bracket", bp::SegmenterType::RegionGrowing, true},
                      Case{"hex_bolt", bp::SegmenterType::RegionGrowing, true},
                      Case{"l_bracket", bp::SegmenterType::Lccp, true}, Case{"hex_bolt", bp::SegmenterType::Lccp, true}),
    [](const ::testing::TestParamInfo<Case>& param_info) {
      const Case& c = param_info.param;
      return c.part + "_" + bp::to_string(c.type) + (c.noise ? "_noise" : "");
    });

// Two boxes side by side, leaning towards each other until their tops touch: one Euclidean
// cluster with a concave edge where they meet. LCCP cuts it; region growing (not asserted)
// grows across it under noise: its 1 cm normals turn smoothly through the valley.
TEST(Segmentation, TouchingBoxesAreSplitAtTheConcaveEdge) {
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  binpick::render::RayCaster scene;
  scene.add(cell.bin.mesh(), Pose::Identity(), binpick::kBackground);
  // Tilted 20 degrees towards each other: their tops meet at x = 0 in a 40-degree valley.
  const Vec3 half(0.03, 0.02, 0.015);
  for (const int side : {-1, 1}) {
    Pose T_bin_box(Eigen::Translation3d(side * 0.0333, 0.0, 0.025));
    T_bin_box.rotate(Eigen::AngleAxisd(-side * 20.0 * M_PI / 180.0, Vec3::UnitY()));
    scene.add(bg::box_mesh(half), cell.bin.T_world_bin * T_bin_box, side < 0 ? 0 : 1);
  }
  scene.commit();
  const auto frame = binpick::render::DepthCamera(cell.sensor.camera).render(scene, cell.sensor.T_world_camera, 5);
  std::vector<Eigen::Vector3f> points_world;
  for (const auto& p : frame.points) points_world.push_back(cell.sensor.T_world_camera.cast<float>() * p);
  for (const auto type : {bp::SegmenterType::Euclidean, bp::SegmenterType::Lccp}) {
    bp::SegmentationParams params;
    params.type = type;
    params.object_diameter = 2 * half.norm();
    const auto result = bp::segment_cloud(points_world, cell.bin, params);
    const auto agreement = bp::compare_with_truth(result.labels, frame.ids, {0, 1}, static_cast<int>(result.segments.size()));
    if (type == bp::SegmenterType::Euclidean) {
      EXPECT_EQ(result.segments.size(), 0u) << "the two boxes are one cluster, too large for one box";
      continue;
    }
    EXPECT_EQ(result.segments.size(), 2u) << bp::to_string(type);
    for (const auto& o : agreement.objects) {
      EXPECT_GE(o.share, 0.8) << bp::to_string(type) << ", box " << o.id;
      EXPECT_GE(o.purity, 0.95) << bp::to_string(type) << ", box " << o.id;
    }
  }
}

// Hand-counted: 10 points of object 7 (8 in segment 0, 2 in segment 1), 4 of object 9 (all in
// segment 1), 2 background points in segment 1, 3 points in no segment.
TEST(SegmentationAgreement, SharesAndPuritiesOfAHandCountedCase) {
  std::vector<int> truth, segment;
  const auto add = [&](int object, int s, int count) {
    for (int i = 0; i < count; ++i) truth.push_back(object), segment.push_back(s);
  };
  add(7, 0, 8);
  add(7, 1, 2);
  add(9, 1, 4);
  add(0, 1, 2);
  add(9, -1, 3);
  const auto a = bp::compare_with_truth(segment, truth, {7, 9}, 2);
  ASSERT_EQ(a.objects.size(), 2u);
  EXPECT_EQ(a.objects[0].points, 10);
  EXPECT_EQ(a.objects[0].segment, 0);
  EXPECT_DOUBLE_EQ(a.objects[0].share, 0.8);
  EXPECT_DOUBLE_EQ(a.objects[0].purity, 1.0);
  EXPECT_TRUE(a.objects[0].well_segmented());
  EXPECT_EQ(a.objects[1].points, 7);
  EXPECT_EQ(a.objects[1].segment, 1);
  EXPECT_DOUBLE_EQ(a.objects[1].share, 4.0 / 7.0);
  EXPECT_DOUBLE_EQ(a.objects[1].purity, 0.5);  // 4 of the segment's 8
  EXPECT_FALSE(a.objects[1].well_segmented());
  EXPECT_EQ(a.impure_segments, 1);
  EXPECT_EQ(a.well_segmented(), 1);
  EXPECT_THROW(bp::compare_with_truth({0}, {}, {7}, 1), binpick::InputError);
}

// mOSD (Richtsfeld et al.'s Object Segmentation Database as modified by PCL): 8 real Kinect
// frames of stacked, touching and occluding objects on a table, labelled per pixel. The table
// is the "bin bottom" (the dominant plane), the bin a 3 m region standing on it; no models, so
// no object size: every cluster is split, nothing merged or filtered by size.
namespace {

struct MosdScore {
  int objects = 0, well_segmented = 0;
};

MosdScore segment_mosd(bp::SegmenterType type, std::vector<std::string>* rows) {
  const auto dir = binpick::test::real_data("pcl/mOSD");
  MosdScore score;
  for (const char* name : {"test16", "test20", "test24", "test28", "test43", "test50", "test55", "test60"}) {
    const auto path = dir / (std::string(name) + ".pcd");
    const auto capture = binpick::io::load_capture(path);
    const auto truth = binpick::io::load_labels(path);
    std::vector<Eigen::Vector3f> points;
    for (const auto& p : capture.points) points.push_back(p);
    // Objects: labels of 20 and up (each disjoint part apart), at least 500 pixels.
    std::map<int, int> object_points;
    for (std::size_t i = 0; i < truth.size(); ++i)
      if (truth[i] >= 20 && points[i].allFinite()) ++object_points[truth[i]];
    std::vector<int> ids;
    for (const auto& [id, q] : object_points)
      if (q >= 500) ids.push_back(id);
    const auto table = binpick::test::dominant_plane(points);
    EXPECT_TRUE(table.found) << path;
    bp::SegmentationParams params;
    params.type = type;
    const auto region = binpick::test::region_on(table, table.inlier_centroid, Vec3(3.0, 3.0, 1.0));
    const auto result = bp::segment_cloud(points, region, params);
    const auto agreement = bp::compare_with_truth(result.labels, truth, ids, static_cast<int>(result.segments.size()));
    score.objects += static_cast<int>(ids.size());
    score.well_segmented += agreement.well_segmented();
    if (rows)
      rows->push_back(std::string(name) + ": " + std::to_string(agreement.well_segmented()) + " / " +
                      std::to_string(ids.size()) + " well segmented, " + std::to_string(result.segments.size()) + " segments");
  }
  return score;
}

}  // namespace

TEST(RealScan, MosdTouchingObjectsAreSplit) {
  BINPICK_REQUIRE_REAL_DATA("pcl/mOSD/test16.pcd");
  std::map<bp::SegmenterType, double> share;
  for (const auto type : {bp::SegmenterType::Euclidean, bp::SegmenterType::RegionGrowing, bp::SegmenterType::Lccp}) {
    std::vector<std::string> rows;
    const auto score = segment_mosd(type, &rows);
    share[type] = static_cast<double>(score.well_segmented) / score.objects;
    std::printf("mOSD %s: %d of %d objects well segmented (%.2f)\n", bp::to_string(type).c_str(), score.well_segmented,
                score.objects, share[type]);
    for (const auto& r : rows) std::printf("  %s\n", r.c_str());
  }
  // Measured: Euclidean 0.48, region growing 0.66, LCCP 0.68 (27, 37, 38 of 56).
  EXPECT_GE(share[bp::SegmenterType::RegionGrowing], share[bp::SegmenterType::Euclidean] + 0.1);
  EXPECT_GE(share[bp::SegmenterType::Lccp], share[bp::SegmenterType::Euclidean] + 0.1);
  EXPECT_GE(share[bp::SegmenterType::Lccp], 0.6);
}

// The default cell's sensor at the bin bottom: depth noise and one pixel's footprint [m].
constexpr double kBottomSigma = 0.0012 + 0.0019 * 0.29 * 0.29, kBottomPixel = 0.69 / 525.0;

bp::SegmentationParams scaled_to(const bg::TriangleMesh& mesh) {
  std::vector<Eigen::Vector3f> surface;
  for (const auto& p : mesh.surface_points(0.001)) surface.push_back(p.cast<float>());
  return bp::scaled_to_object({}, mesh.diameter(), binpick::geometry::oriented_extents(surface), kBottomPixel, kBottomSigma);
}

// The objects (ground-truth ids) that own most of one segment, with at least `share` of their
// own visible pixels in it.
std::set<int> objects_found(const Scene& scene, const bp::SegmentationResult& result, double share) {
  std::map<int, int> visible;
  std::map<int, std::map<int, int>> votes;  // segment -> gt id -> pixels
  for (std::size_t i = 0; i < scene.ids.size(); ++i) {
    if (scene.ids[i] >= 0) ++visible[scene.ids[i]];
    if (result.labels[i] >= 0) ++votes[result.labels[i]][scene.ids[i]];
  }
  std::set<int> found;
  for (const auto& [segment, ids] : votes) {
    const auto best = std::max_element(ids.begin(), ids.end(), [](auto& a, auto& b) { return a.second < b.second; });
    if (best->first >= 0 && best->second >= share * visible[best->first]) found.insert(best->first);
  }
  return found;
}

TEST(Segmentation, FlatPartsThinnerThanTheBottomsNoiseBandAreKept) {
  // A washer 2.5 mm and a plate 4 mm thick lying flat, and a thin sheet-metal channel (its web
  // on the bottom) under the sensor's noise (sigma 1.4 mm, band 4.1 mm): the plane band alone
  // swallows the parts, the flat-part test keeps each as one segment with most of its pixels.
  bg::UChannelParams channel;
  channel.thickness = 0.0016;
  channel.height = 0.012;
  Pose web_down = Pose::Identity();  // the profile's y (flanges) up
  web_down.rotate(Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));
  for (const auto& mesh : {bg::make_part("washer").mesh, bg::make_part("plate_with_holes").mesh,
                           bg::make_u_channel(channel).mesh.transformed(web_down)}) {
    SCOPED_TRACE(mesh.diameter());
    const Scene scene = separated_scene(mesh, 6, true, 7, true);
    auto params = scaled_to(mesh);
    ASSERT_TRUE(params.keep_flat_parts);
    EXPECT_NEAR(params.plane_distance, 3 * kBottomSigma, 1e-9);
    const auto kept = bp::segment_cloud(scene.points_world, default_bin(), params);
    EXPECT_EQ(kept.segments.size(), 6u);
    EXPECT_EQ(objects_found(scene, kept, 0.6).size(), 6u);
    params.keep_flat_parts = false;
    EXPECT_LE(objects_found(scene, bp::segment_cloud(scene.points_world, default_bin(), params), 0.6).size(), 2u);
  }
}

TEST(Segmentation, FlatPartsSideBySideAreSplitIntoPiecesOfTheObjectsSize) {
  // Three bolt flanges lying flat in a row, each touching the next: one cluster, one smooth
  // region, and no concave edge for LCCP. Without the split the size filter drops it whole;
  // with it every flange is one piece holding most of its pixels and little of its neighbour.
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  const auto mesh = bg::make_part("bolt_flange").mesh;
  const double radius = 0.5 * mesh.bounds().sizes().x();
  binpick::render::RayCaster scene;
  scene.add(cell.bin.mesh(), Pose::Identity(), binpick::kBackground);
  for (int i = 0; i < 3; ++i)
    scene.add(mesh, cell.bin.T_world_bin * Pose(Eigen::Translation3d((i - 1) * 2 * radius, 0, -mesh.bounds().min().z() + 1e-4)), i);
  scene.commit();
  const auto frame = binpick::render::DepthCamera(cell.sensor.camera).render(scene, cell.sensor.T_world_camera, 3);
  std::vector<Eigen::Vector3f> points_world;
  for (const auto& p : frame.points) points_world.push_back(cell.sensor.T_world_camera.cast<float>() * p);
  auto params = scaled_to(mesh);
  params.type = bp::SegmenterType::RegionGrowing;
  params.split_oversized = false;
  const auto whole = bp::segment_cloud(points_world, cell.bin, params);
  EXPECT_EQ(whole.segments.size(), 0u);
  EXPECT_EQ(whole.rejected_by_size, 1);
  params.split_oversized = true;
  const auto split = bp::segment_cloud(points_world, cell.bin, params);
  ASSERT_EQ(split.segments.size(), 3u);
  for (const auto& s : split.segments) EXPECT_LE(s.diameter, params.max_size_ratio * mesh.diameter() + 2 * params.voxel_size);
  const auto agreement = bp::compare_with_truth(split.labels, frame.ids, {0, 1, 2}, 3);
  for (const auto& o : agreement.objects) {
    EXPECT_GE(o.share, 0.85) << "flange " << o.id;
    EXPECT_GE(o.purity, 0.9) << "flange " << o.id;
  }
}

TEST(Segmentation, FlatPartsCoveringTheBottomAreNotTakenForIt) {
  // Twenty bolt flanges (6 mm thick) lying flat over the whole bottom: their tops hold more of
  // the visible bottom than the bottom itself, and lie within the 15 mm a bottom fit may be off
  // the bin's. Scaled to the part, a fit more than half its thickness off is not the bottom.
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  const auto mesh = bg::make_part("bolt_flange").mesh;
  binpick::render::RayCaster scene;
  scene.add(cell.bin.mesh(), Pose::Identity(), binpick::kBackground);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 4; ++j)
      scene.add(mesh, cell.bin.T_world_bin * Pose(Eigen::Translation3d(-0.16 + 0.08 * i, -0.1125 + 0.075 * j, -mesh.bounds().min().z() + 1e-4)),
                4 * i + j);
  scene.commit();
  const auto frame = binpick::render::DepthCamera(cell.sensor.camera).render(scene, cell.sensor.T_world_camera, 3);
  std::vector<Eigen::Vector3f> points_world;
  for (const auto& p : frame.points) points_world.push_back(cell.sensor.T_world_camera.cast<float>() * p);
  auto params = scaled_to(mesh);
  EXPECT_NEAR(params.max_bottom_offset, 0.003, 1e-4);  // half the thickness
  const auto kept = bp::extract_object_points(points_world, cell.bin, params);
  const double bottom_z = cell.bin.T_world_bin.translation().z();
  EXPECT_NEAR(-kept.floor_world.w() / kept.floor_world.z(), bottom_z, 0.001);
  // Every kept point on a flange's top (6 mm up, within the noise), and most of the tops kept:
  // a 2 mm voxel each over the flanges' visible area, about 20 x 36 cm^2.
  int on_top = 0;
  for (const auto& p : kept.points) on_top += std::abs(p.z() - bottom_z - 0.006) < 0.004;
  EXPECT_GE(on_top, 0.95 * static_cast<double>(kept.points.size()));
  EXPECT_GE(static_cast<double>(kept.points.size()), 0.7 * 20 * 36e-4 / (params.voxel_size * params.voxel_size));
  // The guard of a 15 mm calibration error alone takes the tops for the bottom.
  params.max_bottom_offset = 0.015;
  const auto swallowed = bp::extract_object_points(points_world, cell.bin, params);
  EXPECT_NEAR(-swallowed.floor_world.w() / swallowed.floor_world.z(), bottom_z + 0.006, 0.002);
  EXPECT_LT(swallowed.points.size(), kept.points.size() / 4);
}

TEST(Segmentation, ThePileIsSegmentedTheSameOnEveryRun) {
  // Twelve plates with holes heaped over 15 x 15 cm (they may pass through each other: only
  // their surfaces are rendered): one cluster that region growing and LCCP cut up. PCL's LCCP
  // grouping depends on where its graph's vertices lie in memory; binpick's must not, nor on
  // the threads finding region growing's normals and neighbours.
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  const auto mesh = bg::make_part("plate_with_holes").mesh;
  binpick::render::RayCaster scene;
  scene.add(cell.bin.mesh(), Pose::Identity(), binpick::kBackground);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 12; ++i) {
    Pose T(Eigen::Translation3d(0.075 * u(rng), 0.075 * u(rng), 0.02 + 0.015 * u(rng)));
    T.rotate(Eigen::AngleAxisd(M_PI * u(rng), Vec3(u(rng), u(rng), 3).normalized()));
    scene.add(mesh, cell.bin.T_world_bin * T, i);
  }
  scene.commit();
  const auto frame = binpick::render::DepthCamera(cell.sensor.camera).render(scene, cell.sensor.T_world_camera, 9);
  std::vector<Eigen::Vector3f> points_world;
  for (const auto& p : frame.points) points_world.push_back(cell.sensor.T_world_camera.cast<float>() * p);
  for (const auto type : {bp::SegmenterType::RegionGrowing, bp::SegmenterType::Lccp}) {
    auto params = scaled_to(mesh);
    params.type = type;
    const auto first = bp::segment_cloud(points_world, cell.bin, params);
    EXPECT_GE(first.segments.size(), 4u) << bp::to_string(type);
    for (int run = 0; run < 4; ++run) {
      // A heap with holes in shuffled order, as a long-running process has.
      std::vector<std::unique_ptr<char[]>> blocks;
      for (int i = 0; i < 20000; ++i) blocks.emplace_back(new char[static_cast<std::size_t>(16 + 16 * (i % 8))]);
      std::shuffle(blocks.begin(), blocks.end(), rng);
      blocks.resize(blocks.size() / 2);
      params.num_threads = 1 + run;
      EXPECT_EQ(bp::segment_cloud(points_world, cell.bin, params).labels, first.labels) << bp::to_string(type) << ", run " << run;
    }
  }
}

TEST(Segmentation, TheBareBottomGivesNoSegmentWithFlatPartsKept) {
  // Only the sensor's noise (and its disparity steps) on the bin bottom: nothing stands out.
  const auto mesh = bg::make_part("washer").mesh;
  const Scene scene = separated_scene(mesh, 0, true, 11);
  const auto result = bp::segment_cloud(scene.points_world, default_bin(), scaled_to(mesh));
  EXPECT_TRUE(result.segments.empty());
  EXPECT_GT(result.bottom_points, 50000);
}

TEST(Segmentation, ParametersScaleWithSmallPartsDownToOnePixel) {
  const Eigen::Vector3d large(0.08, 0.05, 0.02), nut(0.016, 0.014, 0.0065);
  const bp::SegmentationParams d;
  // 6 cm and more: the default distances, the band from the noise.
  const auto p = bp::scaled_to_object(d, 0.095, large, kBottomPixel, kBottomSigma);
  EXPECT_DOUBLE_EQ(p.voxel_size, d.voxel_size);
  EXPECT_DOUBLE_EQ(p.cluster_tolerance, d.cluster_tolerance);
  EXPECT_EQ(p.min_points, d.min_points);
  EXPECT_DOUBLE_EQ(p.object_diameter, 0.095);
  // A nut of 1.7 cm: voxels in proportion (0.57 mm) but no finer than a pixel (1.3 mm),
  // clustering at 3 voxels, a tenth of its largest face's voxels, at least 10.
  const auto q = bp::scaled_to_object(d, 0.017, nut, kBottomPixel, kBottomSigma);
  EXPECT_DOUBLE_EQ(q.voxel_size, kBottomPixel);
  EXPECT_NEAR(q.cluster_tolerance, 3 * kBottomPixel, 1e-12);
  EXPECT_EQ(q.min_points, std::max(10, static_cast<int>(std::lround(0.1 * 0.016 * 0.014 / (kBottomPixel * kBottomPixel)))));
  EXPECT_GE(q.normal_radius, 3 * q.voxel_size);
  // Without a noise model the band stays as given.
  EXPECT_DOUBLE_EQ(bp::scaled_to_object(d, 0.017, nut, kBottomPixel, 0.0).plane_distance, d.plane_distance);
}

TEST(Segmentation, SizeFilterDropsSegmentsUnlikeTheObject) {
  const Scene scene = separated_scene(bg::make_part("l_bracket").mesh, 4, false, 5);
  bp::SegmentationParams params;
  params.object_diameter = 0.5;  // an object far larger than the brackets
  const auto result = bp::segment_cloud(scene.points_world, default_bin(), params);
  EXPECT_TRUE(result.segments.empty());
  EXPECT_EQ(result.rejected_by_size, 4);
}

TEST(Segmentation, EmptyNaNAndOutsideCloudsGiveNoSegment) {
  const auto bin = default_bin();
  EXPECT_TRUE(bp::segment_cloud({}, bin, {}).segments.empty());
  const std::vector<Eigen::Vector3f> nan(100, Eigen::Vector3f::Constant(NAN));
  const auto r = bp::segment_cloud(nan, bin, {});
  EXPECT_TRUE(r.segments.empty());
  EXPECT_EQ(r.labels.size(), 100u);
  std::vector<Eigen::Vector3f> far;
  for (int i = 0; i < 1000; ++i) far.emplace_back(5.0f + 0.001f * static_cast<float>(i), 5.0f, 1.0f);
  EXPECT_EQ(bp::segment_cloud(far, bin, {}).points_in_bin, 0);
  bp::SegmentationParams bad;
  bad.voxel_size = 0;
  EXPECT_THROW(bp::segment_cloud(far, bin, bad), binpick::InputError);
  EXPECT_THROW(bp::segmenter_from_string("watershed"), binpick::InputError);
}

TEST(Segmentation, PointSetDiameterWithinOnePercentOfBruteForce) {
  std::mt19937 rng(11);
  std::normal_distribution<float> n(0.0f, 1.0f);
  for (int trial = 0; trial < 40; ++trial) {
    // Anisotropic Gaussian blobs, randomly rotated: the diameter's direction is arbitrary.
    const Eigen::Matrix3f R = Eigen::Quaternionf::UnitRandom().toRotationMatrix();
    const Eigen::Vector3f scale(0.05f, 0.02f + 0.001f * static_cast<float>(trial), 0.005f);
    std::vector<Eigen::Vector3f> points;
    for (int i = 0; i < 3000; ++i) points.push_back(R * Eigen::Vector3f(n(rng), n(rng), n(rng)).cwiseProduct(scale));
    float exact = 0.0f;
    for (const auto& a : points)
      for (const auto& b : points) exact = std::max(exact, (a - b).norm());
    const double d = binpick::geometry::point_set_diameter(points);
    EXPECT_LE(d, exact + 1e-6);
    EXPECT_GE(d, 0.99 * exact);
  }
  const std::vector<Eigen::Vector3f> two{{0, 0, 0}, {0.3f, 0.4f, 0}};
  EXPECT_DOUBLE_EQ(binpick::geometry::point_set_diameter(two), 0.5);
  EXPECT_EQ(binpick::geometry::point_set_diameter({}), 0.0);
}

TEST(Segmentation, PrincipalAxesAndOrientedExtentsOfABox) {
  // A 10 x 4 x 2 cm box's corners, turned and moved: its centre, its axes by increasing extent
  // (up to sign) and its extents.
  std::vector<Eigen::Vector3f> corners;
  const Eigen::Matrix3f R = Eigen::AngleAxisf(0.6f, Eigen::Vector3f(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3f centre(0.3f, -0.1f, 0.2f);
  for (int i = 0; i < 8; ++i)
    corners.push_back(centre + R * Eigen::Vector3f(i & 1 ? 0.05f : -0.05f, i & 2 ? 0.02f : -0.02f, i & 4 ? 0.01f : -0.01f));
  const auto pca = binpick::geometry::principal_axes(corners);
  EXPECT_TRUE(pca.centroid.isApprox(centre.cast<double>(), 1e-6));
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(std::abs(pca.axes.col(a).dot(R.col(2 - a).cast<double>())), 1.0, 1e-6) << "axis " << a;
  EXPECT_TRUE(binpick::geometry::principal_axes({}).axes.isIdentity());
  EXPECT_TRUE(binpick::geometry::oriented_extents(corners).isApprox(Eigen::Vector3d(0.1, 0.04, 0.02), 1e-5));
}
