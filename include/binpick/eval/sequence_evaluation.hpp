#pragma once
/// @file
/// Evaluation of recognition on a recorded sequence against its ground truth (docs/architecture.md,
/// "Metrics"), every pose error under the object's symmetry group: recall (ADD under the group
/// within 0.1 x the diameter) over objects with visible_fraction >= 0.5 and over all,
/// precision, BOP's MSSD and MSPD recall over their thresholds and their average recall, pose
/// errors and time per stage, per frame and in total; full recognition of every frame, or
/// incremental (paper Sec. 4.2) with the reuse of poses judged against the true motion.

#include <array>
#include <filesystem>
#include <optional>
#include <vector>

#include "binpick/eval/pcl_reference_estimator.hpp"
#include "binpick/perception/incremental_recognizer.hpp"

namespace binpick::eval {

struct EvaluationParams {
  perception::IncrementalParams recognition;  ///< segmentation, Algorithm 1, pose reuse
  bool incremental = false;        ///< frames after the first incrementally (else each in full)
  /// Estimate with the PCL reference pipeline (pcl_reference_estimator.hpp) on the same
  /// segments, instead of CvfhCrhIcpEstimator; every frame in full.
  std::optional<PclReferenceParams> reference;
  double moved_threshold = 0.005;  ///< [m] an object whose true pose error to its previous frame exceeds this moved
  double correct_fraction = 0.1;   ///< a detection is correct when its pose error < this x diameter
  double visible_threshold = 0.5;  ///< recall is also reported over objects at least this visible
  double bop_visible_threshold = 0.1;  ///< BOP's targets: objects at least this visible
  double symmetry_step = 0.01;     ///< continuous symmetries discretized as BOP does (x the diameter)
};

/// BOP's thresholds: MSSD 0.05, 0.10, ..., 0.50 x the diameter; MSPD 5, 10, ..., 50 px x
/// (image width / 640).
constexpr int kBopThresholds = 10;

/// One ground-truth object of a frame.
struct ObjectEvaluation {
  int id = 0;
  double visible_fraction = 0.0;
  int segment = -1;            ///< the segment holding most of its pixels, or -1
  double segment_share = 0.0;  ///< fraction of its pixels in that segment
  double segment_purity = 0.0; ///< fraction of that segment's pixels that are this object's
  int detection = -1;          ///< the detection matched to it, or -1
  double error = 0.0;          ///< [m] pose error of that detection (ADD under the symmetry group)
};

/// One detection of a frame.
struct DetectionEvaluation {
  int segment = -1;
  double score = 0.0;
  bool ambiguous = false;
  double inlier_ratio = 0.0, coverage = 0.0, free_space_violation = 0.0, pose_sigma = 0.0;  ///< perception::Detection's
  bool reused = false;        ///< pose reused from the previous frame
  int object = -1;            ///< the object it was matched to, or -1 (a false positive)
  int nearest_object = -1;    ///< the object of smallest pose error (also when unmatched)
  double nearest_error = 0.0; ///< [m] that error (ADD under the symmetry group)
  double mssd = 0.0;          ///< [m] BOP's MSSD to that object
  double mspd = 0.0;          ///< [px] BOP's MSPD to that object
};

struct FrameEvaluation {
  int frame = 0;
  int objects = 0;          ///< ground-truth objects in the bin
  int visible_objects = 0;  ///< of those, with visible_fraction >= visible_threshold
  int segments = 0;
  int detections = 0;
  int correct = 0;          ///< detections matched one-to-one to an object within the error bound
  int ambiguous = 0;        ///< detections that gave alternative poses (perception::Detection::ambiguous())
  int confidently_wrong = 0;  ///< detections not matched and not ambiguous
  int wrong_with_right_alternative = 0;  ///< ambiguous detections not matched, one of whose alternatives is right
  int found = 0;            ///< objects matched
  int found_visible = 0;    ///< visible objects matched
  /// Segmentation quality against the per-pixel ground truth: visible objects with a
  /// segment that holds >= 50 % of their pixels and is >= 80 % theirs; segments < 80 % one object's.
  int well_segmented_visible = 0;
  int impure_segments = 0;
  double translation_error_sum = 0.0;  ///< [m] over correct detections (to the nearest symmetric copy)
  double rotation_error_sum = 0.0;     ///< [rad] over correct detections (to the nearest symmetric copy)
  /// BOP: objects with visible_fraction >= bop_visible_threshold, and of them those matched
  /// (estimates by score, each to the unmatched target of least error) under each threshold.
  int bop_targets = 0;
  std::array<int, kBopThresholds> mssd_matched{};
  std::array<int, kBopThresholds> mspd_matched{};
  /// Pose reuse (incremental): reused detections, those whose nearest object moved more than
  /// moved_threshold since the previous frame (wrong reuses), and the pose error of reuses
  /// of objects that did not move.
  int reused = 0;
  int wrong_reuses = 0;
  int static_reuses = 0;
  double static_reuse_error_sum = 0.0;  ///< [m]
  double segmentation_seconds = 0.0;
  double reuse_seconds = 0.0;
  double descriptor_seconds = 0.0;
  double icp_seconds = 0.0;
  double verification_seconds = 0.0;  ///< the reference pipeline's hypothesis verification
  double recognition_seconds = 0.0;  ///< the whole recognition of the frame
  std::vector<ObjectEvaluation> object_results;        ///< per frame only
  std::vector<DetectionEvaluation> detection_results;  ///< per frame only
};

struct SequenceEvaluation {
  bool incremental = false;
  int symmetries = 1;      ///< transformations in the object's symmetry group (the identity included)
  double diameter = 0.0;   ///< [m] the object's; detections within correct_fraction x this are correct
  std::vector<FrameEvaluation> frames;
  FrameEvaluation total;  ///< sums over the frames (frame = -1)

  double recall_visible() const;  ///< found_visible / visible_objects
  double recall_all() const;      ///< found / objects
  double precision() const;       ///< correct / detections (1 when nothing was detected)
  double confidently_wrong_share() const;  ///< confidently_wrong / detections (0 when nothing was detected)
  double mean_translation_error() const;  ///< [m]
  double mean_rotation_error() const;     ///< [rad]
  double ar_mssd() const;  ///< BOP's average recall over the MSSD thresholds
  double ar_mspd() const;  ///< over the MSPD thresholds
  double ar() const;       ///< (ar_mssd + ar_mspd) / 2 (BOP's AR also averages VSD in, which binpick does not compute)
};

/// Recognizes the frames of the sequence in `dir` in order and compares with its ground truth.
/// @throws InputError for a missing or malformed sequence, or `reference` with `incremental`
SequenceEvaluation evaluate_sequence(const std::filesystem::path& dir, const perception::CvfhCrhIcpEstimator& estimator,
                                     const EvaluationParams& params);

/// Writes the evaluation as JSON (atomically).
void save_evaluation(const SequenceEvaluation& evaluation, const std::filesystem::path& path);

}  // namespace binpick::eval
