#pragma once
/// @file
/// Algorithm 1 of the paper (Sec. 4.2): which segments of the previous cloud did not change,
/// judged by the current cloud, merged into it. A template over the point type
/// (binpick/point_access.hpp), instantiated for Eigen::Vector3f in the library.

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "binpick/params.hpp"
#include "binpick/perception/view_coverage.hpp"
#include "binpick/point_access.hpp"

namespace binpick::perception {

/// Algorithm 1's parameters.
struct MergeParams {
  /// [m] a current point this close to its nearest previous point counts as near(t), else
  /// far(t). Two noisy samplings of one surface lie within about 2 sigma + one voxel.
  double min_distance = 0.006;
  /// [1/m] with the sensor origin given, the near distance grows with the range r of the
  /// current point: min_distance + range_coefficient r^2 (a structured-light sensor's depth
  /// step grows with r^2: ~3 mm/m^2 for a Kinect). Zero: min_distance everywhere.
  double range_coefficient = 0.004;
  /// A previous segment with far/near below this did not change and is merged (near = 0:
  /// not merged).
  double threshold = 0.2;
  /// [m] merged points are kept only in voxels of this size with no current point in them or
  /// next to them and no other merged point, so repeated merging does not grow the cloud.
  double voxel_size = 0.002;
  int num_threads = 0;  ///< for the nearest-neighbour queries; 0: all cores. Results do not depend on it.

  /// The cell file's fields of it (`recognition.merge_*`).
  static const ParamSchema<MergeParams>& schema();
};

/// Algorithm 1's verdict on one previous segment.
struct SegmentChange {
  int segment = 0;  ///< previous segment id (label)
  int near = 0;     ///< current points whose nearest previous point is in it and within min_distance
  int far = 0;      ///< ... and farther, plus its points the current capture sees through
  int points = 0;   ///< its previous points
  int hidden = 0;   ///< of them, those the current capture could not see (ViewCoverage::hidden)
  bool merged = false;
};

/// Algorithm 1's output for points of type Point (MergeResult: Eigen::Vector3f).
template <class Point>
struct BasicMergeResult {
  std::vector<Point> points;            ///< P with the unchanged previous segments merged in (copies)
  int current_points = 0;               ///< the first current_points of `points` are P itself
  /// Per point of `points`: the previous segment it continues (a merged point's segment, or
  /// a current point's near segment), or -1.
  std::vector<int> source;
  std::vector<SegmentChange> segments;  ///< one per previous segment id 0..s-1
};
using MergeResult = BasicMergeResult<Eigen::Vector3f>;

/// Algorithm 1 on any point type PointAccess reads (the points' other fields are carried into
/// the merged cloud). `previous_labels[i]` is the segment (0..s-1) of `previous_points[i]`, or -1
/// for a point in no segment (current points nearest to one are not counted).
/// The nearest-neighbour kd-tree over the previous points is built once per call.
/// @throws InputError for labels that do not match the points or bad parameters
/// @param sensor_world the current capture's sensor origin (world), for range_coefficient
/// @param previous_view what the previous capture measured: current points in directions it
///        did not measure are not counted (beyond the paper, see ViewCoverage)
/// @param current_view what the current capture measured (with its nearest depths): a previous
///        point it sees through, by more than the near distance, counts as far (beyond the
///        paper: an object taken off the bottom leaves bin bottom there, which is no object
///        point, so its segment would have no far points and be merged as unchanged). And a
///        previous segment with no near and no far point whose points it could not see (90 %
///        of them hidden: out of its view, unmeasured, or behind something nearer) is merged
///        as unchanged: nothing tells it changed (beyond the paper: from another view, the
///        bin's walls hide the objects beside them, which would otherwise be forgotten)
template <class Points = std::vector<Eigen::Vector3f>, EnableIfPoints<Points> = 0>
BasicMergeResult<typename Points::value_type> merge_unchanged_segments(
    const Points& previous_points, const std::vector<int>& previous_labels, const Points& current_points,
    const MergeParams& params, const std::optional<Eigen::Vector3f>& sensor_world = std::nullopt,
    const ViewCoverage* previous_view = nullptr, const ViewCoverage* current_view = nullptr);

extern template MergeResult merge_unchanged_segments(const std::vector<Eigen::Vector3f>&, const std::vector<int>&,
                                                     const std::vector<Eigen::Vector3f>&, const MergeParams&,
                                                     const std::optional<Eigen::Vector3f>&, const ViewCoverage*,
                                                     const ViewCoverage*);

}  // namespace binpick::perception

#include "binpick/perception/unchanged_segments-inl.hpp"
