#pragma once
/// @file
/// Later-trial recognition (paper Sec. 4.2, Algorithm 1): the previous cloud's segments that
/// did not change are merged into the current cloud, the merged cloud is segmented again, the
/// poses of objects that did not move are reused, and only the other segments are estimated
/// anew by the CvfhCrhIcpEstimator.

#include <optional>
#include <vector>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/params.hpp"
#include "binpick/perception/cvfh_crh_icp_estimator.hpp"
#include "binpick/perception/segmentation.hpp"
#include "binpick/perception/unchanged_segments.hpp"
#include "binpick/perception/view_coverage.hpp"

namespace binpick::perception {

/// Sensor pose correction (beyond the paper): a capture whose T_world_camera is off (a
/// hand-held sensor, robot calibration, the real grabber frames move ~7 mm and 0.5 degrees
/// between captures) is registered onto the previous cloud by ICP before Algorithm 1.
struct RegistrationParams {
  bool enabled = true;
  int iterations = 30;
  double max_distance = 0.015;    ///< [m] ICP correspondence distance
  double max_translation = 0.03;  ///< [m] a larger correction is not applied: the scene changed, ...
  double max_rotation_deg = 3.0;  ///< ... not the sensor
  int max_points = 1500;          ///< current points used (an even subsample)
  /// Applied only when it raises the fraction of current points within near_distance of the
  /// previous cloud (of those within max_distance) by at least min_gain: with a good sensor
  /// pose (robot FK) and objects that moved, ICP would only drift.
  double near_distance = 0.006;   ///< [m]
  double min_gain = 0.05;
};

/// The rigid correction T (world to world) that maps the current object points onto the
/// previous cloud, or the identity when disabled, with too few points, beyond the bounds or
/// without the gain.
Pose register_to_previous(const std::vector<Eigen::Vector3f>& previous_points,
                          const std::vector<Eigen::Vector3f>& current_points, const RegistrationParams& params);

/// An object recognized at some step, carried to the next.
struct TrackedObject {
  int id = 0;  ///< stable over the steps while its pose is reused
  Detection detection;
  bool reused = false;  ///< pose reused from the previous step (else estimated anew)
};

/// What one step leaves for the next: P̄ with its segments, and the objects.
struct RecognitionMemory {
  std::vector<Eigen::Vector3f> points_world;  ///< the last merged cloud (object points)
  std::vector<int> labels;                    ///< their segment ids 0..s-1, or -1
  ViewCoverage coverage;                      ///< what the last capture measured
  std::vector<TrackedObject> objects;         ///< detection.segment_id refers to `labels`
  int next_object_id = 0;
  bool empty() const { return points_world.empty() && objects.empty() && next_object_id == 0; }
};

struct IncrementalParams {
  SegmentationParams segmentation;  ///< object_diameter from the estimator's database, num_threads from its params
  RegistrationParams registration;
  MergeParams merge;  ///< num_threads is taken from the estimator's
  /// A segment reuses the pose of a previous object when at least reuse_fraction of its
  /// points lie within the estimator's inlier_distance of that object's posed model ...
  double reuse_fraction = 0.8;
  /// ... and the pose, after this many ICP iterations on the segment, is still accepted
  /// by the estimator (inliers, coverage, free space).
  int reuse_icp_iterations = 10;
  /// Beyond the paper: a segment of which at least unexplained_share of the points continue one
  /// previous segment that Algorithm 1 kept unchanged and that no pose explained is not
  /// estimated again (it would fail again, at the cost of a whole estimation).
  bool skip_unexplained = true;
  double unexplained_share = 0.9;
  /// ViewCoverage cell of each capture, in image-plane tangents: about 1.5 pixels (1.5 / fx;
  /// a cell smaller than a pixel leaves holes, and points there go uncounted).
  float coverage_cell = 0.003f;

  /// The cell file's fields of it and its members' (`recognition`).
  static const ParamSchema<IncrementalParams>& schema();
};

struct IncrementalResult {
  std::vector<TrackedObject> objects;  ///< in segment order
  std::vector<int> gone;               ///< ids of previous objects whose pose nobody reused
  std::vector<Segment> segments;       ///< of the merged cloud
  MergeResult merged;                  ///< the merged cloud and Algorithm 1 per previous segment (none at the first step)
  Pose T_world_camera = Pose::Identity();  ///< the capture pose used: the given one, corrected
  Pose correction = Pose::Identity();      ///< register_to_previous()'s correction (world to world)
  Eigen::Vector4d floor_world = Eigen::Vector4d(0, 0, 1, 0);
  int points_in_bin = 0;               ///< capture points inside the bin volume
  int estimated_segments = 0;          ///< segments given to the estimator
  int skipped_segments = 0;            ///< unchanged segments no pose explained before (skip_unexplained)
  int hypotheses = 0;
  double segmentation_seconds = 0.0;   ///< extraction, Algorithm 1, clustering
  double reuse_seconds = 0.0;          ///< pose reuse checks and their ICP
  double descriptor_seconds = 0.0;     ///< CvfhCrhIcpEstimator on the other segments: descriptors ...
  double icp_seconds = 0.0;            ///< ... and ICP
  double total_seconds = 0.0;          ///< the whole step
  RecognitionMemory memory;            ///< for the next step
};

/// Thread-safe after construction; holds a reference to the estimator, which must outlive it.
class IncrementalRecognizer {
 public:
  /// @throws InputError for bad parameters
  IncrementalRecognizer(const CvfhCrhIcpEstimator& estimator, geometry::Bin bin, IncrementalParams params = {});

  /// One recognition step on a capture (camera frame, NaN allowed) taken from T_world_camera.
  /// With an empty `previous` this is the full first-trial recognition.
  IncrementalResult recognize(const std::vector<Eigen::Vector3f>& points_camera, const Pose& T_world_camera,
                              const RecognitionMemory& previous) const;

  /// After a pick that held: object `object_id` left the bin. Drops it from `memory` with the
  /// points of the merged cloud within the near distance (merge.min_distance) of its posed
  /// model. Beyond the paper: Algorithm 1 cannot tell a part thinner than the near distance
  /// from the bottom that it leaves in view (a 4 mm washer), and would merge its points back as
  /// unchanged and reuse its pose. Returns false (and changes nothing) for an unknown id.
  bool forget(RecognitionMemory& memory, int object_id) const;

  const IncrementalParams& params() const { return params_; }
  const CvfhCrhIcpEstimator& estimator() const { return estimator_; }
  const geometry::Bin& bin() const { return bin_; }

 private:
  const CvfhCrhIcpEstimator& estimator_;
  geometry::Bin bin_;
  IncrementalParams params_;
};

}  // namespace binpick::perception
