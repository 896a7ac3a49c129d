// Recognition of a zoo part drawn from a seed: the suite's fixed one, or BINPICK_TEST_SEED=fresh
// for one nobody has seen (test_util.hpp). The seed and the family are printed;
// BINPICK_TEST_SEED=N repeats a draw (BINPICK_TEST_PART=NAME sets the family, else the seed
// picks it), BINPICK_ZOO_SWEEP=1 runs every family for seeds 1 to 3 instead and prints their
// recall and precision.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "binpick/eval/pose_metrics.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/geometry/symmetry.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/render/depth_camera.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace bp = binpick::perception;
namespace bg = binpick::geometry;
using binpick::Pose;
using binpick::Vec3;

namespace {

struct Score {
  int objects = 0, found = 0, detections = 0;
  double bottom_error = 0;  ///< [m] largest height of the fitted bottom plane over the bin's bottom corners
};

// Six parts spread over the bin bottom on a grid (2 cm apart), each turned at random and
// lifted to just above the bottom, rendered by the default cell's sensor with noise, then
// segmented and estimated with the parameters the pipeline derives from the part.
Score recognize_spread(const std::string& family, std::uint64_t seed) {
  auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  const auto part = bg::make_part(family, seed);
  bp::ViewDatabaseParams vp;
  vp.intrinsics = cell.sensor.camera.intrinsics;
  const auto views = bp::ViewDatabase::from_mesh(part.mesh, bp::scaled_to_object(vp, part.mesh));
  const bp::CvfhCrhIcpEstimator estimator(views, binpick::pipeline::estimator_params(cell, views.object_diameter(), 2));

  binpick::render::RayCaster scene;
  scene.add(cell.bin.mesh(), Pose::Identity(), binpick::kBackground);
  const double spacing = part.mesh.diameter() + 0.02;
  const int columns = std::max(1, static_cast<int>(cell.bin.inner_size.x() / spacing));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<Pose> truth;
  for (int i = 0; i < 6; ++i) {
    Pose T = Pose::Identity();
    T.rotate(Eigen::AngleAxisd(M_PI * unit(rng), Vec3(unit(rng), unit(rng), unit(rng)).normalized()));
    T.pretranslate(Vec3((i % columns + 0.5) * spacing - cell.bin.inner_size.x() / 2 + 0.01,
                        (i / columns + 0.5) * spacing - cell.bin.inner_size.y() / 2 + 0.01,
                        -part.mesh.transformed(T).bounds().min().z() + 0.002));
    truth.push_back(cell.bin.T_world_bin * T);
    scene.add(part.mesh, truth.back(), i);
  }
  scene.commit();
  const auto frame = binpick::render::DepthCamera(cell.sensor.camera).render(scene, cell.sensor.T_world_camera, seed);
  std::vector<Eigen::Vector3f> points_world;
  for (const auto& p : frame.points) points_world.push_back(cell.sensor.T_world_camera.cast<float>() * p);

  const auto params = binpick::pipeline::recognition_params(cell, views);
  const auto segmentation = bp::segment_cloud(points_world, cell.bin, params.segmentation);
  const auto result = estimator.estimate(segmentation.segments, cell.sensor.T_world_camera,
                                         bp::Scene{segmentation.floor_world, frame.points});

  // Correct: symmetry-aware ADD below 0.1 x the diameter, each object matched once.
  std::vector<Pose> symmetries{Pose::Identity()};
  for (const auto& S : bg::detect_symmetries(part.mesh).transformations()) symmetries.push_back(S);
  Score score;
  const auto& floor = segmentation.floor_world;
  for (const double x : {-0.5, 0.5})
    for (const double y : {-0.5, 0.5}) {
      const Vec3 corner = cell.bin.T_world_bin * Vec3(x * cell.bin.inner_size.x(), y * cell.bin.inner_size.y(), 0);
      score.bottom_error = std::max(score.bottom_error, std::abs(floor.head<3>().dot(corner) + floor.w()));
    }
  score.objects = static_cast<int>(truth.size());
  score.detections = static_cast<int>(result.detections.size());
  std::vector<bool> matched(truth.size());
  for (const auto& d : result.detections)
    for (std::size_t o = 0; o < truth.size(); ++o)
      if (!matched[o] && binpick::eval::add_symmetric_error(views.model_points(), d.T_world_object, truth[o], symmetries).error <
                             0.1 * views.object_diameter()) {
        matched[o] = true;
        ++score.found;
        break;
      }
  return score;
}

}  // namespace

TEST(Zoo, RandomPartSpreadOverTheBinIsRecognized) {
  if (std::getenv("BINPICK_ZOO_SWEEP")) {
    for (const auto& family : bg::part_names())
      for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const auto s = recognize_spread(family, seed);
        std::cout << family << " seed " << seed << ": found " << s.found << " of " << s.objects << ", "
                  << s.detections << " detections\n";
      }
    return;
  }
  // Passed over, as README's Recognition status says: bolt flanges (their turn about the axis
  // is not observable through bolt holes about as wide as the inlier distance), and parts
  // under 15 pixels across at the bin bottom (the default sensor: 1.3 mm per pixel).
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  const double pixel = (cell.sensor.T_world_camera.translation() - cell.bin.T_world_bin.translation()).z() /
                       cell.sensor.camera.intrinsics.fx;
  const auto& families = bg::part_names();
  const char* part = std::getenv("BINPICK_TEST_PART");
  std::uint64_t seed = binpick::test::draw_seed();
  std::string family;
  for (;; ++seed) {
    family = part ? part : families[seed % families.size()];
    if (part || (family != "bolt_flange" && bg::make_part(family, seed).mesh.diameter() >= 15 * pixel)) break;
    std::cout << family << " with seed " << seed << " passed over\n";
  }
  const auto s = recognize_spread(family, seed);
  std::cout << family << " drawn with seed " << seed << " (BINPICK_TEST_PART=" << family << " BINPICK_TEST_SEED=" << seed
            << " repeats it): found " << s.found << " of " << s.objects << ", " << s.detections << " detections\n";
  // At least half found, at most two wrong (measured over every family for seeds 1 to 3: 265
  // of 288 found, the worst draws a bolt flange and a 15 mm cap screw, which this draw passes
  // over; a cup drawn with seed 831093967 gives 4 right and 2 wrong; README).
  EXPECT_GE(s.found, 3) << family << ", seed " << seed;
  EXPECT_LE(s.detections - s.found, 2) << family << ", seed " << seed;
  // The bottom plane, fitted to tens of thousands of points, is the bin's bottom within a
  // fifth of the sensor's noise (1.4 mm at the bottom) at every corner.
  EXPECT_LT(s.bottom_error, 3e-4) << family << ", seed " << seed;
}

TEST(Zoo, PlatesLeaningOnTheBottomDoNotTiltIt) {
  // A fresh draw that failed: six 4 mm plates, most leaning on the bottom. PCL's one
  // least-squares refinement of RANSAC's plane left it 0.3 degrees off, 1.5 mm under the bottom
  // at a corner, where the flat-part test then found five plates that are not there.
  const auto s = recognize_spread("plate_with_holes", 3539483416);
  EXPECT_EQ(s.found, 6);
  EXPECT_EQ(s.detections, 6);
  EXPECT_LT(s.bottom_error, 3e-4);
}
