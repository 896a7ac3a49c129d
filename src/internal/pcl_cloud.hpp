#pragma once
// Internal: the PCL cloud type the perception code hands to PCL's algorithms. Public headers
// carry points as std::vector<Eigen::Vector3f>; PCL's types stay in src/.
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

namespace binpick {

using Point = pcl::PointXYZ;
using Cloud = pcl::PointCloud<Point>;

}  // namespace binpick
