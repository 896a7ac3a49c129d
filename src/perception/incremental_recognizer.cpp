#include "binpick/perception/incremental_recognizer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <tuple>

#include "binpick/error.hpp"
#include "binpick/perception/nearest_neighbors.hpp"
#include "binpick/perception/point_to_point_icp.hpp"
#include "binpick/types.hpp"
#include "internal/parallel.hpp"

namespace binpick::perception {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// A dense voxel grid over the merge candidates (grown by one voxel), one byte per voxel:
// where the current cloud has points (kSeen) and where a merged point was kept (kTaken).
class VoxelGrid {
 public:
  VoxelGrid(const std::vector<Eigen::Vector3f>& points, const std::vector<std::size_t>& subset, double voxel)
      : voxel_(static_cast<float>(voxel)) {
    Eigen::Vector3f low = points[subset.front()], high = low;
    for (std::size_t i : subset) {
      low = low.cwiseMin(points[i]);
      high = high.cwiseMax(points[i]);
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

Eigen::Vector3f centroid(const std::vector<Eigen::Vector3f>& points) {
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (const auto& p : points) c += p;
  return points.empty() ? c : Eigen::Vector3f(c / static_cast<float>(points.size()));
}

}  // namespace

MergeResult merge_unchanged_segments(const std::vector<Eigen::Vector3f>& previous_points,
                                     const std::vector<int>& previous_labels,
                                     const std::vector<Eigen::Vector3f>& current_points, const MergeParams& params,
                                     const std::optional<Eigen::Vector3f>& sensor_world,
                                     const ViewCoverage* previous_view, const ViewCoverage* current_view) {
  if (previous_points.size() != previous_labels.size())
    throw InputError("parameter", "previous_labels", "has " + std::to_string(previous_labels.size()) + " labels for " +
                                                         std::to_string(previous_points.size()) + " points");
  if (!(params.min_distance > 0) || !(params.threshold > 0) || !(params.voxel_size > 0) || !(params.range_coefficient >= 0))
    throw InputError("parameter", "merge", "min_distance, threshold and voxel_size must be > 0, range_coefficient >= 0");
  MergeResult result;
  result.points = current_points;
  result.current_points = static_cast<int>(current_points.size());
  result.source.assign(current_points.size(), -1);
  int segments = 0;
  for (int label : previous_labels) {
    if (label < -1) throw InputError("parameter", "previous_labels", "holds a segment id below -1");
    segments = std::max(segments, label + 1);
  }
  for (int t = 0; t < segments; ++t) result.segments.push_back({t});
  if (previous_points.empty()) return result;

  // Algorithm 1, lines 1-8: for each current point p_j (the paper's "1:m" is a typo for 1:n),
  // the nearest previous point (kd-tree built once) and its segment t; near(t) or far(t).
  // Points in directions the previous capture did not measure are not counted (ViewCoverage).
  // The queries run in parallel chunks, each counting its own points.
  const NearestNeighbors previous(previous_points, params.num_threads);
  constexpr std::size_t kChunk = 4096;
  const std::size_t chunks = (current_points.size() + kChunk - 1) / kChunk;
  std::vector<std::vector<SegmentChange>> counts(chunks, std::vector<SegmentChange>(result.segments.size()));
  internal::parallel_for(static_cast<int>(chunks), params.num_threads, [&](int c) {
    const std::size_t end = std::min(current_points.size(), (static_cast<std::size_t>(c) + 1) * kChunk);
    auto& count = counts[static_cast<std::size_t>(c)];
    // The previous query's hit starts each search: in scan order it is near (exact all the same).
    NearestNeighbors::Hit hit{previous.size(), 0.0f, Eigen::Vector3f::Zero()};
    for (std::size_t j = static_cast<std::size_t>(c) * kChunk; j < end; ++j) {
      const auto& p = current_points[j];
      if (!p.allFinite() || (previous_view && !previous_view->observed(p))) continue;
      hit = previous.nearest(p, hit, std::numeric_limits<float>::infinity());
      const int t = previous_labels[hit.index];
      if (t < 0) continue;
      const double range2 = sensor_world ? (p - *sensor_world).squaredNorm() : 0.0;
      const double min_distance = params.min_distance + params.range_coefficient * range2;
      const bool near = hit.squared_distance < min_distance * min_distance;
      ++(near ? count[static_cast<std::size_t>(t)].near : count[static_cast<std::size_t>(t)].far);
      if (near) result.source[j] = t;
    }
  });
  // Beyond the paper: previous points the current capture sees through are far too.
  if (current_view) {
    const std::size_t previous_chunks = (previous_points.size() + kChunk - 1) / kChunk;
    counts.resize(chunks + previous_chunks, std::vector<SegmentChange>(result.segments.size()));
    internal::parallel_for(static_cast<int>(previous_chunks), params.num_threads, [&](int c) {
      const std::size_t end = std::min(previous_points.size(), (static_cast<std::size_t>(c) + 1) * kChunk);
      auto& count = counts[chunks + static_cast<std::size_t>(c)];
      for (std::size_t i = static_cast<std::size_t>(c) * kChunk; i < end; ++i) {
        const auto& p = previous_points[i];
        if (previous_labels[i] < 0) continue;
        const double range2 = sensor_world ? (p - *sensor_world).squaredNorm() : 0.0;
        const auto tolerance = static_cast<float>(params.min_distance + params.range_coefficient * range2);
        if (current_view->seen_through(p, tolerance)) ++count[static_cast<std::size_t>(previous_labels[i])].far;
      }
    });
  }
  for (const auto& count : counts)
    for (std::size_t t = 0; t < count.size(); ++t) {
      result.segments[t].near += count[t].near;
      result.segments[t].far += count[t].far;
    }

  // Lines 9-13: merge every previous segment with far/near < Threshold (near = 0: not merged).
  // A merged point is kept only where the current cloud has no point in its voxel or the 26
  // around it (what is seen now needs no old copy: merging fills what is not seen), and one
  // per voxel, so that repeated merging stays bounded.
  for (auto& t : result.segments)
    t.merged = t.near > 0 && static_cast<double>(t.far) < params.threshold * static_cast<double>(t.near);
  std::vector<std::size_t> candidates;
  candidates.reserve(previous_points.size());
  for (std::size_t i = 0; i < previous_points.size(); ++i)
    if (previous_labels[i] >= 0 && result.segments[static_cast<std::size_t>(previous_labels[i])].merged)
      candidates.push_back(i);
  if (candidates.empty()) return result;
  VoxelGrid grid(previous_points, candidates, params.voxel_size);
  for (const auto& p : current_points)
    if (p.allFinite()) grid.mark_seen(p);
  for (std::size_t i : candidates) {
    if (!grid.claim_unseen(previous_points[i])) continue;
    result.points.push_back(previous_points[i]);
    result.source.push_back(previous_labels[i]);
  }
  return result;
}

Pose register_to_previous(const std::vector<Eigen::Vector3f>& previous_points,
                          const std::vector<Eigen::Vector3f>& current_points, const RegistrationParams& params) {
  if (!params.enabled || previous_points.size() < 10 || current_points.size() < 10 || params.max_points < 10)
    return Pose::Identity();
  const std::size_t step = std::max<std::size_t>(1, current_points.size() / static_cast<std::size_t>(params.max_points));
  std::vector<Eigen::Vector3f> source;
  for (std::size_t i = 0; i < current_points.size(); i += step) source.push_back(current_points[i]);
  IcpParams icp;
  icp.max_iterations = params.iterations;
  icp.max_distance = params.max_distance;
  const PointToPointIcp previous(previous_points);
  const IcpResult r = previous.align(source, Eigen::Matrix4f::Identity(), icp);
  Pose T = Pose::Identity();
  T.matrix() = r.T_target_source.cast<double>();
  T.linear() = Eigen::Quaterniond(T.linear()).normalized().toRotationMatrix();
  if (T.translation().norm() > params.max_translation ||
      Eigen::AngleAxisd(T.linear()).angle() > params.max_rotation_deg * M_PI / 180.0)
    return Pose::Identity();
  // The gain over the points that have a previous point within max_distance (new surfaces,
  // e.g. a wall strip entering the crop, do not dilute it).
  const float near2 = static_cast<float>(params.near_distance * params.near_distance);
  const float max2 = static_cast<float>(params.max_distance * params.max_distance);
  const Eigen::Isometry3f Tf = T.cast<float>();
  int overlapping = 0, before = 0, after = 0;
  for (const auto& p : source) {
    const float d2 = previous.nearest_squared_distance(p, static_cast<float>(params.max_distance));
    if (d2 > max2) continue;
    ++overlapping;
    before += d2 < near2;
    after += previous.nearest_squared_distance(Tf * p, static_cast<float>(params.near_distance)) < near2;
  }
  if (after - before < params.min_gain * static_cast<double>(overlapping)) return Pose::Identity();
  return T;
}

IncrementalRecognizer::IncrementalRecognizer(const CvfhCrhIcpEstimator& estimator, geometry::Bin bin,
                                             IncrementalParams params)
    : estimator_(estimator), bin_(std::move(bin)), params_(std::move(params)) {
  if (params_.reuse_fraction < 0 || params_.reuse_fraction > 1 || params_.reuse_icp_iterations < 0 ||
      params_.unexplained_share < 0 || params_.unexplained_share > 1 || !(params_.coverage_cell > 0))
    throw InputError("parameter", "incremental",
                     "reuse_fraction and unexplained_share must be in [0, 1], reuse_icp_iterations >= 0, coverage_cell > 0");
  params_.segmentation.object_diameter = estimator_.database().object_diameter();
  params_.segmentation.up_world = bin_.T_world_bin.linear().col(2);
  params_.merge.num_threads = params_.segmentation.num_threads = estimator_.params().num_threads;
}

IncrementalResult IncrementalRecognizer::recognize(const std::vector<Eigen::Vector3f>& points_camera,
                                                   const Pose& T_world_camera, const RecognitionMemory& previous) const {
  IncrementalResult result;
  const auto start = Clock::now();
  auto t0 = start;
  const Eigen::Isometry3f T = T_world_camera.cast<float>();
  std::vector<Eigen::Vector3f> points_world;
  points_world.reserve(points_camera.size());
  for (const auto& p : points_camera) points_world.push_back(T * p);
  ObjectPoints objects = extract_object_points(points_world, bin_, params_.segmentation);
  result.points_in_bin = objects.points_in_bin;
  // The capture registered onto the previous cloud (camera pose, points, floor corrected).
  result.correction = register_to_previous(previous.points_world, objects.points, params_.registration);
  result.T_world_camera = result.correction * T_world_camera;
  const Eigen::Isometry3f C = result.correction.cast<float>();
  if (!result.correction.isApprox(Pose::Identity())) {
    for (auto& p : objects.points) p = C * p;
    objects.points = keep_in_bin_crop(objects.points, bin_, params_.segmentation);  // walls the error let in
  }
  const Eigen::Vector3d n = result.correction.linear() * objects.floor_world.head<3>();
  result.floor_world << n, objects.floor_world.w() - n.dot(result.correction.translation());
  auto coverage = ViewCoverage::of_capture(points_camera, result.T_world_camera, params_.coverage_cell);
  result.merged = merge_unchanged_segments(previous.points_world, previous.labels, objects.points, params_.merge,
                                           result.T_world_camera.translation().cast<float>(),
                                           previous.coverage.empty() ? nullptr : &previous.coverage, &coverage);
  std::vector<int> labels;
  result.segments = cluster_object_points(result.merged.points, params_.segmentation, nullptr, &labels);
  result.segmentation_seconds = seconds_since(t0);
  const Scene scene{result.floor_world, points_camera};

  // Pose reuse: each segment against the previous objects near it, as given (the fraction of
  // its points on the posed model), best pairs first, one-to-one; then a few ICP iterations
  // and the estimator's acceptance.
  t0 = Clock::now();
  const double diameter = estimator_.database().object_diameter();
  std::vector<CvfhCrhIcpEstimator::PoseGuess> guesses;
  std::vector<std::size_t> guess_object;
  for (const auto& s : result.segments) {
    const Eigen::Vector3d c = centroid(s.points).cast<double>();
    for (std::size_t o = 0; o < previous.objects.size(); ++o)
      if ((previous.objects[o].detection.T_world_object.translation() - c).norm() < diameter) {
        guesses.push_back({s.id, previous.objects[o].detection.T_world_object});
        guess_object.push_back(o);
      }
  }
  const auto as_given = estimator_.score_poses(result.segments, guesses, result.T_world_camera, scene, 0);
  std::vector<std::tuple<double, int, std::size_t>> pairs;  // (-fraction, segment, object): best first
  for (std::size_t g = 0; g < guesses.size(); ++g)
    if (as_given[g].inlier_ratio >= params_.reuse_fraction)
      pairs.emplace_back(-as_given[g].inlier_ratio, guesses[g].segment, guess_object[g]);
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> segment_taken(result.segments.size(), false), object_taken(previous.objects.size(), false);
  std::vector<CvfhCrhIcpEstimator::PoseGuess> reuse;
  std::vector<std::size_t> reuse_object;
  for (const auto& [fraction, s, o] : pairs) {
    if (segment_taken[static_cast<std::size_t>(s)] || object_taken[o]) continue;
    segment_taken[static_cast<std::size_t>(s)] = object_taken[o] = true;
    reuse.push_back({s, previous.objects[o].detection.T_world_object});
    reuse_object.push_back(o);
  }
  const auto refined = estimator_.score_poses(result.segments, reuse, result.T_world_camera, scene, params_.reuse_icp_iterations);
  std::vector<bool> reused_object(previous.objects.size(), false);
  for (std::size_t r = 0; r < reuse.size(); ++r) {
    if (!estimator_.accepted(refined[r])) {
      segment_taken[static_cast<std::size_t>(reuse[r].segment)] = false;
      continue;
    }
    reused_object[reuse_object[r]] = true;
    result.objects.push_back({previous.objects[reuse_object[r]].id, refined[r], true});
  }
  result.reuse_seconds = seconds_since(t0);

  // Beyond the paper: a segment that continues (>= unexplained_share of its points) one
  // previous segment that Algorithm 1 kept unchanged and no pose explained is not estimated again.
  std::vector<bool> unexplained(result.merged.segments.size(), true);
  for (const auto& o : previous.objects)
    if (o.detection.segment_id >= 0 && static_cast<std::size_t>(o.detection.segment_id) < unexplained.size())
      unexplained[static_cast<std::size_t>(o.detection.segment_id)] = false;
  std::vector<std::vector<int>> continues(result.segments.size(), std::vector<int>(result.merged.segments.size(), 0));
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (labels[i] >= 0 && result.merged.source[i] >= 0)
      ++continues[static_cast<std::size_t>(labels[i])][static_cast<std::size_t>(result.merged.source[i])];
  const auto still_unexplained = [&](const Segment& s) {
    if (!params_.skip_unexplained) return false;
    const auto& c = continues[static_cast<std::size_t>(s.id)];
    for (std::size_t t = 0; t < c.size(); ++t)
      if (result.merged.segments[t].merged && unexplained[t] &&
          static_cast<double>(c[t]) >= params_.unexplained_share * static_cast<double>(s.points.size()))
        return true;
    return false;
  };

  // The other segments: estimated anew.
  std::vector<Segment> fresh;
  for (const auto& s : result.segments) {
    if (segment_taken[static_cast<std::size_t>(s.id)]) continue;
    if (still_unexplained(s))
      ++result.skipped_segments;
    else
      fresh.push_back(s);
  }
  result.estimated_segments = static_cast<int>(fresh.size());
  const auto estimation = estimator_.estimate(fresh, result.T_world_camera, scene);
  result.hypotheses = estimation.hypotheses;
  result.descriptor_seconds = estimation.descriptor_seconds;
  result.icp_seconds = estimation.icp_seconds;
  int next_id = previous.next_object_id;
  for (const auto& d : estimation.detections) result.objects.push_back({next_id++, d, false});
  std::stable_sort(result.objects.begin(), result.objects.end(), [](const TrackedObject& a, const TrackedObject& b) {
    return a.detection.segment_id < b.detection.segment_id;
  });
  for (std::size_t o = 0; o < previous.objects.size(); ++o)
    if (!reused_object[o]) result.gone.push_back(previous.objects[o].id);

  // P̄ for the next step: the merged cloud with its segment labels.
  result.memory.points_world = result.merged.points;
  result.memory.labels = std::move(labels);
  result.memory.coverage = std::move(coverage);
  result.memory.objects = result.objects;
  result.memory.next_object_id = next_id;
  result.total_seconds = seconds_since(start);
  return result;
}

bool IncrementalRecognizer::forget(RecognitionMemory& memory, int object_id) const {
  const auto it = std::find_if(memory.objects.begin(), memory.objects.end(), [&](const TrackedObject& o) { return o.id == object_id; });
  if (it == memory.objects.end()) return false;
  std::vector<Eigen::Vector3f> posed;
  for (const auto& p : estimator_.database().model_points())
    posed.push_back((it->detection.T_world_object * p.cast<double>()).cast<float>());
  memory.objects.erase(it);
  const NearestNeighbors model(posed);  // the estimator's database has model points
  const auto near = static_cast<float>(params_.merge.min_distance);
  const bool labelled = memory.labels.size() == memory.points_world.size();
  std::size_t kept = 0;
  for (std::size_t i = 0; i < memory.points_world.size(); ++i) {
    if (model.any_within(memory.points_world[i], near)) continue;
    memory.points_world[kept] = memory.points_world[i];
    if (labelled) memory.labels[kept] = memory.labels[i];
    ++kept;
  }
  memory.points_world.resize(kept);
  if (labelled) memory.labels.resize(kept);
  return true;
}

}  // namespace binpick::perception
