// Perception: the ViewDatabase (42 rendered views, PCL descriptors, versioned file).
#include <algorithm>
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <pcl/features/crh.h>

#include "binpick/error.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/perception/global_descriptors.hpp"
#include "binpick/perception/view_database.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace bp = binpick::perception;
namespace bg = binpick::geometry;
using binpick::Vec3;

namespace {

const bp::ViewDatabase& bolt_database() {
  static const bp::ViewDatabase db = [] {
    bp::ViewDatabaseParams params;
    return bp::ViewDatabase::from_mesh(bg::make_part("hex_bolt").mesh, params);
  }();
  return db;
}

void expect_same(const bp::ViewDatabase& a, const bp::ViewDatabase& b) {
  ASSERT_EQ(a.views().size(), b.views().size());
  EXPECT_EQ(a.model_points(), b.model_points());
  EXPECT_DOUBLE_EQ(a.object_diameter(), b.object_diameter());
  for (std::size_t i = 0; i < a.views().size(); ++i) {
    const auto &va = a.views()[i], &vb = b.views()[i];
    EXPECT_TRUE(va.T_camera_object.isApprox(vb.T_camera_object, 1e-15));
    EXPECT_EQ(va.points, vb.points);
    EXPECT_EQ(va.descriptors.signatures, vb.descriptors.signatures);
    EXPECT_EQ(va.descriptors.centroids, vb.descriptors.centroids);
    EXPECT_EQ(va.descriptors.roll_histograms, vb.descriptors.roll_histograms);
  }
}

}  // namespace

TEST(LookAt, PointsTheOpticalAxisAtTheTarget) {
  for (const Vec3& eye : {Vec3(0.3, -0.2, 0.5), Vec3(0, 0, 1), Vec3(0, 0, -1), Vec3(1, 0, 0)}) {
    const auto T = bp::look_at(eye, Vec3(0.01, 0.02, 0.0));
    EXPECT_TRUE(T.linear().isUnitary(1e-12));
    EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
    const Vec3 target_in_camera = T.inverse() * Vec3(0.01, 0.02, 0.0);
    EXPECT_NEAR(target_in_camera.x(), 0.0, 1e-12);
    EXPECT_NEAR(target_in_camera.y(), 0.0, 1e-12);
    EXPECT_NEAR(target_in_camera.z(), (eye - Vec3(0.01, 0.02, 0)).norm(), 1e-12);
  }
}

TEST(VoxelDownsample, OnePointPerOccupiedVoxel) {
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) points.emplace_back(0.001f * static_cast<float>(i) + 0.0005f, 0.001f * static_cast<float>(j) + 0.0005f, 0.0f);
  points.emplace_back(NAN, 0.f, 0.f);
  EXPECT_EQ(bp::voxel_downsample(points, 0.005).size(), 4u);  // a 1 cm square in 5 mm voxels
  EXPECT_TRUE(bp::voxel_downsample({}, 0.005).empty());
}

TEST(ViewDatabase, Has42ViewsFromDistinctDirectionsLookingAtTheObject) {
  const auto& db = bolt_database();
  ASSERT_EQ(db.views().size(), 42u);
  const double distance = db.params().distance;
  std::vector<Vec3> directions;
  int described = 0;
  for (const auto& v : db.views()) {
    // The object centre (the part frame's origin) lies on the optical axis at `distance`.
    const Vec3 centre_in_camera = v.T_camera_object.translation();
    EXPECT_NEAR(centre_in_camera.x(), 0.0, 1e-9);
    EXPECT_NEAR(centre_in_camera.y(), 0.0, 1e-9);
    EXPECT_NEAR(centre_in_camera.z(), distance, 1e-9);
    directions.push_back(v.T_camera_object.inverse().translation().normalized());
    described += v.descriptors.size() > 0;
    EXPECT_GT(v.points.size(), 20u);
  }
  for (std::size_t i = 0; i < directions.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) EXPECT_LT(directions[i].dot(directions[j]), 0.99) << i << " " << j;
  EXPECT_GE(described, 38);
}

TEST(ViewDatabase, ViewPointsLieOnTheMesh) {
  const auto& db = bolt_database();
  const auto mesh = bg::make_part("hex_bolt").mesh;
  // The object's bounding box, grown by the voxel size, holds every view point.
  auto box = mesh.bounds();
  box.extend(box.min() - Vec3::Constant(db.params().voxel_size));
  box.extend(box.max() + Vec3::Constant(db.params().voxel_size));
  for (const auto& v : db.views())
    for (const auto& p : v.points) ASSERT_TRUE(box.contains(v.T_camera_object.inverse() * p.cast<double>()));
  EXPECT_GT(db.model_points().size(), 200u);
  EXPECT_NEAR(db.object_diameter(), mesh.diameter(), 1e-12);
}

TEST(ViewDatabase, DescriptorsAreSaneHistograms) {
  for (const auto& v : bolt_database().views())
    for (std::size_t k = 0; k < v.descriptors.size(); ++k) {
      float sum = 0;
      for (float x : v.descriptors.signatures[k]) {
        ASSERT_TRUE(std::isfinite(x));
        ASSERT_GE(x, 0.0f);
        sum += x;
      }
      EXPECT_GT(sum, 0.0f);
      // Centroids lie near the object centre in the camera frame.
      EXPECT_LT((v.descriptors.centroids[k].cast<double>() - v.T_camera_object.translation()).norm(), 0.05);
    }
}

TEST(ViewDatabase, SameDatabaseForAnyThreadCount) {
  bp::ViewDatabaseParams params;
  params.num_threads = 1;
  const auto one = bp::ViewDatabase::from_mesh(bg::make_part("hex_bolt").mesh, params);
  expect_same(one, bolt_database());
}

TEST(ViewDatabase, SaveLoadRoundTrip) {
  const binpick::test::TempDir dir;
  bolt_database().save(dir.path() / "bolt.views");
  expect_same(bp::ViewDatabase::load(dir.path() / "bolt.views"), bolt_database());
}

TEST(ViewDatabase, CorruptForeignOrOtherVersionFilesAreRejected) {
  const binpick::test::TempDir dir;
  const auto path = dir.path() / "bolt.views";
  bolt_database().save(path);
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  auto expect_error = [&](const std::string& content, const std::string& what) {
    std::ofstream(dir.path() / "bad.views", std::ios::binary) << content;
    try {
      bp::ViewDatabase::load(dir.path() / "bad.views");
      ADD_FAILURE() << what;
    } catch (const binpick::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x5a);
  expect_error(flipped, "checksum");
  expect_error(bytes.substr(0, bytes.size() - 10), "size mismatch");
  std::string version = bytes;
  version[8] = 9;
  expect_error(version, "version");
  expect_error("solid cube\nendsolid\n", "not a binpick view database");
  EXPECT_THROW(bp::ViewDatabase::load(dir.path() / "missing.views"), binpick::InputError);
}

TEST(ViewDatabase, RejectsBadParameters) {
  bp::ViewDatabaseParams params;
  params.distance = 0.01;
  EXPECT_THROW(bp::ViewDatabase::from_mesh(bg::make_part("hex_bolt").mesh, params), binpick::InputError);
  EXPECT_THROW(bp::ViewDatabase::from_mesh(bg::TriangleMesh{}, {}), binpick::InputError);
  EXPECT_THROW(bp::ViewDatabase::from_recorded({}, {}), binpick::InputError);
}

TEST(ViewDatabase, SmallPartsGetParametersScaledToThem) {
  // An M8 nut (1.7 cm) seen from 0.6 m: 3 mm view voxels leave it without a smooth region of 50
  // points, so the default database has no descriptor at all; the scaled one describes most views.
  const auto nut = bg::make_part("hex_nut", 9173).mesh;
  bp::ViewDatabaseParams defaults;
  defaults.icosphere_level = 0;
  const auto plain = bp::ViewDatabase::from_mesh(nut, defaults);
  std::size_t unscaled = 0;
  for (const auto& v : plain.views()) unscaled += v.descriptors.size();
  EXPECT_EQ(unscaled, 0u);
  const auto scaled = bp::scaled_to_object(defaults, nut);
  EXPECT_NEAR(scaled.voxel_size, std::max(nut.diameter() / 20, 0.6 / defaults.intrinsics.fx), 1e-12);
  EXPECT_LT(scaled.descriptors.normal_radius, nut.diameter() / 4);
  const auto db = bp::ViewDatabase::from_mesh(nut, scaled);
  int described = 0;
  for (const auto& v : db.views()) described += v.descriptors.size() > 0;
  EXPECT_GE(described, 10);  // of 12
  // Parts of 6 cm and more keep the defaults (the bundled parts' databases are unchanged).
  for (const auto& name : {"l_bracket", "hex_bolt", "flanged_cylinder", "pipe_elbow"}) {
    const auto p = bp::scaled_to_object(defaults, bg::make_part(name).mesh);
    EXPECT_EQ(p.voxel_size, defaults.voxel_size) << name;
    EXPECT_EQ(p.descriptors.normal_radius, defaults.descriptors.normal_radius) << name;
    EXPECT_EQ(p.descriptors.min_region_points, defaults.descriptors.min_region_points) << name;
  }
}

TEST(ViewDatabase, FromARecordedRealScan) {
  BINPICK_REQUIRE_REAL_DATA("pcl/milk.pcd");
  // milk.pcd is cropped out of the Kinect scene, so its pose in that camera is the identity.
  const auto capture = binpick::io::load_capture(external_path);
  bp::RecordedView view;
  for (const auto& p : capture.points) view.points.push_back(p);
  const auto db = bp::ViewDatabase::from_recorded({view}, {});
  ASSERT_EQ(db.views().size(), 1u);
  EXPECT_GE(db.views()[0].descriptors.size(), 1u);
  EXPECT_GT(db.object_diameter(), 0.1);  // a milk carton is about 0.2 m tall
  EXPECT_LT(db.object_diameter(), 0.4);
}

TEST(ViewDatabase, OurCvfhOptionGivesDescriptorsToo) {
  bp::ViewDatabaseParams params;
  params.descriptors.our_cvfh = true;
  const auto db = bp::ViewDatabase::from_mesh(bg::make_part("hex_bolt").mesh, params);
  int described = 0;
  for (const auto& v : db.views()) described += v.descriptors.size() > 0;
  EXPECT_GE(described, 38);
  // OUR-CVFH signatures differ from CVFH ones for the same view.
  EXPECT_NE(db.views()[0].descriptors.signatures, bolt_database().views()[0].descriptors.signatures);
}

TEST(CameraRollHistogram, MatchesPclsCrhEstimation) {
  // Normals of a curved patch seen off the optical axis, and the same through PCL.
  std::vector<Eigen::Vector3f> normals;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  auto pcl_normals = std::make_shared<pcl::PointCloud<pcl::Normal>>();
  std::uint64_t s = 11;
  const auto uniform = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<float>(static_cast<double>(s >> 11) * 0x1.0p-53);
  };
  for (int i = 0; i < 400; ++i) {
    const Eigen::Vector3f n = Eigen::Vector3f(uniform() - 0.5f, uniform() - 0.5f, -1.0f + 0.3f * uniform()).normalized();
    normals.push_back(n);
    cloud->push_back(pcl::PointXYZ(0.1f * uniform(), 0.1f * uniform(), 0.6f));
    pcl::Normal pn;
    pn.normal_x = n.x(), pn.normal_y = n.y(), pn.normal_z = n.z();
    pcl_normals->push_back(pn);
  }
  for (const Eigen::Vector3f& centroid : {Eigen::Vector3f(0.05f, -0.03f, 0.6f), Eigen::Vector3f(0.0f, 0.0f, 0.5f)}) {
    pcl::CRHEstimation<pcl::PointXYZ, pcl::Normal, pcl::Histogram<90>> crh;
    crh.setInputCloud(cloud);
    crh.setInputNormals(pcl_normals);
    Eigen::Vector4f c(centroid.x(), centroid.y(), centroid.z(), 1.0f);
    crh.setCentroid(c);
    pcl::PointCloud<pcl::Histogram<90>> reference;
    crh.compute(reference);
    ASSERT_EQ(reference.size(), 1u);
    const auto ours = bp::camera_roll_histogram(normals, centroid);
    ASSERT_TRUE(ours);
    for (int k = 0; k < 90; ++k) EXPECT_NEAR((*ours)[static_cast<std::size_t>(k)], reference[0].histogram[k], 2e-6) << "bin " << k;
  }
  EXPECT_FALSE(bp::camera_roll_histogram({Eigen::Vector3f(0, 0, -1)}, Eigen::Vector3f(0, 0, 0.5f))) << "no normal across the axis";
  EXPECT_FALSE(bp::camera_roll_histogram({}, Eigen::Vector3f(0, 0, 0.5f)));
}
