// Segments refined to one object's size: fragments of one object merged, pieces that hold
// several split by k-means.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "binpick/geometry/point_set.hpp"
#include "binpick/perception/nearest_neighbors.hpp"
#include "segmentation_steps.hpp"

namespace binpick::perception {
namespace {

// The smallest distance between two point sets: b's points queried in a's kd-tree.
double gap_between(const NearestNeighbors& a, const std::vector<Eigen::Vector3f>& b) {
  float best = std::numeric_limits<float>::max();
  for (const auto& q : b) best = std::min(best, a.nearest(q).squared_distance);
  return std::sqrt(static_cast<double>(best));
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

}  // namespace

namespace detail {

// The largest diameter of a segment that fits the object (two voxels for noise).
double largest_fitting_diameter(const SegmentationParams& p) {
  return p.max_size_ratio * p.object_diameter + 2 * p.voxel_size;
}

bool fits_object(const std::vector<Eigen::Vector3f>& points, const SegmentationParams& p) {
  return geometry::point_set_diameter(points) <= largest_fitting_diameter(p);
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
    const double diameter = geometry::point_set_diameter(q);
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
    extremes[i] = geometry::extreme_points(segments[i]);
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
    extremes[bi] = geometry::extreme_points(joined(bi, bj));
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

}  // namespace detail
}  // namespace binpick::perception
