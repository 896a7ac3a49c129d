#pragma once
// Internal: PCL's search interface over binpick's NearestNeighbors, so that PCL's Euclidean
// clustering, normal estimation and region growing run unchanged without FLANN's per-query
// OpenMP region (~70 % of a 13k-point clustering here). Sorted results (the default) are
// ordered by distance, ties by index.
#include <memory>
#include <string>

#include <pcl/search/search.h>

#include "binpick/perception/nearest_neighbors.hpp"

namespace binpick::perception::detail {

class NeighborSearch final : public pcl::search::Search<pcl::PointXYZ> {
 public:
  NeighborSearch() : pcl::search::Search<pcl::PointXYZ>("binpick::NearestNeighbors", true) {}

  void setInputCloud(const PointCloudConstPtr& cloud, const IndicesConstPtr& indices = IndicesConstPtr()) override {
    input_ = cloud;
    indices_ = indices;
    std::vector<Eigen::Vector3f> points;
    points.reserve(indices ? indices->size() : cloud->size());
    index_.clear();
    const auto add = [&](pcl::index_t i) {
      const auto p = (*cloud)[static_cast<std::size_t>(i)].getVector3fMap();
      if (!p.allFinite()) return;
      points.push_back(p);
      index_.push_back(i);
    };
    if (indices)
      for (pcl::index_t i : *indices) add(i);
    else
      for (std::size_t i = 0; i < cloud->size(); ++i) add(static_cast<pcl::index_t>(i));
    tree_ = points.empty() ? nullptr : std::make_unique<NearestNeighbors>(points);
  }

  int nearestKSearch(const pcl::PointXYZ& point, int k, pcl::Indices& indices, std::vector<float>& distances) const override {
    indices.clear();
    distances.clear();
    if (!tree_ || k <= 0) return 0;
    return copy(tree_->k_nearest(point.getVector3fMap(), static_cast<std::size_t>(k)), 0, indices, distances);
  }

  int radiusSearch(const pcl::PointXYZ& point, double radius, pcl::Indices& indices, std::vector<float>& distances,
                   unsigned int max_nn = 0) const override {
    indices.clear();
    distances.clear();
    if (!tree_) return 0;
    return copy(tree_->within(point.getVector3fMap(), static_cast<float>(radius), sorted_results_), max_nn, indices,
                distances);
  }

 private:
  int copy(const std::vector<NearestNeighbors::Hit>& hits, unsigned int max_nn, pcl::Indices& indices,
           std::vector<float>& distances) const {
    const std::size_t n = max_nn > 0 ? std::min<std::size_t>(max_nn, hits.size()) : hits.size();
    indices.reserve(n);
    distances.reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      indices.push_back(index_[hits[i].index]);
      distances.push_back(hits[i].squared_distance);
    }
    return static_cast<int>(n);
  }

  std::unique_ptr<NearestNeighbors> tree_;
  pcl::Indices index_;  // tree point -> cloud index
};

}  // namespace binpick::perception::detail
