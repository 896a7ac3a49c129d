// RevealPredictor against the reference it predicts: a capture rendered from each candidate
// view (DepthCamera over the true scene) inserted into a copy of the occupancy map, counting the
// occluded cells it observed.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/planning/occupancy_map.hpp"
#include "binpick/planning/reveal_prediction.hpp"
#include "binpick/planning/view_planner.hpp"
#include "binpick/render/depth_camera.hpp"

namespace bpl = binpick::planning;
namespace bg = binpick::geometry;
namespace br = binpick::render;
using binpick::Pose;
using binpick::Vec3;

namespace {

bg::Bin bin() {
  bg::Bin b;
  b.inner_size = Vec3(0.4, 0.3, 0.15);
  b.T_world_bin.translation() = Vec3(0, 0, 0.01);
  return b;
}

// Blocks of different heights, some leaning on each other's sides: what hides cells.
std::vector<bg::TriangleMesh> blocks() {
  const auto at = [](const Vec3& half, const Vec3& centre, double yaw) {
    Pose T = Pose::Identity();
    T.linear() = Eigen::AngleAxisd(yaw, Vec3::UnitZ()).toRotationMatrix();
    T.translation() = centre;
    return bg::box_mesh(half).transformed(T);
  };
  // Standing on the bottom (z = 0.01), faces off the 1 cm cell boundaries.
  return {at({0.0613, 0.0204, 0.0313}, {-0.0817, 0.0213, 0.0413}, 0.3), at({0.0307, 0.0296, 0.0467}, {0.0586, -0.0512, 0.0567}, -0.5),
          at({0.0493, 0.0152, 0.0188}, {0.1024, 0.0791, 0.0288}, 1.1), at({0.0212, 0.0488, 0.0371}, {-0.0337, -0.0893, 0.0471}, 0.2)};
}

br::RayCaster true_scene(const bg::Bin& b, const std::vector<bg::TriangleMesh>& objects) {
  br::RayCaster scene;
  scene.add(b.mesh(), Pose::Identity(), 0);
  for (std::size_t k = 0; k < objects.size(); ++k) scene.add(objects[k], Pose::Identity(), static_cast<int>(k) + 1);
  scene.commit();
  return scene;
}

void insert(bpl::OccupancyMap& map, const br::DepthCamera& camera, const br::RayCaster& scene, const Pose& T_world_camera) {
  const auto frame = camera.render(scene, T_world_camera, 7);
  std::vector<Eigen::Vector3f> points;
  for (const auto& p : frame.points) points.push_back(T_world_camera.cast<float>() * p);
  map.insert(points, T_world_camera.translation());
}

Pose view(const Vec3& direction, double distance, const bg::Bin& b) {
  Pose T = Pose::Identity();
  T.translation() = b.T_world_bin.translation() + distance * direction.normalized();
  T.linear() = bpl::look_rotation(-direction, b);
  return T;
}

struct Comparison {
  std::vector<double> predicted, predicted_map_only, actual;
};

// A first capture from straight above, then every icosahedron view at 0.65 m above the bottom.
Comparison compare(const binpick::geometry::DepthCameraParams& params, double ray_spacing) {
  const auto b = bin();
  const auto objects = blocks();
  const auto scene = true_scene(b, objects);
  const br::DepthCamera camera(params);
  bpl::OccupancyMap map(b, {0.01, 2.0});
  insert(map, camera, scene, view(Vec3::UnitZ(), 0.7, b));
  const auto occluded = map.occluded_cells();
  const bpl::RevealPredictor predictor(map, objects, params, {ray_spacing});
  const bpl::RevealPredictor map_only(map, {}, params, {ray_spacing});
  EXPECT_EQ(predictor.occluded_cells(), static_cast<int>(occluded.size()));
  EXPECT_EQ(map_only.unexplained_cells() > predictor.unexplained_cells(), true) << "the meshes explain occupied cells";
  Comparison c;
  for (const Vec3& n : bpl::view_directions(20)) {
    if (n.z() < 0.3) continue;
    const Pose T = view(n, 0.65, b);
    auto after = map;
    insert(after, camera, scene, T);
    c.actual.push_back(after.observed(occluded));
    c.predicted.push_back(predictor.revealed(T));
    c.predicted_map_only.push_back(map_only.revealed(T));
  }
  return c;
}

double relative_error(const std::vector<double>& predicted, const std::vector<double>& actual) {
  double error = 0, sum = 0;
  for (std::size_t i = 0; i < actual.size(); ++i) {
    error += std::abs(predicted[i] - actual[i]);
    sum += actual[i];
  }
  return error / sum;
}

}  // namespace

TEST(RevealPredictor, MatchesWhatACaptureFromEachViewReveals) {
  binpick::geometry::DepthCameraParams ideal;
  ideal.noise.enabled = false;
  const auto c = compare(ideal, 0.25);
  ASSERT_GE(c.actual.size(), 8u);
  ASSERT_GT(*std::max_element(c.actual.begin(), c.actual.end()), 50);
  // Cell for cell as OctoMap's insertion (measured: no cell off).
  EXPECT_LT(relative_error(c.predicted, c.actual), 0.02);
  EXPECT_GT(bpl::rank_correlation(c.predicted, c.actual), 0.95);
  // Without the meshes, rays run on through the blocks' hidden parts (measured 2.5 x too many).
  EXPECT_GT(relative_error(c.predicted_map_only, c.actual), 0.5);
}

TEST(RevealPredictor, TheDefaultRaySpacingAndTheProjectorShadowKeepTheRanking) {
  binpick::geometry::DepthCameraParams sensor;  // the noise model: depth noise, quantization, projector shadow
  const auto c = compare(sensor, bpl::RevealPredictionParams{}.ray_spacing);
  // The noisy capture's points spread over more cells than one deviation each way covers
  // (measured 0.17 off); the ranking holds (measured 1.0).
  EXPECT_LT(relative_error(c.predicted, c.actual), 0.25);
  EXPECT_GT(bpl::rank_correlation(c.predicted, c.actual), 0.9);
  EXPECT_GT(relative_error(c.predicted_map_only, c.actual), 2 * relative_error(c.predicted, c.actual));
}

TEST(RankCorrelation, SpearmanOnHandComputedSamples) {
  EXPECT_DOUBLE_EQ(bpl::rank_correlation({1, 2, 3, 4}, {10, 20, 30, 40}), 1.0);
  EXPECT_DOUBLE_EQ(bpl::rank_correlation({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0);
  // Ranks (0, 1, 2, 3) against (1, 0, 3, 2): 1 - 6 * 4 / (4 * 15) = 0.6.
  EXPECT_NEAR(bpl::rank_correlation({1, 2, 3, 4}, {2, 1, 4, 3}), 0.6, 1e-12);
  // A tie: ranks (0.5, 0.5, 2) against (0, 1, 2): Pearson of the ranks, sqrt(3) / 2.
  EXPECT_NEAR(bpl::rank_correlation({5, 5, 7}, {1, 2, 3}), std::sqrt(3.0) / 2, 1e-12);
  EXPECT_TRUE(std::isnan(bpl::rank_correlation({1, 1, 1}, {1, 2, 3})));
  EXPECT_TRUE(std::isnan(bpl::rank_correlation({1}, {1})));
}
