#include "binpick/perception/incremental_recognizer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <tuple>

#include "binpick/error.hpp"
#include "binpick/perception/nearest_neighbors.hpp"
#include "binpick/perception/point_to_point_icp.hpp"
#include "binpick/types.hpp"

namespace binpick::perception {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Eigen::Vector3f centroid(const std::vector<Eigen::Vector3f>& points) {
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (const auto& p : points) c += p;
  return points.empty() ? c : Eigen::Vector3f(c / static_cast<float>(points.size()));
}

}  // namespace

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
  IncrementalParams::schema().validate(params_, "recognition.");
  params_.segmentation.object_diameter = estimator_.database().object_diameter();
  params_.segmentation.up_world = bin_.T_world_bin.linear().col(2);
  params_.merge.num_threads = params_.segmentation.num_threads = estimator_.params().num_threads;
}

namespace {

// The capture in the world frame, cropped to the bin, registered onto the previous cloud
// (camera pose, points, floor corrected), merged with the previous segments Algorithm 1 finds
// unchanged, and segmented again. Returns the merged cloud's segment labels.
std::vector<int> segment_capture(const std::vector<Eigen::Vector3f>& points_camera, const Pose& T_world_camera,
                                 const RecognitionMemory& previous, const geometry::Bin& bin, const IncrementalParams& params,
                                 ViewCoverage& coverage, IncrementalResult& result) {
  const Eigen::Isometry3f T = T_world_camera.cast<float>();
  std::vector<Eigen::Vector3f> points_world;
  points_world.reserve(points_camera.size());
  for (const auto& p : points_camera) points_world.push_back(T * p);
  ObjectPoints objects = extract_object_points(points_world, bin, params.segmentation);
  result.points_in_bin = objects.points_in_bin;
  result.correction = register_to_previous(previous.points_world, objects.points, params.registration);
  result.T_world_camera = result.correction * T_world_camera;
  const Eigen::Isometry3f C = result.correction.cast<float>();
  if (!result.correction.isApprox(Pose::Identity())) {
    for (auto& p : objects.points) p = C * p;
    objects.points = keep_in_bin_crop(objects.points, bin, params.segmentation);  // walls the error let in
  }
  const Eigen::Vector3d n = result.correction.linear() * objects.floor_world.head<3>();
  result.floor_world << n, objects.floor_world.w() - n.dot(result.correction.translation());
  coverage = ViewCoverage::of_capture(points_camera, result.T_world_camera, params.coverage_cell);
  result.merged = merge_unchanged_segments(previous.points_world, previous.labels, objects.points, params.merge,
                                           result.T_world_camera.translation().cast<float>(),
                                           previous.coverage.empty() ? nullptr : &previous.coverage, &coverage);
  std::vector<int> labels;
  result.segments = cluster_object_points(result.merged.points, params.segmentation, nullptr, &labels);
  return labels;
}

// Pose reuse: each segment against the previous objects near it, as given (the fraction of
// its points on the posed model), best pairs first, one-to-one; then a few ICP iterations and
// the estimator's acceptance. Adds the reused objects to `result`, marks their segments taken,
// and returns, for each previous object, whether its pose was reused.
std::vector<bool> reuse_poses(const CvfhCrhIcpEstimator& estimator, const RecognitionMemory& previous, const Scene& scene,
                              const IncrementalParams& params, std::vector<bool>& segment_taken, IncrementalResult& result) {
  const double diameter = estimator.database().object_diameter();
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
  const auto as_given = estimator.score_poses(result.segments, guesses, result.T_world_camera, scene, 0);
  std::vector<std::tuple<double, int, std::size_t>> pairs;  // (-fraction, segment, object): best first
  for (std::size_t g = 0; g < guesses.size(); ++g)
    if (as_given[g].inlier_ratio >= params.reuse_fraction)
      pairs.emplace_back(-as_given[g].inlier_ratio, guesses[g].segment, guess_object[g]);
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> object_taken(previous.objects.size(), false);
  std::vector<CvfhCrhIcpEstimator::PoseGuess> reuse;
  std::vector<std::size_t> reuse_object;
  for (const auto& [fraction, s, o] : pairs) {
    if (segment_taken[static_cast<std::size_t>(s)] || object_taken[o]) continue;
    segment_taken[static_cast<std::size_t>(s)] = object_taken[o] = true;
    reuse.push_back({s, previous.objects[o].detection.T_world_object});
    reuse_object.push_back(o);
  }
  const auto refined = estimator.score_poses(result.segments, reuse, result.T_world_camera, scene, params.reuse_icp_iterations);
  std::vector<bool> reused_object(previous.objects.size(), false);
  for (std::size_t r = 0; r < reuse.size(); ++r) {
    if (!estimator.accepted(refined[r])) {
      segment_taken[static_cast<std::size_t>(reuse[r].segment)] = false;
      continue;
    }
    reused_object[reuse_object[r]] = true;
    // A reused pose stays as ambiguous as it was: its alternatives follow its correction.
    const Detection& before = previous.objects[reuse_object[r]].detection;
    Detection d = refined[r];
    if (!before.alternatives.empty()) {
      const Pose correction = d.T_world_object * before.T_world_object.inverse();
      d.alternatives.clear();
      for (const auto& T_world_alternative : before.alternatives) d.alternatives.push_back(correction * T_world_alternative);
    }
    result.objects.push_back({previous.objects[reuse_object[r]].id, d, true});
  }
  return reused_object;
}

// The segments to estimate anew: those not taken by a reused pose, but (beyond the paper) a
// segment that continues (>= unexplained_share of its points) one previous segment that
// Algorithm 1 kept unchanged and no pose explained is skipped (counted in the result).
std::vector<Segment> segments_to_estimate(const RecognitionMemory& previous, const std::vector<int>& labels,
                                          const std::vector<bool>& segment_taken, const IncrementalParams& params,
                                          IncrementalResult& result) {
  std::vector<bool> unexplained(result.merged.segments.size(), true);
  for (const auto& o : previous.objects)
    if (o.detection.segment_id >= 0 && static_cast<std::size_t>(o.detection.segment_id) < unexplained.size())
      unexplained[static_cast<std::size_t>(o.detection.segment_id)] = false;
  std::vector<std::vector<int>> continues(result.segments.size(), std::vector<int>(result.merged.segments.size(), 0));
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (labels[i] >= 0 && result.merged.source[i] >= 0)
      ++continues[static_cast<std::size_t>(labels[i])][static_cast<std::size_t>(result.merged.source[i])];
  const auto still_unexplained = [&](const Segment& s) {
    if (!params.skip_unexplained) return false;
    const auto& c = continues[static_cast<std::size_t>(s.id)];
    for (std::size_t t = 0; t < c.size(); ++t)
      if (result.merged.segments[t].merged && unexplained[t] &&
          static_cast<double>(c[t]) >= params.unexplained_share * static_cast<double>(s.points.size()))
        return true;
    return false;
  };
  std::vector<Segment> fresh;
  for (const auto& s : result.segments) {
    if (segment_taken[static_cast<std::size_t>(s.id)]) continue;
    if (still_unexplained(s))
      ++result.skipped_segments;
    else
      fresh.push_back(s);
  }
  return fresh;
}

}  // namespace

IncrementalResult IncrementalRecognizer::recognize(const std::vector<Eigen::Vector3f>& points_camera,
                                                   const Pose& T_world_camera, const RecognitionMemory& previous) const {
  IncrementalResult result;
  const auto start = Clock::now();
  ViewCoverage coverage;
  std::vector<int> labels = segment_capture(points_camera, T_world_camera, previous, bin_, params_, coverage, result);
  result.segmentation_seconds = seconds_since(start);
  const Scene scene{result.floor_world, points_camera};

  auto t0 = Clock::now();
  std::vector<bool> segment_taken(result.segments.size(), false);
  const std::vector<bool> reused_object = reuse_poses(estimator_, previous, scene, params_, segment_taken, result);
  result.reuse_seconds = seconds_since(t0);

  const std::vector<Segment> fresh = segments_to_estimate(previous, labels, segment_taken, params_, result);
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

const ParamSchema<IncrementalParams>& IncrementalParams::schema() {
  static const auto schema = [] {
    ParamSchema<IncrementalParams> s;
    s.include(&IncrementalParams::segmentation, SegmentationParams::schema());
    s.include(&IncrementalParams::merge, MergeParams::schema());
    s.add("reuse_fraction", &IncrementalParams::reuse_fraction,
          "share of a segment's points on a previous object's posed model for it to keep that pose")
        .within(0, 1);
    s.add("reuse_icp_iterations", &IncrementalParams::reuse_icp_iterations, "ICP iterations of a reused pose").at_least(0).code_only();
    s.add("unexplained_share", &IncrementalParams::unexplained_share, "share of a segment continuing an unexplained one")
        .within(0, 1)
        .code_only();
    s.add("coverage_cell", &IncrementalParams::coverage_cell, "ViewCoverage cell, in image-plane tangents").above(0).code_only();
    return s;
  }();
  return schema;
}

}  // namespace binpick::perception
