// PpfMatcher (point-pair features), the oriented surface of the view database, normal
// estimation and normal-aware subsampling: against analytic geometry and rendered ground truth.
#include <cmath>

#include <gtest/gtest.h>

#include "binpick/error.hpp"
#include "binpick/eval/pose_metrics.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/geometry/symmetry.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/perception/nearest_neighbors.hpp"
#include "binpick/perception/ppf_matcher.hpp"
#include "binpick/perception/view_database.hpp"
#include "binpick/pipeline/cell.hpp"
#include "binpick/render/depth_camera.hpp"
#include "binpick/render/ray_caster.hpp"
#include "test_paths.hpp"

namespace bp = binpick::perception;
namespace bg = binpick::geometry;
using binpick::Pose;
using binpick::Vec3;

namespace {

const binpick::pipeline::Cell& cell() {
  static const auto c = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  return c;
}

const bp::ViewDatabase& database(const std::string& part) {
  static std::map<std::string, bp::ViewDatabase> cache;
  auto it = cache.find(part);
  if (it == cache.end()) {
    bp::ViewDatabaseParams params;
    params.intrinsics = cell().sensor.camera.intrinsics;
    const auto mesh = bg::make_part(part).mesh;
    it = cache.emplace(part, bp::ViewDatabase::from_mesh(mesh, bp::scaled_to_object(params, mesh))).first;
  }
  return it->second;
}

// The cell's sensor's capture of objects at T_camera_objects (camera frame, object points only).
std::vector<Eigen::Vector3f> capture(const bg::TriangleMesh& mesh, const std::vector<Pose>& T_camera_objects, bool noise) {
  binpick::render::RayCaster scene;
  for (std::size_t k = 0; k < T_camera_objects.size(); ++k) scene.add(mesh, T_camera_objects[k], static_cast<int>(k));
  scene.commit();
  auto params = cell().sensor.camera;
  params.noise.enabled = noise;
  const auto frame = binpick::render::DepthCamera(params).render(scene, Pose::Identity(), 5);
  std::vector<Eigen::Vector3f> points;
  for (std::size_t i = 0; i < frame.points.size(); ++i)
    if (frame.ids[i] >= 0) points.push_back(frame.points[i]);
  return bp::voxel_downsample(points, 0.002);
}

Pose camera_pose(double angle, const Vec3& axis, const Vec3& t) {
  Pose T = Pose::Identity();
  T.translate(t).rotate(Eigen::AngleAxisd(angle, axis.normalized()));
  return T;
}

Pose to_pose(const Eigen::Matrix4f& T) {
  Pose P = Pose::Identity();
  P.matrix() = T.cast<double>();
  P.linear() = Eigen::Quaterniond(P.linear()).normalized().toRotationMatrix();
  return P;
}

double rotation_deg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / M_PI;
}

}  // namespace

TEST(OrientedPoints, SubsamplingKeepsDifferentNormalsOfOneVoxelApart) {
  // Four points in one 1 cm voxel: two facing +z, one +x (90 degrees off), one 10 degrees off +z.
  bp::OrientedPoints in;
  const Eigen::Vector3f tilted = Eigen::AngleAxisf(static_cast<float>(10 * M_PI / 180), Eigen::Vector3f::UnitX()) * Eigen::Vector3f::UnitZ();
  in.points = {{0.001f, 0.001f, 0.001f}, {0.003f, 0.001f, 0.001f}, {0.002f, 0.005f, 0.002f}, {0.005f, 0.005f, 0.005f}};
  in.normals = {Eigen::Vector3f::UnitZ(), Eigen::Vector3f::UnitZ(), Eigen::Vector3f::UnitX(), tilted};
  const auto out = bp::subsample_oriented(in, 0.01, 30.0);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out.points[0].x(), (0.001f + 0.003f + 0.005f) / 3, 1e-6);  // the +z group and the tilted one
  EXPECT_NEAR(out.normals[0].norm(), 1.0f, 1e-5);
  EXPECT_NEAR(std::acos(out.normals[0].z()) * 180 / M_PI, 10.0 / 3, 0.1);  // mean of 0, 0, 10 degrees
  EXPECT_TRUE(out.normals[1].isApprox(Eigen::Vector3f::UnitX()));
  EXPECT_EQ(bp::subsample_oriented({}, 0.01, 30).size(), 0u);
}

TEST(OrientedPoints, NormalsOfAPlaneFaceTheViewpoint) {
  // A tilted plane n.p = 0.5 seen from the origin; every normal is +-n, turned to the origin.
  const Eigen::Vector3f n = Eigen::Vector3f(0.2f, -0.3f, -1.0f).normalized();
  const Eigen::Vector3f u = n.unitOrthogonal(), v = n.cross(u);
  std::vector<Eigen::Vector3f> points;
  for (int i = -20; i <= 20; ++i)
    for (int j = -20; j <= 20; ++j) points.push_back(-0.5f * n + 0.002f * (i * u + j * v));
  points.push_back({0.0f, 0.0f, 5.0f});  // a lone point: no neighbours, dropped
  const auto oriented = bp::estimate_normals(points, 0.006, Eigen::Vector3f::Zero(), 2);
  ASSERT_EQ(oriented.size(), points.size() - 1);
  for (const auto& m : oriented.normals) EXPECT_GT(m.dot(n), 0.9999f);  // n points towards the origin
}

TEST(ViewDatabase, OrientedSurfaceLiesOnTheMeshWithOutwardNormals) {
  // A box: every surface point is on a face, and its normal is that face's outward normal.
  bg::TriangleMesh box = bg::make_part("plate_with_holes").mesh;
  const auto& db = database("plate_with_holes");
  const auto& s = db.oriented_surface();
  ASSERT_GT(s.size(), 200u);
  // Against the mesh: each point's nearest dense surface sample is within a voxel, and a ray
  // from just outside the point, against its normal, hits the mesh right there.
  binpick::render::RayCaster caster;
  caster.add(box, Pose::Identity(), 0);
  caster.commit();
  int agreeing = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3 p = s.points[i].cast<double>(), n = s.normals[i].cast<double>();
    const auto hit = caster.intersect(p + 0.004 * n, -n, 0.008);
    agreeing += hit && std::abs(hit->distance - 0.004) < 0.0015 && std::abs(hit->normal.dot(n)) > 0.95;
  }
  EXPECT_GT(agreeing, 0.9 * static_cast<double>(s.size()));  // the rest: edges, where a voxel's mean normal tilts
}

TEST(PpfMatcher, TheModelFindsItselfMovedWithinOneQuantum) {
  // The scene is the model's own points moved by a known pose: the best pose is that pose
  // within the quantization (a rotation bin, a distance step).
  const auto& db = database("l_bracket");
  bp::PpfParams params;
  params.reference_stride = 2;
  const bp::PpfMatcher matcher(db.oriented_surface(), db.object_diameter(), params);
  const Pose T = camera_pose(1.1, Vec3(0.3, -1, 0.5), Vec3(0.02, -0.01, 0.6));
  bp::OrientedPoints scene;
  for (std::size_t i = 0; i < matcher.model().size(); ++i) {
    scene.points.push_back((T * matcher.model().points[i].cast<double>()).cast<float>());
    scene.normals.push_back((T.linear() * matcher.model().normals[i].cast<double>()).cast<float>());
  }
  const auto poses = matcher.match(scene);
  ASSERT_FALSE(poses.empty());
  const Pose found = to_pose(poses[0].T_scene_model);
  EXPECT_LT((found.translation() - T.translation()).norm(), 2 * matcher.step());
  EXPECT_LT(rotation_deg(found, T), 360.0 / params.rotation_bins);
}

TEST(PpfMatcher, RenderedObjectsWithNoiseAmongTheBestPoses) {
  // Three L-brackets rendered with the sensor's noise, apart: each one's pose is among the
  // ten best within a tenth of the diameter and 15 degrees (the ICP that follows converges
  // from there), up to its symmetries.
  const auto part = bg::make_part("l_bracket");
  const auto& db = database("l_bracket");
  const bp::PpfMatcher matcher(db.oriented_surface(), db.object_diameter());
  const std::vector<Pose> truth{camera_pose(0.4, Vec3(1, 0, 0), Vec3(-0.08, 0.0, 0.65)),
                                camera_pose(2.0, Vec3(0.2, 1, 0.3), Vec3(0.06, 0.05, 0.7)),
                                camera_pose(-1.2, Vec3(1, 1, 1), Vec3(0.05, -0.07, 0.62))};
  const auto points = capture(part.mesh, truth, true);
  const auto scene = bp::estimate_normals(points, 0.1 * db.object_diameter(), Eigen::Vector3f::Zero());
  const auto poses = matcher.match(scene);
  const auto group = bg::detect_symmetries(part.mesh).transformations(0.05);
  for (const auto& T : truth) {
    bool found = false;
    for (std::size_t i = 0; i < std::min<std::size_t>(10, poses.size()) && !found; ++i) {
      const Pose P = to_pose(poses[i].T_scene_model);
      for (const auto& S : group)
        found |= (P.translation() - (T * S).translation()).norm() < 0.1 * db.object_diameter() && rotation_deg(P, T * S) < 15;
    }
    EXPECT_TRUE(found) << "object at " << T.translation().transpose();
  }
}

TEST(PpfMatcher, SamePosesForAnyThreadCount) {
  const auto part = bg::make_part("hex_nut");
  const auto& db = database("hex_nut");
  const auto points = capture(part.mesh, {camera_pose(0.7, Vec3(1, 0.5, 0), Vec3(0.0, 0.0, 0.6)),
                                          camera_pose(2.1, Vec3(0, 1, 0.5), Vec3(0.03, 0.01, 0.62))}, true);
  const auto scene = bp::estimate_normals(points, 0.1 * db.object_diameter(), Eigen::Vector3f::Zero());
  bp::PpfParams one, three;
  one.num_threads = 1;
  three.num_threads = 3;
  const auto a = bp::PpfMatcher(db.oriented_surface(), db.object_diameter(), one).match(scene);
  const auto b = bp::PpfMatcher(db.oriented_surface(), db.object_diameter(), three).match(scene);
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].votes, b[i].votes);
    EXPECT_TRUE(a[i].T_scene_model == b[i].T_scene_model);
  }
}

TEST(PpfMatcher, BadInputIsRefused) {
  const auto& db = database("hex_nut");
  bp::OrientedPoints bad = db.oriented_surface();
  bad.normals[3] *= 2.0f;
  EXPECT_THROW(bp::PpfMatcher(bad, db.object_diameter()), binpick::InputError);
  EXPECT_THROW(bp::PpfMatcher(db.oriented_surface(), 0.0), binpick::InputError);
  bp::PpfParams params;
  params.rotation_bins = 40;  // more than the 32 bits of a vote mask
  EXPECT_THROW(bp::PpfMatcher(db.oriented_surface(), db.object_diameter(), params), binpick::InputError);
  // An empty scene gives no pose.
  EXPECT_TRUE(bp::PpfMatcher(db.oriented_surface(), db.object_diameter()).match({}).empty());
}

TEST(OrientedPoints, ACaptureAgreesWithTheOrientedSurfaceAtTheTruePose) {
  // Normals estimated from a noise-free capture, moved into the object frame by the true pose,
  // agree with the oriented surface's nearest normal (within 30 degrees), but near edges,
  // where the neighbourhood spans two faces (the channel's 3 mm flanges: about a tenth).
  const auto part = bg::make_part("u_channel");
  const auto& db = database("u_channel");
  const Pose T = camera_pose(0.9, Vec3(1, 0.2, 0), Vec3(0.0, 0.0, 0.6));
  const auto points = capture(part.mesh, {T}, false);
  const auto scene = bp::estimate_normals(points, 0.05 * db.object_diameter(), Eigen::Vector3f::Zero());
  const bp::NearestNeighbors surface(db.oriented_surface().points);
  const Eigen::Isometry3f T_object_camera = T.inverse().cast<float>();
  int near = 0, agree = 0;
  for (std::size_t i = 0; i < scene.size(); ++i) {
    const auto hit = surface.nearest(T_object_camera * scene.points[i], 0.002f);
    if (hit.index >= surface.size()) continue;
    ++near;
    agree += db.oriented_surface().normals[hit.index].dot(T_object_camera.linear() * scene.normals[i]) > std::cos(M_PI / 6);
  }
  EXPECT_GT(near, 0.95 * static_cast<double>(scene.size()));
  EXPECT_GT(agree, 0.85 * near);
}
