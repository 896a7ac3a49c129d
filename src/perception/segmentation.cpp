#include "binpick/perception/segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <tuple>
#include <unordered_map>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <pcl/features/normal_3d.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/region_growing.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include "binpick/error.hpp"
#include "binpick/types.hpp"
#include "internal/pcl_cloud.hpp"
#include "binpick/detail/parallel.hpp"
#include "neighbor_search.hpp"

namespace binpick::perception {
namespace {

using CloudPtr = std::shared_ptr<Cloud>;

// The bin bottom: a RANSAC plane nearly perpendicular to the bin's z (bin frame), accepted
// when it lies near the known bottom; otherwise the known bottom itself. Returns the plane
// (unit normal up into the bin, offset): signed distance n.q + d.
Eigen::Vector4d fit_bottom(const CloudPtr& cloud, const SegmentationParams& p) {
  const Eigen::Vector4d known(0, 0, 1, 0);
  if (cloud->size() < 10) return known;
  pcl::SACSegmentation<pcl::PointXYZ> sac;
  sac.setOptimizeCoefficients(true);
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
  plane /= plane.head<3>().norm();
  if (plane.z() < 0) plane = -plane;
  if (std::abs(plane.w()) > p.max_bottom_offset) return known;  // not the bottom: the top of flat parts
  return plane;
}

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

// The smallest distance between two point sets: b's points queried in a's kd-tree.
double gap_between(const NearestNeighbors& a, const std::vector<Eigen::Vector3f>& b) {
  float best = std::numeric_limits<float>::max();
  for (const auto& q : b) best = std::min(best, a.nearest(q).squared_distance);
  return std::sqrt(static_cast<double>(best));
}

// The largest diameter of a segment that fits the object (two voxels for noise).
double largest_fitting_diameter(const SegmentationParams& p) {
  return p.max_size_ratio * p.object_diameter + 2 * p.voxel_size;
}

bool fits_object(const std::vector<Eigen::Vector3f>& points, const SegmentationParams& p) {
  return point_set_diameter(points) <= largest_fitting_diameter(p);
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

// k-means (Lloyd, at most 20 rounds) of points into k clusters, seeded by the point farthest
// from the centroid, then each next farthest from the seeds chosen: a label per point.
std::vector<std::size_t> kmeans(const std::vector<Eigen::Vector3f>& q, std::size_t k) {
  Eigen::Vector3f mean = Eigen::Vector3f::Zero();
  for (const auto& x : q) mean += x;
  mean /= static_cast<float>(q.size());
  const auto farthest = [&](const std::vector<float>& d) {
    return q[static_cast<std::size_t>(std::max_element(d.begin(), d.end()) - d.begin())];
  };
  std::vector<float> nearest(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) nearest[i] = (q[i] - mean).squaredNorm();
  std::vector<Eigen::Vector3f> centres{farthest(nearest)};
  for (std::size_t i = 0; i < q.size(); ++i) nearest[i] = (q[i] - centres[0]).squaredNorm();
  while (centres.size() < k) {
    centres.push_back(farthest(nearest));
    for (std::size_t i = 0; i < q.size(); ++i) nearest[i] = std::min(nearest[i], (q[i] - centres.back()).squaredNorm());
  }
  std::vector<std::size_t> label(q.size(), 0);
  for (int round = 0; round < 20; ++round) {
    bool changed = false;
    for (std::size_t i = 0; i < q.size(); ++i) {
      std::size_t best = 0;
      for (std::size_t c = 1; c < k; ++c)
        if ((q[i] - centres[c]).squaredNorm() < (q[i] - centres[best]).squaredNorm()) best = c;
      changed |= best != label[i];
      label[i] = best;
    }
    if (!changed && round > 0) break;
    std::vector<Eigen::Vector3f> sum(k, Eigen::Vector3f::Zero());
    std::vector<int> count(k, 0);
    for (std::size_t i = 0; i < q.size(); ++i) {
      sum[label[i]] += q[i];
      ++count[label[i]];
    }
    for (std::size_t c = 0; c < k; ++c)
      if (count[c] > 0) centres[c] = sum[c] / static_cast<float>(count[c]);
  }
  return label;
}

// Beyond the paper: a piece no segmenter could cut to one object's size (flat parts side by
// side or on one another, touching profiles) is partitioned by k-means into k = diameter /
// largest fitting diameter pieces, rounded up; pieces still too large are partitioned again.
// Which pieces hold an object is the estimator's acceptance to tell. Indices into `points`;
// pieces under min_points are dropped, and so is a piece k-means leaves whole.
std::vector<std::vector<int>> split_oversized(const std::vector<Eigen::Vector3f>& points, std::vector<int> piece,
                                              const SegmentationParams& p) {
  const double largest = largest_fitting_diameter(p);
  std::vector<std::vector<int>> out, todo{std::move(piece)};
  while (!todo.empty()) {
    auto indices = std::move(todo.back());
    todo.pop_back();
    if (indices.size() < static_cast<std::size_t>(p.min_points)) continue;
    std::vector<Eigen::Vector3f> q;
    for (int i : indices) q.push_back(points[static_cast<std::size_t>(i)]);
    const double diameter = point_set_diameter(q);
    if (diameter <= largest) {
      out.push_back(std::move(indices));
      continue;
    }
    const auto k = static_cast<std::size_t>(std::ceil(diameter / largest));
    const auto label = kmeans(q, k);
    std::vector<std::vector<int>> parts(k);
    for (std::size_t i = 0; i < q.size(); ++i) parts[label[i]].push_back(indices[i]);
    for (auto& part : parts)
      if (part.size() < indices.size()) todo.push_back(std::move(part));
  }
  return out;
}

// Greedy merging of the closest pairs of fragments whose union still fits one object. Gaps are
// computed once (pairs whose bounding boxes are merge_distance apart skipped: the box gap
// bounds the point gap from below) and updated on a merge (the union's gap is the smaller);
// a union's size is judged on the fragments' extreme points.
void merge_fragments(std::vector<std::vector<Eigen::Vector3f>>& segments, std::vector<std::vector<int>>& indices,
                     const SegmentationParams& p) {
  const std::size_t n = segments.size();
  std::vector<Eigen::AlignedBox3f> boxes(n);
  std::vector<std::vector<Eigen::Vector3f>> extremes(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (const auto& q : segments[i]) boxes[i].extend(q);
    extremes[i] = extreme_points(segments[i]);
  }
  const auto joined = [&](std::size_t i, std::size_t j) {
    std::vector<Eigen::Vector3f> both = extremes[i];
    both.insert(both.end(), extremes[j].begin(), extremes[j].end());
    return both;
  };
  const double none = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> gap(n, std::vector<double>(n, none));
  std::vector<std::unique_ptr<NearestNeighbors>> trees(n);  // built when first needed
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      if (segments[i].empty() || segments[j].empty() || boxes[i].exteriorDistance(boxes[j]) >= p.merge_distance) continue;
      const std::size_t large = segments[i].size() >= segments[j].size() ? i : j, small = i + j - large;
      if (!trees[large]) trees[large] = std::make_unique<NearestNeighbors>(segments[large]);
      gap[i][j] = gap[j][i] = gap_between(*trees[large], segments[small]);
    }
  std::vector<bool> alive(n, true);
  for (;;) {
    double best_gap = p.merge_distance;
    std::size_t bi = n, bj = n;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = i + 1; j < n; ++j) {
        if (!alive[i] || !alive[j] || gap[i][j] >= best_gap || !fits_object(joined(i, j), p)) continue;
        best_gap = gap[i][j];
        bi = i;
        bj = j;
      }
    if (bi == n) break;
    segments[bi].insert(segments[bi].end(), segments[bj].begin(), segments[bj].end());
    indices[bi].insert(indices[bi].end(), indices[bj].begin(), indices[bj].end());
    extremes[bi] = extreme_points(joined(bi, bj));
    alive[bj] = false;
    for (std::size_t k = 0; k < n; ++k) gap[bi][k] = gap[k][bi] = std::min(gap[bi][k], gap[bj][k]);
  }
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (alive[i]) {
      if (kept != i) {
        segments[kept] = std::move(segments[i]);
        indices[kept] = std::move(indices[i]);
      }
      ++kept;
    }
  segments.resize(kept);
  indices.resize(kept);
}

}  // namespace

const std::vector<std::pair<std::string, SegmenterType>>& segmenter_names() {
  static const std::vector<std::pair<std::string, SegmenterType>> names{
      {"euclidean", SegmenterType::Euclidean}, {"region_growing", SegmenterType::RegionGrowing}, {"lccp", SegmenterType::Lccp}};
  return names;
}

SegmenterType segmenter_from_string(const std::string& name) {
  for (const auto& [text, type] : segmenter_names())
    if (text == name) return type;
  throw InputError("parameter", "segmenter", SegmentationParams::schema().fields().front().info.problem(name));
}

std::string to_string(SegmenterType type) {
  for (const auto& [text, t] : segmenter_names())
    if (t == type) return text;
  return "euclidean";
}

const ParamSchema<SegmentationParams>& SegmentationParams::schema() {
  static const auto schema = [] {
    using P = SegmentationParams;
    ParamSchema<P> s;
    s.add("segmenter", &P::type, segmenter_names(),
          "euclidean: the paper's clustering; region_growing, lccp: the same, then clusters that do not fit one object split "
          "where objects meet (a crease; concave edges)")
        .in_a_cell(std::string("region_growing"));
    s.add("voxel_size", &P::voxel_size, "[m] downsampling before clustering")
        .above(0)
        .derived_from("the object's size and the sensor's pixel at the bin bottom (2 mm for parts of 6 cm and more)");
    s.add("cluster_tolerance", &P::cluster_tolerance, "[m] Euclidean clustering distance")
        .above(0)
        .derived_from("the voxel size (3 voxels)");
    s.add("keep_flat_parts", &P::keep_flat_parts,
          "points within the bottom's noise band stay object points where their neighbourhood stands above it (washers, thin webs)")
        .in_a_cell(true);
    return s;
  }();
  return schema;
}

Eigen::Vector3d oriented_extents(const std::vector<Eigen::Vector3f>& points) {
  if (points.size() < 2) return Eigen::Vector3d::Zero();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p.cast<double>();
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p.cast<double>() - mean) * (p.cast<double>() - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e18), hi = -lo;
  for (const auto& p : points) {
    const Eigen::Vector3d q = eig.eigenvectors().transpose() * (p.cast<double>() - mean);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  Eigen::Vector3d extents = hi - lo;
  std::sort(extents.data(), extents.data() + 3, std::greater<>());
  return extents;
}

std::vector<Eigen::Vector3f> extreme_points(const std::vector<Eigen::Vector3f>& points) {
  // 128 directions spread over a half sphere (golden spiral), at most ~8 degrees from any
  // direction: the extremes of a point set along them are vertices of its convex hull, where
  // the diameter's end points lie.
  static const std::vector<Eigen::Vector3f> directions = [] {
    std::vector<Eigen::Vector3f> d;
    for (int i = 0; i < 128; ++i) {
      const double z = (i + 0.5) / 128.0, r = std::sqrt(1 - z * z), phi = i * M_PI * (3 - std::sqrt(5.0));
      d.emplace_back(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z));
    }
    return d;
  }();
  if (points.size() <= 2 * directions.size()) return points;
  std::vector<std::size_t> chosen;
  for (const auto& u : directions) {
    std::size_t low = 0, high = 0;
    float t_low = u.dot(points[0]), t_high = t_low;
    for (std::size_t i = 1; i < points.size(); ++i) {
      const float t = u.dot(points[i]);
      if (t < t_low) std::tie(low, t_low) = std::make_pair(i, t);
      if (t > t_high) std::tie(high, t_high) = std::make_pair(i, t);
    }
    chosen.push_back(low);
    chosen.push_back(high);
  }
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  std::vector<Eigen::Vector3f> extremes;
  for (std::size_t i : chosen) extremes.push_back(points[i]);
  return extremes;
}

double point_set_diameter(const std::vector<Eigen::Vector3f>& points) {
  const auto extremes = extreme_points(points);
  float best = 0.0f;
  for (std::size_t i = 0; i < extremes.size(); ++i)
    for (std::size_t j = i + 1; j < extremes.size(); ++j) best = std::max(best, (extremes[i] - extremes[j]).squaredNorm());
  return std::sqrt(static_cast<double>(best));
}

namespace {

void check(const SegmentationParams& p) {
  if (!(p.voxel_size > 0) || !(p.cluster_tolerance > 0) || p.min_points < 1)
    throw InputError("parameter", "segmentation", "voxel_size, cluster_tolerance and min_points must be > 0");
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

// Stages 1-3 in the bin frame; `in_bin` receives the cropped input (NaN outside).
ObjectPoints extract(const std::vector<Eigen::Vector3f>& points_world, const geometry::Bin& bin,
                     const SegmentationParams& p, std::vector<Eigen::Vector3f>& in_bin, Eigen::Vector4d& bottom) {
  check(p);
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

}  // namespace

SegmentationParams scaled_to_object(SegmentationParams p, double diameter, const Eigen::Vector3d& extents,
                                    double pixel_footprint, double sensor_sigma) {
  const SegmentationParams d;
  p.object_diameter = diameter;
  const double s = diameter / 0.06;
  if (s < 1.0) {
    p.voxel_size = std::max(d.voxel_size * s, pixel_footprint);
    p.cluster_tolerance = d.cluster_tolerance * p.voxel_size / d.voxel_size;
    p.normal_radius = std::max(d.normal_radius * s, 3 * p.voxel_size);
    p.seed_resolution = std::max(d.seed_resolution * s, 3 * p.voxel_size);
    p.merge_distance = d.merge_distance * s;
  }
  // A tenth of the largest face's voxels: a part seen edge-on or half hidden still counts.
  const double face = extents[0] * extents[1] / (p.voxel_size * p.voxel_size);
  p.min_points = std::clamp(static_cast<int>(std::lround(0.1 * face)), 10, d.min_points);
  if (sensor_sigma > 0) p.plane_distance = 3 * sensor_sigma;
  // Flat parts lying side by side may hold more of the visible bottom than the bottom itself:
  // their tops, one thickness up, are then the fit's best plane.
  p.max_bottom_offset = std::min(d.max_bottom_offset, 0.5 * extents[2]);
  p.keep_flat_parts = true;
  return p;
}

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
  return extract(points_world, bin, params, in_bin, bottom);
}

std::vector<Segment> cluster_object_points(const std::vector<Eigen::Vector3f>& points_world, const SegmentationParams& p,
                                           int* rejected_by_size, std::vector<int>* labels) {
  check(p);
  std::vector<Segment> segments;
  if (rejected_by_size) *rejected_by_size = 0;
  if (labels) labels->assign(points_world.size(), -1);
  if (points_world.size() < static_cast<std::size_t>(p.min_points)) return segments;
  auto objects = std::make_shared<Cloud>();
  for (const auto& q : points_world) objects->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));

  // 4. Clusters; with region growing or LCCP, clusters that do not fit one object are split.
  const bool size_known = p.object_diameter > 0;
  std::vector<std::vector<Eigen::Vector3f>> pieces;
  std::vector<std::vector<int>> piece_indices;
  for (const auto& cluster : euclidean_clusters(objects, p)) {
    std::vector<std::vector<int>> parts{cluster.indices};
    if (p.type != SegmenterType::Euclidean) {
      std::vector<Eigen::Vector3f> points;
      for (int i : cluster.indices) points.push_back(points_world[static_cast<std::size_t>(i)]);
      if (!size_known || !fits_object(points, p)) {
        parts = p.type == SegmenterType::Lccp ? lccp_split(*objects, cluster.indices, p)
                                              : region_growing_split(*objects, cluster.indices, p);
        if (p.type == SegmenterType::RegionGrowing && size_known) parts = lccp_oversized(*objects, std::move(parts), p);
      }
    }
    for (const auto& part : parts) {
      pieces.emplace_back();
      for (int i : part) pieces.back().push_back(points_world[static_cast<std::size_t>(i)]);
      piece_indices.push_back(part);
    }
  }
  // 5. Fragments of one object merged, 6. the size filter.
  if (p.merge_fragments && size_known) merge_fragments(pieces, piece_indices, p);
  if (p.split_oversized && size_known && p.type != SegmenterType::Euclidean) {
    std::vector<std::vector<Eigen::Vector3f>> split;
    std::vector<std::vector<int>> split_indices;
    for (std::size_t k = 0; k < pieces.size(); ++k) {
      for (auto& part : fits_object(pieces[k], p) ? std::vector<std::vector<int>>{piece_indices[k]}
                                                  : split_oversized(points_world, piece_indices[k], p)) {
        split.emplace_back();
        for (int i : part) split.back().push_back(points_world[static_cast<std::size_t>(i)]);
        split_indices.push_back(std::move(part));
      }
    }
    pieces = std::move(split);
    piece_indices = std::move(split_indices);
  }
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    Segment s;
    s.points = std::move(pieces[k]);
    s.extents = oriented_extents(s.points);
    s.diameter = point_set_diameter(s.points);
    if (size_known && (s.diameter < p.min_size_ratio * p.object_diameter ||
                       s.diameter > largest_fitting_diameter(p))) {
      if (rejected_by_size) ++*rejected_by_size;
      continue;
    }
    s.id = static_cast<int>(segments.size());
    if (labels)
      for (int i : piece_indices[k]) (*labels)[static_cast<std::size_t>(i)] = s.id;
    segments.push_back(std::move(s));
  }
  return segments;
}

std::vector<int> label_points(const std::vector<Eigen::Vector3f>& points_world, const std::vector<Segment>& segments,
                              double radius) {
  std::vector<int> labels(points_world.size(), -1);
  std::vector<Eigen::Vector3f> kept;
  std::vector<int> ids;
  for (const auto& s : segments)
    for (const auto& q : s.points) {
      kept.push_back(q);
      ids.push_back(s.id);
    }
  if (kept.empty()) return labels;
  const NearestNeighbors tree(kept);
  const auto radius2 = static_cast<float>(radius * radius);
  for (std::size_t i = 0; i < points_world.size(); ++i) {
    if (!points_world[i].allFinite()) continue;
    const auto hit = tree.nearest(points_world[i], static_cast<float>(radius));
    if (hit.squared_distance <= radius2) labels[i] = ids[hit.index];
  }
  return labels;
}

SegmentationResult segment_cloud(const std::vector<Eigen::Vector3f>& points_world, const geometry::Bin& bin,
                                 const SegmentationParams& p) {
  std::vector<Eigen::Vector3f> in_bin;
  Eigen::Vector4d bottom;
  const ObjectPoints objects = extract(points_world, bin, p, in_bin, bottom);
  SegmentationResult result;
  result.points_in_bin = objects.points_in_bin;
  result.bottom_points = objects.bottom_points;
  result.floor_world = objects.floor_world;
  SegmentationParams in_bin_params = p;
  in_bin_params.up_world = bin.T_world_bin.linear().col(2);
  result.segments = cluster_object_points(objects.points, in_bin_params, &result.rejected_by_size);

  // Labels of the input points above the bottom: the segment of the nearest kept point.
  const Eigen::Isometry3f T_world_bin = bin.T_world_bin.cast<float>();
  std::vector<Eigen::Vector3f> above(in_bin.size(), Eigen::Vector3f::Constant(NAN));
  const double below = p.keep_flat_parts ? 0.0 : p.plane_distance;
  for (std::size_t i = 0; i < in_bin.size(); ++i)
    if (in_bin[i].allFinite() && bottom.head<3>().dot(in_bin[i].cast<double>()) + bottom.w() > below)
      above[i] = T_world_bin * in_bin[i];
  result.labels = label_points(above, result.segments, 1.5 * p.voxel_size);
  return result;
}

}  // namespace binpick::perception
