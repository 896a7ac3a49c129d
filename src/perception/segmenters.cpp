// Stage 4 of segmentation: PCL's Euclidean clustering (the paper's), and the splits of
// clusters where touching objects meet: PCL region growing on normals, PCL's LCCP.
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

#include <pcl/features/normal_3d.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/region_growing.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include "binpick/detail/parallel.hpp"
#include "neighbor_search.hpp"
#include "segmentation_steps.hpp"

namespace binpick::perception {
namespace {

// The points of [0, n) in chunks of 256, in parallel: each index is processed once.
template <typename Fn>
void for_each_point(std::size_t n, int threads, Fn&& fn) {
  constexpr std::size_t kChunk = 256;
  binpick::detail::parallel_for(static_cast<int>((n + kChunk - 1) / kChunk), threads, [&](int c) {
    const std::size_t begin = static_cast<std::size_t>(c) * kChunk;
    for (std::size_t i = begin; i < std::min(n, begin + kChunk); ++i) fn(i);
  });
}

// pcl::NormalEstimation's result (pcl::computePointNormal over the neighbours within `radius`,
// turned towards the origin; NaN without neighbours), its points in parallel.
pcl::PointCloud<pcl::Normal>::Ptr estimate_normals(const Cloud& cloud, const detail::NeighborSearch& tree, double radius,
                                                   int threads) {
  auto normals = std::make_shared<pcl::PointCloud<pcl::Normal>>();
  normals->resize(cloud.size());
  for_each_point(cloud.size(), threads, [&](std::size_t i) {
    pcl::Indices neighbours;
    std::vector<float> distances;
    Eigen::Vector4f plane;
    auto& n = (*normals)[i];
    if (tree.radiusSearch(cloud[i], radius, neighbours, distances) == 0 ||
        !pcl::computePointNormal(cloud, neighbours, plane, n.curvature)) {
      n.normal_x = n.normal_y = n.normal_z = n.curvature = std::numeric_limits<float>::quiet_NaN();
      return;
    }
    pcl::flipNormalTowardsViewpoint(cloud[i], 0.0f, 0.0f, 0.0f, plane[0], plane[1], plane[2]);
    n.normal_x = plane[0], n.normal_y = plane[1], n.normal_z = plane[2];
  });
  normals->is_dense = std::all_of(normals->begin(), normals->end(), [](const pcl::Normal& n) { return std::isfinite(n.curvature); });
  return normals;
}

// pcl::RegionGrowing with its k-nearest-neighbour lists found in parallel (the regions are
// PCL's: the lists are the same).
class ParallelRegionGrowing final : public pcl::RegionGrowing<pcl::PointXYZ, pcl::Normal> {
 public:
  explicit ParallelRegionGrowing(int threads) : threads_(threads) {}

 protected:
  void findPointNeighbours() override {
    point_neighbours_.assign(input_->size(), {});
    for_each_point(indices_->size(), threads_, [&](std::size_t i) {
      std::vector<float> distances;
      search_->nearestKSearch(static_cast<pcl::index_t>(i), neighbour_number_, point_neighbours_[static_cast<std::size_t>((*indices_)[i])],
                              distances);
    });
  }

 private:
  int threads_;
};

}  // namespace

namespace detail {

std::vector<pcl::PointIndices> euclidean_clusters(const CloudPtr& cloud, const SegmentationParams& p) {
  auto tree = std::make_shared<detail::NeighborSearch>();
  tree->setSortedResults(false);  // clustering does not need the order
  tree->setInputCloud(cloud);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(p.cluster_tolerance);
  ec.setMinClusterSize(p.min_points);
  ec.setMaxClusterSize(p.max_points);
  ec.setSearchMethod(tree);
  ec.setInputCloud(cloud);
  std::vector<pcl::PointIndices> clusters;
  ec.extract(clusters);
  return clusters;
}

// Region growing on one cluster's points (indices into `all`); fragments as indices into `all`.
std::vector<std::vector<int>> region_growing_split(const Cloud& all, const std::vector<int>& cluster,
                                                   const SegmentationParams& p) {
  auto cloud = std::make_shared<Cloud>();
  for (int i : cluster) cloud->push_back(all[static_cast<std::size_t>(i)]);
  auto tree = std::make_shared<detail::NeighborSearch>();
  tree->setInputCloud(cloud);
  const auto normals = estimate_normals(*cloud, *tree, p.normal_radius, p.num_threads);
  ParallelRegionGrowing rg(p.num_threads);
  rg.setMinClusterSize(p.min_points);
  rg.setMaxClusterSize(p.max_points);
  rg.setSearchMethod(tree);
  rg.setNumberOfNeighbours(p.neighbours);
  rg.setInputCloud(cloud);
  rg.setInputNormals(normals);
  rg.setSmoothnessThreshold(static_cast<float>(p.smoothness_deg * M_PI / 180.0));
  rg.setCurvatureThreshold(static_cast<float>(p.curvature_threshold));
  std::vector<pcl::PointIndices> regions;
  rg.extract(regions);
  std::vector<std::vector<int>> fragments;
  for (const auto& r : regions) {
    fragments.emplace_back();
    for (int i : r.indices) fragments.back().push_back(cluster[static_cast<std::size_t>(i)]);
  }
  return fragments;
}

// LCCP (Stein et al., "Object Partitioning using Local Convexity", CVPR 2014) on one
// cluster's points: supervoxels (PCL's, on position and normal), joined across convex or
// smooth edges, cut at concave ones; fragments as indices into `all`.
std::vector<std::vector<int>> lccp_split(const Cloud& all, const std::vector<int>& cluster, const SegmentationParams& p) {
  // Supervoxel normals are turned towards the origin: the cloud is shifted to put it far above.
  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  for (int i : cluster) centroid += all[static_cast<std::size_t>(i)].getVector3fMap();
  const Eigen::Vector3f viewpoint = centroid / static_cast<float>(cluster.size()) + 10.0f * p.up_world.cast<float>();
  auto cloud = std::make_shared<Cloud>();
  for (int i : cluster) {
    const Eigen::Vector3f q = all[static_cast<std::size_t>(i)].getVector3fMap() - viewpoint;
    cloud->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));
  }
  const auto voxel = static_cast<float>(p.voxel_size), seed = static_cast<float>(p.seed_resolution);
  pcl::SupervoxelClustering<pcl::PointXYZ> supervoxels(voxel, seed);
  supervoxels.setUseSingleCameraTransform(false);
  supervoxels.setInputCloud(cloud);
  supervoxels.setColorImportance(0.0f);
  supervoxels.setSpatialImportance(1.0f);
  supervoxels.setNormalImportance(4.0f);
  std::map<std::uint32_t, pcl::Supervoxel<pcl::PointXYZ>::Ptr> clusters;
  supervoxels.extract(clusters);
  std::multimap<std::uint32_t, std::uint32_t> adjacency;
  supervoxels.getSupervoxelAdjacency(adjacency);
  auto labeled = supervoxels.getLabeledCloud();
  // PCL's own grouping walks a graph whose vertices are ordered by their addresses, so its
  // segments change from run to run; here the convex (valid) edges PCL found are joined into
  // components, each named by its lowest supervoxel label, and components of fewer than 3
  // supervoxels join their largest neighbour (ties: the lowest label), smallest label first.
  std::map<std::uint32_t, std::uint32_t> parent;
  for (const auto& [label, supervoxel] : clusters) parent[label] = label;
  const auto root = [&](std::uint32_t l) {
    while (parent[l] != l) l = parent[l] = parent[parent[l]];
    return l;
  };
  const auto join = [&](std::uint32_t a, std::uint32_t b) {
    a = root(a), b = root(b);
    parent[std::max(a, b)] = std::min(a, b);
  };
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
  if (clusters.size() > 1) {
    pcl::LCCPSegmentation<pcl::PointXYZ> lccp;
    lccp.setConcavityToleranceThreshold(static_cast<float>(p.concavity_deg));
    lccp.setSanityCheck(true);
    lccp.setSmoothnessCheck(true, voxel, seed);
    lccp.setKFactor(0);
    lccp.setMinSegmentSize(0);
    lccp.setInputSupervoxels(clusters, adjacency);
    lccp.segment();
    pcl::LCCPSegmentation<pcl::PointXYZ>::SupervoxelAdjacencyList graph;
    lccp.getSVAdjacencyList(graph);
    for (auto [e, end] = boost::edges(graph); e != end; ++e) {
      const std::uint32_t a = graph[boost::source(*e, graph)], b = graph[boost::target(*e, graph)];
      edges.emplace_back(std::min(a, b), std::max(a, b));
      if (graph[*e].is_valid) join(a, b);
    }
  }
  std::sort(edges.begin(), edges.end());
  for (bool merged = true; merged;) {
    merged = false;
    std::map<std::uint32_t, int> size;
    for (const auto& [label, supervoxel] : clusters) ++size[root(label)];
    for (const auto& [group, n] : size) {
      if (n >= 3) continue;
      std::uint32_t best = 0;
      for (const auto& [a, b] : edges) {
        const std::uint32_t ra = root(a), rb = root(b);
        if (ra == rb || (ra != group && rb != group)) continue;
        const std::uint32_t other = ra == group ? rb : ra;
        if (best == 0 || size[other] > size[best] || (size[other] == size[best] && other < best)) best = other;
      }
      if (best == 0) continue;
      join(group, best);
      merged = true;
      break;
    }
  }
  std::map<std::uint32_t, std::vector<int>> by_label;  // ordered: the same fragments on every run
  for (std::size_t k = 0; k < labeled->size(); ++k)
    if (parent.count((*labeled)[k].label)) by_label[root((*labeled)[k].label)].push_back(cluster[k]);
  std::vector<std::vector<int>> fragments;
  for (auto& [label, indices] : by_label)
    if (indices.size() >= static_cast<std::size_t>(p.min_points)) fragments.push_back(std::move(indices));
  return fragments;
}

// Region growing's fragments that still do not fit one object (coplanar parts side by side:
// one smooth region) split by LCCP, which also cuts at steps between supervoxels.
std::vector<std::vector<int>> lccp_oversized(const Cloud& all, std::vector<std::vector<int>> fragments,
                                             const SegmentationParams& p) {
  std::vector<std::vector<int>> out;
  for (auto& fragment : fragments) {
    std::vector<Eigen::Vector3f> points;
    for (int i : fragment) points.push_back(all[static_cast<std::size_t>(i)].getVector3fMap());
    if (fits_object(points, p)) {
      out.push_back(std::move(fragment));
      continue;
    }
    for (auto& piece : lccp_split(all, fragment, p)) out.push_back(std::move(piece));
  }
  return out;
}

}  // namespace detail
}  // namespace binpick::perception
