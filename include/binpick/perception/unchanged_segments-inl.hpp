#pragma once
/// @file
/// merge_unchanged_segments for any point type (included by unchanged_segments.hpp).

#include <algorithm>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "binpick/detail/parallel.hpp"
#include "binpick/error.hpp"
#include "binpick/perception/nearest_neighbors.hpp"
#include "binpick/perception/unchanged_segments.hpp"

namespace binpick::perception {
namespace detail {

// A dense voxel grid over the merge candidates (grown by one voxel), one byte per voxel:
// where the current cloud has points (kSeen) and where a merged point was kept (kTaken).
class MergeVoxelGrid {
 public:
  template <class Points>
  MergeVoxelGrid(const Points& points, const std::vector<std::size_t>& subset, double voxel) : voxel_(static_cast<float>(voxel)) {
    Eigen::Vector3f low = position_of(points[subset.front()]), high = low;
    for (std::size_t i : subset) {
      low = low.cwiseMin(position_of(points[i]));
      high = high.cwiseMax(position_of(points[i]));
    }
    origin_ = low - Eigen::Vector3f::Constant(voxel_);
    const Eigen::Array3d size = ((high - origin_) / voxel_).cast<double>().array().floor() + 2;
    if (size.prod() > kMaxVoxels)
      throw InputError("parameter", "merge.voxel_size",
                       "the merged segments span " + std::to_string(size.prod()) + " voxels (more than " +
                           std::to_string(kMaxVoxels) + "); points outside the bin or a voxel size in mm?");
    size_ = size.cast<std::int64_t>();
    cells_.assign(static_cast<std::size_t>(size.prod()), 0);
  }

  void mark_seen(const Eigen::Vector3f& p) {
    const auto v = voxel_of(p);
    if (inside(v)) cells_[index(v)] |= kSeen;
  }

  /// True (and the voxel taken) when p's voxel and its 26 neighbours hold no current point and
  /// no merged point was kept in p's voxel yet.
  bool claim_unseen(const Eigen::Vector3f& p) {
    const auto v = voxel_of(p);  // inside: the grid holds every merge candidate
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          // A neighbour off the grid (rounding at its lowest voxels) holds no current point.
          const Eigen::Array3<std::int64_t> n = v + Eigen::Array3i(dx, dy, dz).cast<std::int64_t>();
          if (inside(n) && (cells_[index(n)] & kSeen)) return false;
        }
    std::uint8_t& cell = cells_[index(v)];
    if (cell & kTaken) return false;
    cell |= kTaken;
    return true;
  }

 private:
  static constexpr std::uint8_t kSeen = 1, kTaken = 2;
  static constexpr double kMaxVoxels = 1 << 28;
  Eigen::Array3<std::int64_t> voxel_of(const Eigen::Vector3f& p) const {
    return ((p - origin_) / voxel_).array().floor().cast<std::int64_t>();
  }
  bool inside(const Eigen::Array3<std::int64_t>& v) const { return (v >= 0).all() && (v < size_).all(); }
  std::size_t index(const Eigen::Array3<std::int64_t>& v) const {
    return static_cast<std::size_t>((v.x() * size_.y() + v.y()) * size_.z() + v.z());
  }

  float voxel_;
  Eigen::Vector3f origin_;
  Eigen::Array3<std::int64_t> size_;
  std::vector<std::uint8_t> cells_;
};

constexpr std::size_t kMergeChunk = 4096;  // points a parallel task counts
constexpr double kHiddenShare = 0.9;       // of a segment's points hidden from the current capture: unseen, not changed

inline double min_distance_at(const MergeParams& params, const std::optional<Eigen::Vector3f>& sensor_world, const Eigen::Vector3f& p) {
  const double range2 = sensor_world ? (p - *sensor_world).squaredNorm() : 0.0;
  return params.min_distance + params.range_coefficient * range2;
}

// Algorithm 1, lines 1-8: for each current point p_j (the paper's "1:m" is a typo for 1:n),
// the nearest previous point (kd-tree built once) and its segment t; near(t) or far(t).
// Points in directions the previous capture did not measure are not counted (ViewCoverage).
// The queries run in parallel chunks, each counting its own points; `source` gets the
// segment of each near point.
template <class Points>
std::vector<std::vector<SegmentChange>> count_near_and_far(const Points& previous_points, const std::vector<int>& previous_labels,
                                                           const Points& current_points, const MergeParams& params,
                                                           const std::optional<Eigen::Vector3f>& sensor_world,
                                                           const ViewCoverage* previous_view, std::size_t segments, std::vector<int>& source) {
  const NearestNeighbors previous(previous_points, params.num_threads);
  const std::size_t chunks = (current_points.size() + kMergeChunk - 1) / kMergeChunk;
  std::vector<std::vector<SegmentChange>> counts(chunks, std::vector<SegmentChange>(segments));
  binpick::detail::parallel_for(static_cast<int>(chunks), params.num_threads, [&](int c) {
    const std::size_t end = std::min(current_points.size(), (static_cast<std::size_t>(c) + 1) * kMergeChunk);
    auto& count = counts[static_cast<std::size_t>(c)];
    // The previous query's hit starts each search: in scan order it is near (exact all the same).
    NearestNeighbors::Hit hit{previous.size(), 0.0f, Eigen::Vector3f::Zero()};
    for (std::size_t j = static_cast<std::size_t>(c) * kMergeChunk; j < end; ++j) {
      const Eigen::Vector3f p = position_of(current_points[j]);
      if (!p.allFinite() || (previous_view && !previous_view->observed(p))) continue;
      hit = previous.nearest(p, hit, std::numeric_limits<float>::infinity());
      const int t = previous_labels[hit.index];
      if (t < 0) continue;
      const double min_distance = min_distance_at(params, sensor_world, p);
      const bool near = hit.squared_distance < min_distance * min_distance;
      ++(near ? count[static_cast<std::size_t>(t)].near : count[static_cast<std::size_t>(t)].far);
      if (near) source[j] = t;
    }
  });
  return counts;
}

// Beyond the paper: previous points the current capture sees through are far too; those it
// could not see are counted as hidden.
template <class Points>
std::vector<std::vector<SegmentChange>> count_seen_through(const Points& previous_points, const std::vector<int>& previous_labels,
                                                           const MergeParams& params, const std::optional<Eigen::Vector3f>& sensor_world,
                                                           const ViewCoverage& current_view, std::size_t segments) {
  const std::size_t chunks = (previous_points.size() + kMergeChunk - 1) / kMergeChunk;
  std::vector<std::vector<SegmentChange>> counts(chunks, std::vector<SegmentChange>(segments));
  binpick::detail::parallel_for(static_cast<int>(chunks), params.num_threads, [&](int c) {
    const std::size_t end = std::min(previous_points.size(), (static_cast<std::size_t>(c) + 1) * kMergeChunk);
    auto& count = counts[static_cast<std::size_t>(c)];
    for (std::size_t i = static_cast<std::size_t>(c) * kMergeChunk; i < end; ++i) {
      const Eigen::Vector3f p = position_of(previous_points[i]);
      if (previous_labels[i] < 0) continue;
      const auto tolerance = static_cast<float>(min_distance_at(params, sensor_world, p));
      auto& segment = count[static_cast<std::size_t>(previous_labels[i])];
      ++segment.points;
      if (current_view.seen_through(p, tolerance))
        ++segment.far;
      else if (current_view.hidden(p, tolerance))
        ++segment.hidden;
    }
  });
  return counts;
}

// Lines 9-13: the points of the merged segments appended to the result. A merged point is
// kept only where the current cloud has no point in its voxel or the 26 around it (what is
// seen now needs no old copy: merging fills what is not seen), and one per voxel, so that
// repeated merging stays bounded.
template <class Points, class Result>
void append_merged_points(const Points& previous_points, const std::vector<int>& previous_labels, const Points& current_points,
                          double voxel_size, Result& result) {
  std::vector<std::size_t> candidates;
  candidates.reserve(previous_points.size());
  for (std::size_t i = 0; i < previous_points.size(); ++i)
    if (previous_labels[i] >= 0 && result.segments[static_cast<std::size_t>(previous_labels[i])].merged)
      candidates.push_back(i);
  if (candidates.empty()) return;
  MergeVoxelGrid grid(previous_points, candidates, voxel_size);
  for (const auto& q : current_points) {
    const Eigen::Vector3f p = position_of(q);
    if (p.allFinite()) grid.mark_seen(p);
  }
  for (std::size_t i : candidates) {
    if (!grid.claim_unseen(position_of(previous_points[i]))) continue;
    result.points.push_back(previous_points[i]);
    result.source.push_back(previous_labels[i]);
  }
}

}  // namespace detail

template <class Points, EnableIfPoints<Points>>
BasicMergeResult<typename Points::value_type> merge_unchanged_segments(
    const Points& previous_points, const std::vector<int>& previous_labels, const Points& current_points,
    const MergeParams& params, const std::optional<Eigen::Vector3f>& sensor_world, const ViewCoverage* previous_view,
    const ViewCoverage* current_view) {
  if (previous_points.size() != previous_labels.size())
    throw InputError("parameter", "previous_labels", "has " + std::to_string(previous_labels.size()) + " labels for " +
                                                         std::to_string(previous_points.size()) + " points");
  if (!(params.min_distance > 0) || !(params.threshold > 0) || !(params.voxel_size > 0) || !(params.range_coefficient >= 0))
    throw InputError("parameter", "merge", "min_distance, threshold and voxel_size must be > 0, range_coefficient >= 0");
  BasicMergeResult<typename Points::value_type> result;
  result.points.assign(current_points.begin(), current_points.end());
  result.current_points = static_cast<int>(current_points.size());
  result.source.assign(current_points.size(), -1);
  int segments = 0;
  for (int label : previous_labels) {
    if (label < -1) throw InputError("parameter", "previous_labels", "holds a segment id below -1");
    segments = std::max(segments, label + 1);
  }
  for (int t = 0; t < segments; ++t) result.segments.push_back({t});
  if (previous_points.empty()) return result;

  const auto n = result.segments.size();
  auto counts = detail::count_near_and_far(previous_points, previous_labels, current_points, params, sensor_world, previous_view, n,
                                           result.source);
  if (current_view) {
    auto seen = detail::count_seen_through(previous_points, previous_labels, params, sensor_world, *current_view, n);
    counts.insert(counts.end(), seen.begin(), seen.end());
  }
  for (const auto& count : counts)
    for (std::size_t t = 0; t < count.size(); ++t) {
      result.segments[t].near += count[t].near;
      result.segments[t].far += count[t].far;
      result.segments[t].points += count[t].points;
      result.segments[t].hidden += count[t].hidden;
    }
  // Lines 9-13: merge every previous segment with far/near < Threshold (near = 0: not merged,
  // unless the current capture could not see it, see above).
  for (auto& t : result.segments)
    t.merged = t.near > 0 ? static_cast<double>(t.far) < params.threshold * static_cast<double>(t.near)
                          : t.far == 0 && t.points > 0 &&
                                static_cast<double>(t.hidden) >= detail::kHiddenShare * static_cast<double>(t.points);
  detail::append_merged_points(previous_points, previous_labels, current_points, params.voxel_size, result);
  return result;
}

}  // namespace binpick::perception
