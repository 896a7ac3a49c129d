#pragma once
// Internal: the stages of segmentation (binpick/perception/segmentation.hpp) that its sources
// share: the bin's crop and bottom (bin_crop.cpp), the segmenters (segmenters.cpp) and the
// refinement of their segments to one object's size (segment_refinement.cpp).
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <pcl/PointIndices.h>

#include "binpick/perception/segmentation.hpp"
#include "internal/pcl_cloud.hpp"

namespace binpick::perception::detail {

using CloudPtr = std::shared_ptr<Cloud>;

/// @throws InputError for a voxel size, cluster tolerance or min_points that is not > 0
void check_segmentation_params(const SegmentationParams& p);

/// Stages 1-3 (crop, downsampling, bottom) in the bin frame; `in_bin` receives the cropped
/// input (bin frame, NaN outside), `bottom` the bottom plane (bin frame).
ObjectPoints extract_in_bin(const std::vector<Eigen::Vector3f>& points_world, const geometry::Bin& bin, const SegmentationParams& p,
                            std::vector<Eigen::Vector3f>& in_bin, Eigen::Vector4d& bottom);

/// Stage 4, the paper's: PCL's Euclidean clusters of at least min_points.
std::vector<pcl::PointIndices> euclidean_clusters(const CloudPtr& cloud, const SegmentationParams& p);
/// A cluster's points (indices into `all`) split by PCL region growing on normals.
std::vector<std::vector<int>> region_growing_split(const Cloud& all, const std::vector<int>& cluster, const SegmentationParams& p);
/// A cluster's points (indices into `all`) split by LCCP at concave edges.
std::vector<std::vector<int>> lccp_split(const Cloud& all, const std::vector<int>& cluster, const SegmentationParams& p);
/// Region growing's fragments that still do not fit one object, split by LCCP.
std::vector<std::vector<int>> lccp_oversized(const Cloud& all, std::vector<std::vector<int>> fragments, const SegmentationParams& p);

/// The largest diameter of a segment that fits the object (two voxels for noise).
double largest_fitting_diameter(const SegmentationParams& p);
bool fits_object(const std::vector<Eigen::Vector3f>& points, const SegmentationParams& p);
/// A piece no segmenter could cut to one object's size partitioned by k-means.
std::vector<std::vector<int>> split_oversized(const std::vector<Eigen::Vector3f>& points, std::vector<int> piece,
                                              const SegmentationParams& p);
/// Stage 5: greedy merging of the closest fragments whose union still fits one object.
void merge_fragments(std::vector<std::vector<Eigen::Vector3f>>& segments, std::vector<std::vector<int>>& indices,
                     const SegmentationParams& p);

}  // namespace binpick::perception::detail
