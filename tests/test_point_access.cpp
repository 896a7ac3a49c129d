// The templated algorithms on a robot program's own point types: a struct with double
// members x, y, z and an intensity, a packed struct read through a PointAccess
// specialisation, and PCL's PointXYZ in a pcl::PointCloud. Reference: the same algorithms
// on the same positions as Eigen::Vector3f (the library's instantiation, which the other
// suites test against brute force, FLANN and PCL): results must be identical.
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include <gtest/gtest.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "binpick/perception/nearest_neighbors.hpp"
#include "binpick/perception/point_to_point_icp.hpp"
#include "binpick/perception/unchanged_segments.hpp"
#include "binpick/perception/view_coverage.hpp"
#include "binpick/planning/swept_volume.hpp"

namespace {

struct RobotPoint {  // members read by PointAccess's generic x, y, z rule
  double x = 0, y = 0, z = 0;
  std::uint16_t intensity = 0;
};

struct PackedPoint {  // needs a specialisation
  float xyz[3] = {0, 0, 0};
  int id = 0;
};

}  // namespace

template <>
struct binpick::PointAccess<PackedPoint> {
  static Eigen::Vector3f position(const PackedPoint& p) { return {p.xyz[0], p.xyz[1], p.xyz[2]}; }
};

namespace {

namespace bp = binpick::perception;

static_assert(binpick::detail::IsPoint<RobotPoint>::value && binpick::detail::IsPoint<PackedPoint>::value &&
              binpick::detail::IsPoint<pcl::PointXYZ>::value && binpick::detail::IsPoint<Eigen::Vector3f>::value);
static_assert(!binpick::detail::IsPoint<float>::value && !binpick::detail::IsPoint<Eigen::Vector3d>::value);

// A wavy surface 0.8 m below a camera looking down, sampled on a jittered raster (scan
// order); `lift` moves the points of the first quarter of columns up.
std::vector<Eigen::Vector3f> surface(int columns, int rows, unsigned seed, float lift) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(0.0f, 1.0f);
  std::vector<Eigen::Vector3f> points;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c) {
      const float x = -0.2f + 0.4f * (static_cast<float>(c) + jitter(rng)) / static_cast<float>(columns);
      const float y = -0.15f + 0.3f * (static_cast<float>(r) + jitter(rng)) / static_cast<float>(rows);
      const float z = 0.03f + 0.02f * std::sin(40.0f * x) * std::cos(30.0f * y) + (c < columns / 4 ? lift : 0.0f);
      points.emplace_back(x, y, z);
    }
  return points;
}

std::vector<RobotPoint> as_robot_points(const std::vector<Eigen::Vector3f>& points) {
  std::vector<RobotPoint> out;
  for (std::size_t i = 0; i < points.size(); ++i)
    out.push_back({points[i].x(), points[i].y(), points[i].z(), static_cast<std::uint16_t>(i)});
  return out;
}

std::vector<PackedPoint> as_packed_points(const std::vector<Eigen::Vector3f>& points) {
  std::vector<PackedPoint> out;
  for (std::size_t i = 0; i < points.size(); ++i) out.push_back({{points[i].x(), points[i].y(), points[i].z()}, static_cast<int>(i)});
  return out;
}

TEST(PointAccess, KdTreeOfAUsersPointsAnswersAsTheEigenOne) {
  const auto points = surface(60, 45, 1, 0.0f);
  const bp::NearestNeighbors reference(points);
  const bp::NearestNeighbors robot(as_robot_points(points)), packed(as_packed_points(points), 2);
  pcl::PointCloud<pcl::PointXYZ> cloud;
  for (const auto& p : points) cloud.push_back({p.x(), p.y(), p.z()});
  const bp::NearestNeighbors from_pcl(cloud.points);
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-0.25f, 0.25f);
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector3f p(u(rng), u(rng), 0.03f + 0.2f * u(rng));
    const auto expected = reference.nearest(p);
    for (const auto* tree : {&robot, &packed, &from_pcl}) {
      const auto hit = tree->nearest(p);
      EXPECT_EQ(hit.index, expected.index);
      EXPECT_EQ(hit.squared_distance, expected.squared_distance);
    }
    EXPECT_EQ(robot.within(p, 0.01f).size(), reference.within(p, 0.01f).size());
  }
  EXPECT_THROW(bp::NearestNeighbors(std::vector<RobotPoint>{}), binpick::InputError);
  EXPECT_THROW(bp::NearestNeighbors(std::vector<RobotPoint>{{NAN, 0, 0, 0}}), binpick::InputError);
}

TEST(PointAccess, IcpOnAUsersPointsIsTheEigenResult) {
  const auto target = surface(40, 30, 3, 0.0f);
  std::vector<Eigen::Vector3f> source;
  const Eigen::Affine3f moved = Eigen::Translation3f(0.004f, -0.003f, 0.002f) * Eigen::AngleAxisf(0.03f, Eigen::Vector3f::UnitZ());
  for (std::size_t i = 0; i < target.size(); i += 7) source.push_back(moved * target[i]);
  const bp::IcpParams params;
  const auto expected = bp::PointToPointIcp(target).align(source, Eigen::Matrix4f::Identity(), params);
  const auto robot = bp::PointToPointIcp(as_robot_points(target)).align(as_packed_points(source), Eigen::Matrix4f::Identity(), params);
  EXPECT_EQ(robot.iterations, expected.iterations);
  EXPECT_EQ(robot.converged, expected.converged);
  EXPECT_TRUE(robot.T_target_source.isApprox(expected.T_target_source, 0.0f));
  // And it is an alignment: back within 0.5 mm of where the source came from.
  EXPECT_LT((robot.T_target_source.topRightCorner<3, 1>() - moved.inverse().translation()).norm(), 5e-4f);
}

TEST(PointAccess, Algorithm1OnAUsersPointsCarriesTheirFieldsIntoTheMergedCloud) {
  // Previous and current captures of one surface, with a quarter lifted 2 cm in the current
  // one; 8 segments, column bands. The user's points carry their index as intensity.
  const int columns = 80, rows = 60;
  const auto previous = surface(columns, rows, 4, 0.0f), current = surface(columns, rows, 5, 0.02f);
  std::vector<int> labels;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c) labels.push_back(c * 8 / columns);
  const Eigen::Vector3f sensor(0, 0, 0.8f);
  binpick::Pose T_world_camera = binpick::Pose::Identity();
  T_world_camera.translation() = sensor.cast<double>();
  T_world_camera.linear() = Eigen::AngleAxisd(M_PI, binpick::Vec3::UnitX()).toRotationMatrix();  // looking down
  std::vector<Eigen::Vector3f> current_camera;
  for (const auto& p : current) current_camera.push_back(T_world_camera.inverse().cast<float>() * p);
  const auto coverage = bp::ViewCoverage::of_capture(current_camera, T_world_camera, 0.01f);
  const auto user_coverage = bp::ViewCoverage::of_capture(as_robot_points(current_camera), T_world_camera, 0.01f);
  EXPECT_EQ(user_coverage.measured, coverage.measured);
  EXPECT_EQ(user_coverage.nearest, coverage.nearest);

  const bp::MergeParams params;
  const auto expected = bp::merge_unchanged_segments(previous, labels, current, params, sensor, nullptr, &coverage);
  const auto mine = bp::merge_unchanged_segments(as_robot_points(previous), labels, as_robot_points(current), params, sensor,
                                                 nullptr, &user_coverage);
  ASSERT_EQ(mine.segments.size(), expected.segments.size());
  int merged = 0;
  for (std::size_t t = 0; t < expected.segments.size(); ++t) {
    EXPECT_EQ(mine.segments[t].near, expected.segments[t].near);
    EXPECT_EQ(mine.segments[t].far, expected.segments[t].far);
    EXPECT_EQ(mine.segments[t].merged, expected.segments[t].merged);
    merged += expected.segments[t].merged;
  }
  EXPECT_EQ(merged, 6);  // the two lifted bands changed, the other six did not
  EXPECT_EQ(mine.source, expected.source);
  ASSERT_EQ(mine.points.size(), expected.points.size());
  ASSERT_GT(mine.points.size(), current.size());
  for (std::size_t i = 0; i < mine.points.size(); ++i) {
    const RobotPoint& p = mine.points[i];
    EXPECT_EQ(binpick::position_of(p), expected.points[i]);
    // The first points are the current capture's; the merged ones are copies of previous ones.
    const auto& origin = i < current.size() ? current : previous;
    EXPECT_EQ(origin[p.intensity], expected.points[i]);
  }
}

TEST(PointAccess, GripOfAUsersPointsIsTheEigenOne) {
  const auto target = surface(30, 20, 6, 0.0f);
  binpick::geometry::GripperGeometry gripper;
  binpick::Pose T_world_tool = binpick::Pose::Identity();
  T_world_tool.translation() = binpick::Vec3(0.01, 0.0, 0.025);  // fingertips below the surface
  T_world_tool.linear() = Eigen::AngleAxisd(M_PI, binpick::Vec3::UnitX()).toRotationMatrix();
  const binpick::Vec3 down(0, 0, -1);
  const auto expected = binpick::planning::grip_of(target, T_world_tool, 0.06, gripper, down);
  const auto mine = binpick::planning::grip_of(as_packed_points(target), T_world_tool, 0.06, gripper, down);
  EXPECT_EQ(mine.pad_depth, expected.pad_depth);
  EXPECT_EQ(mine.gravity_arm, expected.gravity_arm);
  EXPECT_GT(expected.pad_depth, 0.0);
  EXPECT_EQ(binpick::planning::centroid_of(as_robot_points(target)), binpick::planning::centroid_of(target));
}

}  // namespace
