#pragma once
// Test helper for real scans: the dominant plane (PCL RANSAC, 1 cm inliers) as the "bin
// bottom", and a bin-shaped region standing on it.
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "../src/internal/pcl_cloud.hpp"
#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/types.hpp"

namespace binpick::test {

struct DominantPlane {
  Vec3 normal = Vec3::UnitZ();  ///< towards the camera (negative z in the camera frame)
  double offset = 0;            ///< normal . p + offset = 0
  Vec3 inlier_centroid = Vec3::Zero();
  bool found = false;
};

inline DominantPlane dominant_plane(const std::vector<Eigen::Vector3f>& points) {
  auto cloud = std::make_shared<Cloud>();
  for (const auto& p : points)
    if (p.allFinite()) cloud->push_back(Point(p.x(), p.y(), p.z()));
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setModelType(pcl::SACMODEL_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setDistanceThreshold(0.01);
  sac.setInputCloud(cloud);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients plane;
  sac.segment(inliers, plane);
  DominantPlane d;
  if (plane.values.size() != 4 || inliers.indices.empty()) return d;
  d.found = true;
  d.normal = Vec3(plane.values[0], plane.values[1], plane.values[2]);
  d.offset = plane.values[3];
  if (d.normal.z() > 0) d.normal = -d.normal, d.offset = -d.offset;
  for (int i : inliers.indices) d.inlier_centroid += (*cloud)[static_cast<std::size_t>(i)].getVector3fMap().cast<double>();
  d.inlier_centroid /= static_cast<double>(inliers.indices.size());
  return d;
}

/// A region of `inner_size` standing on the plane, its bottom centred where `centre` projects.
inline geometry::Bin region_on(const DominantPlane& plane, const Vec3& centre, const Vec3& inner_size) {
  geometry::Bin region;
  region.inner_size = inner_size;
  region.T_world_bin.linear() = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), plane.normal).toRotationMatrix();
  region.T_world_bin.translation() = centre - (plane.normal.dot(centre) + plane.offset) * plane.normal;
  return region;
}

}  // namespace binpick::test
