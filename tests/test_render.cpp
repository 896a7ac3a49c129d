// Ray casting and the depth sensor model, against analytic depths and the noise model's formulas.
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "binpick/error.hpp"
#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/render/depth_camera.hpp"
#include "binpick/geometry/sensor_profiles.hpp"

namespace bg = binpick::geometry;
namespace br = binpick::render;
using binpick::Pose;
using binpick::Vec3;

namespace {

Pose translation(double x, double y, double z) { return Pose(Eigen::Translation3d(x, y, z)); }

// A wall: a thin box whose front face (towards the camera at the origin) is at depth z.
void add_wall(br::RayCaster& scene, double z, int id) {
  scene.add(bg::box_mesh({5, 5, 0.01}), translation(0, 0, z + 0.01), id);
}

binpick::geometry::DepthCameraParams ideal_params() {
  binpick::geometry::DepthCameraParams p;
  p.noise.enabled = false;
  return p;
}

// Slab test: does the segment a->b pass through the axis-aligned box?
bool segment_hits_box(const Vec3& a, const Vec3& b, const Eigen::AlignedBox3d& box) {
  double t0 = 0, t1 = 1;
  const Vec3 d = b - a;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (a[k] < box.min()[k] || a[k] > box.max()[k]) return false;
      continue;
    }
    double ta = (box.min()[k] - a[k]) / d[k], tb = (box.max()[k] - a[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

}  // namespace

TEST(RayCaster, HitsTheNearestMeshWithItsIdAndNormal) {
  br::RayCaster scene;
  scene.add(bg::box_mesh({0.1, 0.1, 0.1}), translation(0, 0, 1.0), 7);
  scene.add(bg::box_mesh({0.1, 0.1, 0.1}), translation(0, 0, 2.0), 8);
  scene.commit();
  const auto hit = scene.intersect(Vec3::Zero(), Vec3::UnitZ(), 10.0);
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance, 0.9, 1e-6);
  EXPECT_EQ(hit->id, 7);
  EXPECT_NEAR(hit->normal.z(), -1.0, 1e-6);
  EXPECT_FALSE(scene.intersect(Vec3::Zero(), Vec3::UnitZ(), 0.5));
  EXPECT_FALSE(scene.intersect(Vec3::Zero(), -Vec3::UnitZ(), 10.0));
  EXPECT_TRUE(scene.occluded(Vec3::Zero(), Vec3::UnitZ(), 1.0));
  EXPECT_FALSE(scene.occluded(Vec3::Zero(), Vec3::UnitZ(), 0.85));
}

TEST(DepthCamera, PlaneGivesExactDepthsWithoutNoise) {
  br::RayCaster scene;
  add_wall(scene, 1.25, 3);
  scene.commit();
  const br::DepthCamera camera(ideal_params());
  const auto frame = camera.render(scene, Pose::Identity(), 1);
  ASSERT_EQ(frame.points.size(), 640u * 480u);
  const auto& k = camera.params().intrinsics;
  for (int v = 0; v < k.height; v += 7)
    for (int u = 0; u < k.width; u += 5) {
      const std::size_t i = static_cast<std::size_t>(v) * k.width + u;
      ASSERT_EQ(frame.ids[i], 3);
      EXPECT_NEAR(frame.points[i].z(), 1.25, 1e-5);
      EXPECT_NEAR(frame.points[i].x(), 1.25 * (u - k.cx) / k.fx, 1e-5);
      EXPECT_NEAR(frame.points[i].y(), 1.25 * (v - k.cy) / k.fy, 1e-5);
    }
  EXPECT_EQ(frame.valid_count(), frame.points.size());
}

TEST(DepthCamera, BoxAtKnownPoseGivesExactDepthsAndIds) {
  // A camera looking down at a box on the floor, like the cell's sensor.
  Pose T_world_camera = translation(0.02, -0.01, 1.0);
  T_world_camera.rotate(Eigen::AngleAxisd(M_PI, Vec3::UnitX()));  // z down, y towards -y
  const Vec3 half(0.05, 0.03, 0.02);
  br::RayCaster scene;
  scene.add(bg::box_mesh({2, 2, 0.01}), translation(0, 0, -0.01), binpick::kBackground);
  scene.add(bg::box_mesh(half), translation(0, 0, half.z()), 4);
  scene.commit();
  const br::DepthCamera camera(ideal_params());
  const auto frame = camera.render(scene, T_world_camera, 1);
  const auto& k = camera.params().intrinsics;
  const Pose T_camera_world = T_world_camera.inverse();
  int box_pixels = 0;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * k.width + u;
      // Where does the pixel ray meet the box top (z = 0.04) and the floor (z = 0)?
      const Vec3 dir = T_world_camera.linear() * k.ray(u, v);
      const Vec3 top = T_world_camera.translation() + dir * ((2 * half.z() - 1.0) / dir.z());
      const bool inside = std::abs(top.x()) < half.x() - 1e-3 && std::abs(top.y()) < half.y() - 1e-3;
      const bool outside = std::abs(top.x()) > half.x() + 3e-3 || std::abs(top.y()) > half.y() + 3e-3;
      if (inside) {
        ++box_pixels;
        ASSERT_EQ(frame.ids[i], 4) << u << "," << v;
        EXPECT_NEAR(frame.points[i].z(), (T_camera_world * top).z(), 1e-5);
      } else if (outside && frame.ids[i] == binpick::kBackground) {
        const Vec3 floor = T_world_camera.translation() + dir * (-1.0 / dir.z());
        EXPECT_NEAR(frame.points[i].z(), (T_camera_world * floor).z(), 1e-5);
      } else if (outside) {
        EXPECT_EQ(frame.ids[i], 4);  // a side face seen at an angle
      } else {
        EXPECT_NE(frame.ids[i], binpick::kNoReturn);  // the 1-3 mm band around the edge
      }
    }
  // The top face less the 1 mm margin, (0.098 x 0.058) m at 0.96 m, at 525 px per unit depth.
  EXPECT_NEAR(box_pixels, 0.098 * 0.058 * std::pow(525 / 0.96, 2), 0.02 * box_pixels);
}

TEST(DepthCamera, RangeLimitsRemovePoints) {
  br::RayCaster scene;
  add_wall(scene, 3.5, 1);
  scene.commit();
  EXPECT_EQ(br::DepthCamera(ideal_params()).render(scene, Pose::Identity(), 1).valid_count(), 0u);
}

class AxialNoiseTest : public ::testing::TestWithParam<double> {};

TEST_P(AxialNoiseTest, StandardDeviationMatchesSigmaZ) {
  const double z = GetParam();
  br::RayCaster scene;
  add_wall(scene, z, 1);
  scene.commit();
  binpick::geometry::DepthCameraParams p;
  p.noise.lateral_px = 0.0;  // a fronto-parallel plane: lateral noise would not change z anyway
  p.noise.disparity_step_px = 0.0;
  const br::DepthCamera camera(p);
  const auto frame = camera.render(scene, Pose::Identity(), 42);
  double sum = 0, sum2 = 0;
  std::size_t n = 0;
  for (const auto& pt : frame.points)
    if (std::isfinite(pt.z())) {
      sum += pt.z() - z;
      sum2 += (pt.z() - z) * (pt.z() - z);
      ++n;
    }
  ASSERT_GT(n, 300000u);
  const double count = static_cast<double>(n);
  const double mean = sum / count, sigma = std::sqrt(sum2 / count - mean * mean);
  const double expected = 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4);
  EXPECT_NEAR(camera.axial_sigma(z), expected, 1e-15);
  EXPECT_NEAR(sigma, expected, 0.1 * expected);
  EXPECT_NEAR(mean, 0.0, 0.05 * expected);
}

INSTANTIATE_TEST_SUITE_P(TwoDepths, AxialNoiseTest, ::testing::Values(0.7, 1.5));

TEST(DepthCamera, DisparityQuantizationGivesDiscreteDepths) {
  br::RayCaster scene;
  add_wall(scene, 1.0, 1);
  scene.commit();
  binpick::geometry::DepthCameraParams p;
  p.noise.lateral_px = 0.0;
  p.noise.axial_a = p.noise.axial_b = 0.0;
  const br::DepthCamera camera(p);
  const auto frame = camera.render(scene, Pose::Identity(), 1);
  const double fb = p.intrinsics.fx * p.noise.baseline;
  for (std::size_t i = 0; i < frame.points.size(); i += 97) {
    ASSERT_TRUE(std::isfinite(frame.points[i].z()));
    const double steps = fb / frame.points[i].z() / p.noise.disparity_step_px;
    EXPECT_NEAR(steps, std::round(steps), 1e-3);
    EXPECT_NEAR(frame.points[i].z(), 1.0, 1.0 * 1.0 * p.noise.disparity_step_px / fb);
  }
}

TEST(DepthCamera, ProjectorShadowMatchesBruteForce) {
  // A box in front of a wall: wall pixels the projector cannot light are missing.
  const Eigen::AlignedBox3d box(Vec3(-0.05, -0.05, 0.55), Vec3(0.05, 0.05, 0.65));
  br::RayCaster scene;
  scene.add(bg::box_mesh(box.sizes() / 2), translation(0, 0, 0.6), 2);
  add_wall(scene, 1.0, 1);
  scene.commit();
  binpick::geometry::DepthCameraParams p;
  p.noise.lateral_px = 0.0;
  p.noise.axial_a = p.noise.axial_b = 0.0;
  p.noise.disparity_step_px = 0.0;
  const br::DepthCamera camera(p);
  const auto shadowed = camera.render(scene, Pose::Identity(), 1);
  const auto ideal = br::DepthCamera(ideal_params()).render(scene, Pose::Identity(), 1);
  const Vec3 projector(p.noise.baseline, 0, 0);
  int expected_missing = 0, mismatches = 0;
  for (std::size_t i = 0; i < ideal.points.size(); ++i) {
    if (ideal.ids[i] != 1) continue;
    const Vec3 wall_point = ideal.points[i].cast<double>();
    const bool in_shadow = segment_hits_box(projector, wall_point, box);
    expected_missing += in_shadow;
    mismatches += in_shadow != (shadowed.ids[i] == binpick::kNoReturn);
  }
  EXPECT_GT(expected_missing, 1000);
  EXPECT_LT(mismatches, 0.02 * expected_missing);  // boundary pixels only
}

// A sensor with only the artefact under test: no depth noise, no lateral noise, no shadow.
binpick::geometry::DepthCameraParams artefact_only() {
  binpick::geometry::DepthCameraParams p;
  p.noise.lateral_px = 0;
  p.noise.axial_a = p.noise.axial_b = 0;
  p.noise.disparity_step_px = 0;
  p.noise.projector_shadow = false;
  return p;
}

TEST(DepthCamera, SteepSurfacesBeyondTheIncidenceLimitGiveNoReturn) {
  // A plane at 1 m turned 60 degrees about the camera's y: across the image its rays meet it
  // 29 to 91 degrees from its normal. Each pixel returns exactly when its incidence (from the
  // ideal render's point) is within the limit.
  br::RayCaster scene;
  Pose T = translation(0, 0, 1.0);
  T.rotate(Eigen::AngleAxisd(60 * M_PI / 180, Vec3::UnitY()));
  scene.add(bg::box_mesh({3, 3, 0.001}), T, 1);
  scene.commit();
  auto ideal = ideal_params();
  ideal.max_range = 10;
  const auto truth = br::DepthCamera(ideal).render(scene, Pose::Identity(), 1);
  const Vec3 n = T.linear().col(2);  // the box's front face
  for (double limit : {50.0, 75.0}) {
    auto p = artefact_only();
    p.max_range = 10;
    p.noise.max_incidence_deg = limit;
    const auto frame = br::DepthCamera(p).render(scene, Pose::Identity(), 1);
    int within = 0, beyond = 0, agree = 0, all = 0;
    for (std::size_t i = 0; i < truth.points.size(); ++i) {
      if (truth.ids[i] != 1) continue;
      ++all;
      const double incidence = std::acos(std::abs(n.dot(truth.points[i].cast<double>().normalized()))) * 180 / M_PI;
      (incidence <= limit ? within : beyond)++;
      agree += (incidence <= limit) == (frame.ids[i] == 1);
    }
    EXPECT_GT(within, all / 10) << limit;
    EXPECT_GT(beyond, all / 10) << limit;
    EXPECT_GT(agree, 0.999 * all) << limit;  // but for pixels on the limit itself
  }
}

TEST(DepthCamera, FlyingPixelsLieBetweenTheTwoSidesOfADepthEdge) {
  // A box 20 cm in front of a wall: with flying pixels, some pixels at the box's silhouette
  // take depths strictly between the box's front and the wall (none without), and no pixel
  // away from the edge moves.
  br::RayCaster scene;
  scene.add(bg::box_mesh({0.1, 0.1, 0.1}), translation(0, 0, 0.9), 2);
  add_wall(scene, 1.0, 1);
  scene.commit();
  auto p = artefact_only();
  const auto clean = br::DepthCamera(p).render(scene, Pose::Identity(), 3);
  p.noise.flying_pixel_share = 0.5;
  const auto flying = br::DepthCamera(p).render(scene, Pose::Identity(), 3);
  int between = 0, moved = 0;
  for (std::size_t i = 0; i < clean.points.size(); ++i) {
    if (!std::isfinite(clean.points[i].z())) continue;
    const float z = flying.points[i].z();
    if (z != clean.points[i].z()) ++moved;
    between += z > 0.8f + 1e-4f && z < 1.0f - 1e-4f;
  }
  // The silhouette is about 4 x 105 pixels long, with a pixel on each side.
  EXPECT_GT(between, 100);
  EXPECT_EQ(between, moved);
  EXPECT_LT(moved, 900);
}

TEST(DepthCamera, MultipathMakesSurfacesNearAWallFarther) {
  // The floor 1 m away and a wall standing on it at x = 0.1 m: floor pixels near the wall
  // (within the multipath range) read up to multipath_bias farther, those far from it exactly.
  br::RayCaster scene;
  add_wall(scene, 1.0, 1);
  Pose wall = translation(0.1 + 0.005, 0, 0.9);
  scene.add(bg::box_mesh({0.005, 0.5, 0.1}), wall, 2);
  scene.commit();
  auto p = artefact_only();
  p.noise.multipath_bias = 0.006;
  p.noise.multipath_range = 0.08;
  p.noise.multipath_rays = 16;
  const auto frame = br::DepthCamera(p).render(scene, Pose::Identity(), 2);
  double near_bias = 0, far_bias = 0;  // the sum near the wall, the largest far from it
  int near = 0, far = 0;
  for (std::size_t i = 0; i < frame.points.size(); ++i) {
    if (frame.ids[i] != 1) continue;
    const Vec3 q = frame.points[i].cast<double>();
    const double bias = q.z() - 1.0;
    EXPECT_GE(bias, -1e-6);
    EXPECT_LE(bias, 0.006 + 1e-6);
    const double to_wall = 0.1 - q.x() * 1.0 / q.z();  // along the floor, at the floor's depth
    if (to_wall > 0 && to_wall < 0.01) near_bias += bias, ++near;
    if (to_wall > 0.1 || to_wall < -0.1) far_bias = std::max(far_bias, std::abs(bias)), ++far;
  }
  ASSERT_GT(near, 50);
  ASSERT_GT(far, 1000);
  EXPECT_GT(near_bias / near, 0.001);  // about a quarter of the hemisphere's rays meet the wall
  EXPECT_LT(far_bias, 1e-6);  // float rounding only
}

TEST(SensorProfiles, EachProfileIsAValidCameraOfItsKind) {
  for (const auto& model : binpick::geometry::sensor_models()) {
    const auto p = binpick::geometry::sensor_profile(model);
    EXPECT_NO_THROW(br::DepthCamera{p}) << model;
  }
  EXPECT_EQ(binpick::geometry::sensor_profile("kinect").intrinsics.width, binpick::geometry::DepthCameraParams{}.intrinsics.width);
  const auto industrial = binpick::geometry::sensor_profile("industrial_structured_light");
  EXPECT_GE(industrial.intrinsics.width * industrial.intrinsics.height, 2'000'000);
  EXPECT_LT(binpick::geometry::axial_sigma(industrial.noise, 0.7), 0.0005);  // sub-millimetre at the bin
  // Active stereo: sigma = z^2 sigma_d / (f B), 4 times as large at twice the depth.
  const auto stereo = binpick::geometry::sensor_profile("active_stereo");
  EXPECT_NEAR(binpick::geometry::axial_sigma(stereo.noise, 1.0), 0.08 / (430.0 * 0.05), 1e-9);
  EXPECT_NEAR(binpick::geometry::axial_sigma(stereo.noise, 1.4) / binpick::geometry::axial_sigma(stereo.noise, 0.7), 4.0, 1e-9);
  const auto tof = binpick::geometry::sensor_profile("time_of_flight");
  EXPECT_FALSE(tof.noise.projector_shadow);
  EXPECT_GT(tof.noise.multipath_bias, 0);
  try {
    binpick::geometry::sensor_profile("lidar");
    ADD_FAILURE() << "no error";
  } catch (const binpick::InputError& e) {
    EXPECT_EQ(e.field(), "sensor.model");
    EXPECT_NE(std::string(e.what()).find("time_of_flight"), std::string::npos) << e.what();
  }
}

TEST(DepthCamera, SameSeedSameFrameForAnyThreadCount) {
  br::RayCaster scene;
  scene.add(bg::box_mesh({0.1, 0.1, 0.1}), translation(0.05, 0, 0.8), 2);
  add_wall(scene, 1.1, 1);
  scene.commit();
  binpick::geometry::DepthCameraParams p;
  p.num_threads = 1;
  p.noise.flying_pixel_share = 0.3;  // every artefact on
  p.noise.multipath_bias = 0.004;
  const auto a = br::DepthCamera(p).render(scene, Pose::Identity(), 5);
  p.num_threads = 3;
  const auto b = br::DepthCamera(p).render(scene, Pose::Identity(), 5);
  const auto c = br::DepthCamera(p).render(scene, Pose::Identity(), 6);
  ASSERT_EQ(a.points.size(), b.points.size());
  std::size_t differ_c = 0;
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    ASSERT_EQ(a.ids[i], b.ids[i]);
    if (std::isfinite(a.points[i].z())) {
      ASSERT_EQ(a.points[i], b.points[i]);
    }
    differ_c += !(a.points[i] == c.points[i]) && std::isfinite(a.points[i].z());
  }
  EXPECT_GT(differ_c, a.points.size() / 2);
}

TEST(DepthCamera, RejectsBadParameters) {
  binpick::geometry::DepthCameraParams p;
  p.intrinsics.width = 0;
  EXPECT_THROW(br::DepthCamera{p}, binpick::InputError);
  p = {};
  p.intrinsics.fx = std::nan("");
  EXPECT_THROW(br::DepthCamera{p}, binpick::InputError);
  p = {};
  p.max_range = 0.1;
  EXPECT_THROW(br::DepthCamera{p}, binpick::InputError);
}
