// Stages 1-3 of segmentation: the crop to the bin's inner volume, voxel downsampling, the
// bin bottom (a RANSAC plane) and the flat parts on it.
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include <Eigen/Geometry>
#include <pcl/ModelCoefficients.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/segmentation/sac_segmentation.h>

#include "binpick/error.hpp"
#include "binpick/geometry/point_set.hpp"
#include "segmentation_steps.hpp"

namespace binpick::perception {
namespace {

using detail::CloudPtr;

// RANSAC's plane refit by least squares to the points within `distance` of it until it stops
// moving. PCL's own refinement (setOptimizeCoefficients) fits once to RANSAC's inliers, a
// tilted strip of the bottom when the best sample was tilted: it left planes 0.3 degrees off,
// a corner of a 40 cm bottom a millimetre above the plane, which the flat-part test then took
// for parts (Zoo.RandomPartSpreadOverTheBinIsRecognized, plate_with_holes seed 3539483416).
Eigen::Vector4d refit_plane(const Cloud& cloud, Eigen::Vector4d plane, double distance) {
  for (int iteration = 0; iteration < 10; ++iteration) {
    std::vector<Eigen::Vector3f> band;
    for (const auto& q : cloud)
      if (std::abs(plane.head<3>().dot(q.getVector3fMap().cast<double>()) + plane.w()) <= distance) band.push_back(q.getVector3fMap());
    if (band.size() < 3) return plane;
    const geometry::PrincipalAxes pca = geometry::principal_axes(band);
    Eigen::Vector3d normal = pca.axes.col(0);
    if (normal.dot(plane.head<3>()) < 0) normal = -normal;
    const Eigen::Vector4d refit(normal.x(), normal.y(), normal.z(), -normal.dot(pca.centroid));
    const bool settled = (refit - plane).cwiseAbs().maxCoeff() < 1e-7;
    plane = refit;
    if (settled) break;
  }
  return plane;
}

// The bin bottom: a RANSAC plane nearly perpendicular to the bin's z (bin frame), accepted
// when it lies near the known bottom; otherwise the known bottom itself. Returns the plane
// (unit normal up into the bin, offset): signed distance n.q + d.
Eigen::Vector4d fit_bottom(const CloudPtr& cloud, const SegmentationParams& p) {
  const Eigen::Vector4d known(0, 0, 1, 0);
  if (cloud->size() < 10) return known;
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
  sac.setMethodType(pcl::SAC_RANSAC);
  sac.setAxis(Eigen::Vector3f::UnitZ());
  sac.setEpsAngle(p.plane_max_tilt_deg * M_PI / 180.0);
  sac.setDistanceThreshold(p.plane_distance);
  sac.setMaxIterations(p.plane_iterations);
  sac.setInputCloud(cloud);
  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  sac.segment(inliers, coefficients);
  if (inliers.indices.empty() || coefficients.values.size() != 4) return known;
  Eigen::Vector4d plane(coefficients.values[0], coefficients.values[1], coefficients.values[2], coefficients.values[3]);
  plane = refit_plane(*cloud, plane / plane.head<3>().norm(), p.plane_distance);
  if (plane.z() < 0) plane = -plane;
  if (std::abs(plane.w()) > p.max_bottom_offset) return known;  // not the bottom: the top of flat parts
  return plane;
}

Eigen::Vector4d plane_in_world(const geometry::Bin& bin, const Eigen::Vector4d& plane_bin) {
  const Eigen::Vector3d n = bin.T_world_bin.linear() * plane_bin.head<3>();
  return Eigen::Vector4d(n.x(), n.y(), n.z(), plane_bin.w() - n.dot(bin.T_world_bin.translation()));
}

// The crop of stage 1: the bin's inner volume away from the walls, in the bin frame.
struct BinCrop {
  Eigen::Isometry3f T_bin_world;
  float hx, hy, top;
  BinCrop(const geometry::Bin& bin, const SegmentationParams& p)
      : T_bin_world(bin.T_world_bin.inverse().cast<float>()),
        hx(static_cast<float>(bin.inner_size.x() / 2 - p.wall_margin)),
        hy(static_cast<float>(bin.inner_size.y() / 2 - p.wall_margin)),
        top(static_cast<float>(bin.inner_size.z() + p.above_rim)) {}
  bool contains(const Eigen::Vector3f& q_bin) const {
    return std::abs(q_bin.x()) <= hx && std::abs(q_bin.y()) <= hy && q_bin.z() >= -0.01f && q_bin.z() <= top;
  }
};

// Which downsampled points (bin frame) are above the bottom plane: beyond plane_distance, or,
// for flat parts, by the mean height of the near-bottom points in the 3 x 3 voxel columns
// around them (a flat part thinner than the noise band stands out in the mean, not per point).
std::vector<bool> above_bottom(const Cloud& down, const Eigen::Vector4d& bottom, const SegmentationParams& p) {
  std::vector<bool> above(down.size());
  std::vector<double> height(down.size());
  for (std::size_t i = 0; i < down.size(); ++i) {
    height[i] = bottom.head<3>().dot(down[i].getVector3fMap().cast<double>()) + bottom.w();
    above[i] = height[i] > p.plane_distance;
  }
  if (!p.keep_flat_parts) return above;
  // Columns of one voxel over the bin's xy; the band's points, their heights summed per column.
  struct Column {
    double sum = 0;
    int count = 0;
  };
  std::unordered_map<std::uint64_t, Column> columns;
  const auto key = [&](const pcl::PointXYZ& q, int du, int dv) {  // (u, v) as two 32-bit halves
    const auto u = static_cast<std::int32_t>(std::floor(q.x / p.voxel_size)) + du;
    const auto v = static_cast<std::int32_t>(std::floor(q.y / p.voxel_size)) + dv;
    return static_cast<std::uint64_t>(static_cast<std::uint32_t>(u)) << 32 | static_cast<std::uint32_t>(v);
  };
  double sum2 = 0;
  int band = 0;
  for (std::size_t i = 0; i < down.size(); ++i) {
    if (std::abs(height[i]) > p.plane_distance) continue;
    Column& c = columns[key(down[i], 0, 0)];
    c.sum += height[i];
    ++c.count;
    sum2 += height[i] * height[i];
    ++band;
  }
  if (band < 10) return above;
  // The band's RMS height: the bottom's noise with its disparity steps (a median would see one
  // step only), a little more with flat parts in the band (which errs on the safe side).
  const double sigma = std::sqrt(sum2 / band);
  for (std::size_t i = 0; i < down.size(); ++i) {
    if (above[i] || std::abs(height[i]) > p.plane_distance) continue;
    double sum = 0;
    int count = 0;
    for (int du = -1; du <= 1; ++du)
      for (int dv = -1; dv <= 1; ++dv) {
        const auto it = columns.find(key(down[i], du, dv));
        if (it == columns.end()) continue;
        sum += it->second.sum;
        count += it->second.count;
      }
    const double mean = sum / count;
    above[i] = mean > 3 * sigma / std::sqrt(count);
  }
  return above;
}

}  // namespace

namespace detail {

void check_segmentation_params(const SegmentationParams& p) {
  if (!(p.voxel_size > 0) || !(p.cluster_tolerance > 0) || p.min_points < 1)
    throw InputError("parameter", "segmentation", "voxel_size, cluster_tolerance and min_points must be > 0");
}

// Stages 1-3 in the bin frame; `in_bin` receives the cropped input (NaN outside).
ObjectPoints extract_in_bin(const std::vector<Eigen::Vector3f>& points_world, const geometry::Bin& bin,
                            const SegmentationParams& p, std::vector<Eigen::Vector3f>& in_bin, Eigen::Vector4d& bottom) {
  check_segmentation_params(p);
  ObjectPoints result;
  bottom = Eigen::Vector4d(0, 0, 1, 0);
  result.floor_world = plane_in_world(bin, bottom);
  const BinCrop crop(bin, p);

  // 1. Crop to the inner volume, away from the walls.
  in_bin.assign(points_world.size(), Eigen::Vector3f::Constant(NAN));
  auto cropped = std::make_shared<Cloud>();
  for (std::size_t i = 0; i < points_world.size(); ++i) {
    if (!points_world[i].allFinite()) continue;
    const Eigen::Vector3f q = crop.T_bin_world * points_world[i];
    if (!crop.contains(q)) continue;
    in_bin[i] = q;
    cropped->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
  }
  result.points_in_bin = static_cast<int>(cropped->size());
  if (cropped->empty()) return result;

  // 2. Voxel downsampling.
  auto down = std::make_shared<Cloud>();
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cropped);
  const auto leaf = static_cast<float>(p.voxel_size);
  grid.setLeafSize(leaf, leaf, leaf);
  grid.filter(*down);

  // 3. The bin bottom, and flat parts on it.
  bottom = fit_bottom(down, p);
  result.floor_world = plane_in_world(bin, bottom);
  const Eigen::Isometry3f T_world_bin = bin.T_world_bin.cast<float>();
  const std::vector<bool> object = above_bottom(*down, bottom, p);
  for (std::size_t i = 0; i < down->size(); ++i)
    if (object[i]) result.points.push_back(T_world_bin * (*down)[i].getVector3fMap());
  for (const auto& q : in_bin)
    if (q.allFinite() && bottom.head<3>().dot(q.cast<double>()) + bottom.w() <= p.plane_distance) ++result.bottom_points;
  return result;
}

}  // namespace detail

std::vector<Eigen::Vector3f> keep_in_bin_crop(const std::vector<Eigen::Vector3f>& points_world, const geometry::Bin& bin,
                                              const SegmentationParams& params) {
  const BinCrop crop(bin, params);
  std::vector<Eigen::Vector3f> kept;
  for (const auto& p : points_world)
    if (p.allFinite() && crop.contains(crop.T_bin_world * p)) kept.push_back(p);
  return kept;
}

ObjectPoints extract_object_points(const std::vector<Eigen::Vector3f>& points_world, const geometry::Bin& bin,
                                   const SegmentationParams& params) {
  std::vector<Eigen::Vector3f> in_bin;
  Eigen::Vector4d bottom;
  return detail::extract_in_bin(points_world, bin, params, in_bin, bottom);
}

}  // namespace binpick::perception
