#pragma once
/// @file
/// First-trial pose estimation (paper Sec. 4.1): per segment, CVFH descriptors matched to the
/// ViewDatabase's views by FLANN, the camera roll from CRH alignment (roll_alignment.hpp),
/// then ICP (point_to_point_icp.hpp) of each hypothesis onto the model; the hypothesis with the most
/// inliers wins. Hypotheses run in parallel; the result does not depend on the thread count.

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "binpick/params.hpp"
#include "binpick/perception/ppf_matcher.hpp"
#include "binpick/perception/segmentation.hpp"
#include "binpick/perception/view_database.hpp"

namespace binpick::perception {

/// One recognized object.
struct Detection {
  int segment_id = -1;
  Pose T_world_object = Pose::Identity();
  double score = 0.0;         ///< inlier_ratio x coverage
  double inlier_ratio = 0.0;  ///< segment points within inlier_distance of the posed model
  double coverage = 0.0;      ///< model surface visible under the pose (z-buffer) within inlier_distance of the segment
  double free_space_violation = 0.0;  ///< of that visible surface, where the camera saw through it (Scene)
  double rmse = 0.0;          ///< [m] of those inliers
  int view = -1;              ///< database view the winning hypothesis came from (-1: point-pair features)
  /// [m] How far the fit lets the model surface move: the largest standard deviation, over the
  /// model's surface points, of their displacement along their normals under the pose's
  /// least-squares covariance (point-to-plane residuals of the inliers). 0 when not computed.
  double pose_sigma = 0.0;
  /// Other poses that explain the measurement as well with the part elsewhere (not by a
  /// symmetry): competing candidates within EstimatorParams::ambiguity_margin of the score, and
  /// the pose moved by +-uncertainty_sigmas x pose_sigma where that exceeds ambiguity_distance.
  /// From this view the pose is ambiguous.
  std::vector<Pose> alternatives;
  bool ambiguous() const { return !alternatives.empty(); }
};

/// Where pose hypotheses come from: CVFH + CRH per segment (the paper's), point-pair features
/// over all segments together (PpfMatcher), or both.
enum class HypothesisSource { Cvfh, Ppf, CvfhAndPpf };
/// The sources' names: "cvfh", "ppf", "cvfh+ppf".
const std::vector<std::pair<std::string, HypothesisSource>>& hypothesis_names();
HypothesisSource hypothesis_source_from_string(const std::string& name);  ///< InputError for an unknown name
std::string to_string(HypothesisSource source);

struct EstimatorParams {
  HypothesisSource hypotheses = HypothesisSource::Cvfh;
  /// Point-pair features over the segments' points (their normals from neighbours within
  /// ppf_normal_radius x the diameter); each pose goes to the segment holding most of its
  /// posed model, and each segment takes its ppf_poses_per_segment best-voted poses.
  PpfParams ppf;
  double ppf_normal_radius = 0.1;
  /// Point-pair features need the part to span enough samples: with a sampling coarser than
  /// this (x the diameter; pipeline::estimator_params() makes it at least a pixel at the bin)
  /// or a subsampled model of fewer than ppf_min_model_points, the estimator falls back to
  /// CVFH + CRH alone and says so in warnings().
  double ppf_max_sampling = 0.1;
  int ppf_min_model_points = 30;
  int ppf_poses_per_segment = 10;
  int nearest_views = 5;               ///< database descriptors matched per segment descriptor
  /// Extra rolls tried for the `extra_roll_views` best-matching views, evenly spaced from
  /// their best CRH roll: a flat face seen head-on has no roll information in its normals.
  /// -1: 11 with CVFH alone, none with point pairs (their poses need no roll; on 17 zoo piles
  /// the 11 extra rolls cost 0.8 s of ICP per frame for 0.005 AR).
  int extra_rolls = -1;
  int extra_roll_views = 2;
  /// The hypothesis budget: every hypothesis gets screen_iterations of ICP first; per segment
  /// only the screen_keep best-scoring then go on (0: all of them).
  int screen_iterations = 5;
  int screen_keep = 40;
  int icp_iterations = 25;             ///< ICP of every hypothesis (screening included), on at most ...
  int icp_points = 150;                ///< ... this many segment points (an even subsample)
  double icp_max_distance = 0.015;     ///< [m] ICP correspondence distance
  /// Every hypothesis is scored (coverage, free space) on at most this many of the model
  /// points it shows (an even subsample). Which ones it shows comes from a z-buffer of at most
  /// 4 x score_points model points (a voxel subsample no coarser than 1.5 voxels per
  /// inlier_distance), also used for the floor test. The final refinement uses all of them.
  int score_points = 500;
  double score_tie = 0.03;             ///< refined candidates this close to the best score: lowest RMSE wins
  /// Refined, acceptable candidates this close to the best score whose posed model lies more
  /// than ambiguity_distance x the diameter away from the winner's somewhere are its alternatives.
  double ambiguity_margin = 0.05;
  double ambiguity_distance = 0.1;
  /// A pose that the fit cannot pin down within the sensor's noise is ambiguous too: when a
  /// motion of this many standard deviations of the pose (Detection::pose_sigma) moves some
  /// of the model surface more than ambiguity_distance x the diameter, the two poses moved
  /// that way are its alternatives (a washer seen flat slides along its face). 0: not checked.
  double uncertainty_sigmas = 2.0;
  /// The best candidates' half turns about the model's principal axes (through its centroid)
  /// compete too: a flipped box-like part shows a partial view much like the right one.
  bool flip_candidates = true;
  int refine_candidates = 3;           ///< best-scoring hypotheses per segment refined by a ...
  int refine_iterations = 60;          ///< final ICP on at most refine_points (an even subsample; inliers over all), ...
  int refine_points = 1000;
  double refine_max_distance = 0.006;  ///< [m] ... with this correspondence distance
  double inlier_distance = 0.004;      ///< [m] a segment point within this of the model is an inlier
  double min_inlier_ratio = 0.7;       ///< acceptance: the segment is explained by the model ...
  /// ... and the model's surface the camera would see under the pose is seen in the segment
  /// (a smaller object that fits inside the model is not the model). Occlusion lowers it.
  double min_coverage = 0.4;
  /// With a floor (estimate()), a hypothesis that puts more than max_below_floor of the model
  /// more than floor_tolerance below it is physically impossible and rejected.
  double floor_tolerance = 0.004;      ///< [m]
  double max_below_floor = 0.02;
  /// With the whole capture (Scene::points_camera), model surface that the camera would see
  /// under the pose but where it measured something more than free_space_tolerance farther
  /// away is a free-space violation; scores are weighted by (1 - violation), and a final pose
  /// violating more than max_free_space_violation of its visible surface is rejected.
  double free_space_tolerance = 0.01;  ///< [m]
  double max_free_space_violation = 0.15;
  double free_space_cell = 0.002;      ///< angular cell (tangent) of the capture's depth grid
  int free_space_margin = 2;           ///< [cells] silhouette margin: the nearest depth this close counts
  /// Beyond the paper: a segment whose best pose shows split_min_coverage of its visible
  /// surface but explains less than min_inlier_ratio of the segment holds touching objects;
  /// it is split into the pose's inliers and the rest (each at least split_min_share of the
  /// segment), and both are estimated again, up to split_rounds times (0: never split).
  int split_rounds = 2;
  double split_min_coverage = 0.6;
  double split_min_share = 0.2;
  int num_threads = 2;                 ///< 0: all cores

  /// The cell file's fields of it (`recognition`).
  static const ParamSchema<EstimatorParams>& schema();
};

/// The estimator's distances scaled to an object of this diameter [m]: the defaults suit
/// objects of 6 cm and more; a smaller one gets them in proportion (diameter / 6 cm), but no
/// smaller than the sensor allows: inlier and floor tolerances at least 2 `sensor_sigma`,
/// correspondence and free-space distances at least 3 (sensor_sigma: the depth noise's
/// standard deviation at the working distance [m]).
EstimatorParams scaled_to_object(EstimatorParams base, double diameter, double sensor_sigma);

/// What the estimator may use beyond the segments; both are optional.
struct Scene {
  /// The bin bottom (n, d), n.p + d = 0 with n up (SegmentationResult::floor_world): objects
  /// cannot reach through it.
  std::optional<Eigen::Vector4d> floor_world;
  /// The whole capture in the camera frame (NaN allowed): objects cannot be where the camera
  /// saw through.
  std::vector<Eigen::Vector3f> points_camera;
};

struct EstimationResult {
  std::vector<Detection> detections;  ///< accepted, in segment order (a split segment may hold several)
  int hypotheses = 0;                 ///< ICP runs
  double descriptor_seconds = 0.0;    ///< wall time of descriptors + matching + CRH, and point-pair voting
  double icp_seconds = 0.0;           ///< wall time of ICP and scoring
};

/// Thread-safe after construction (estimate() is const).
class CvfhCrhIcpEstimator {
 public:
  /// Builds the FLANN index over the database's signatures and the model's kd-tree, once.
  /// @throws InputError for a database without descriptors or bad parameters
  CvfhCrhIcpEstimator(ViewDatabase database, EstimatorParams params = {});
  ~CvfhCrhIcpEstimator();
  CvfhCrhIcpEstimator(CvfhCrhIcpEstimator&&) noexcept;
  CvfhCrhIcpEstimator& operator=(CvfhCrhIcpEstimator&&) noexcept;

  /// Estimates the pose of the object in every segment (world frame) of a capture taken
  /// from T_world_camera. Segments without an acceptable hypothesis give no detection.
  EstimationResult estimate(const std::vector<Segment>& segments, const Pose& T_world_camera,
                            const Scene& scene = {}) const;

  /// A known pose to check against a segment (index into the segments given with it).
  struct PoseGuess {
    int segment = 0;
    Pose T_world_object = Pose::Identity();
  };

  /// Scores known poses (e.g. from a previous step) against segments as estimate() scores its
  /// hypotheses, after `icp_iterations` of ICP on the segment's points (0: as given). One
  /// Detection per guess, in order, accepted or not (see accepted()); an accepted one with its
  /// pose_sigma (and the alternatives that come with it; other alternatives are the caller's to keep).
  /// @throws InputError for a guess naming no segment
  std::vector<Detection> score_poses(const std::vector<Segment>& segments, const std::vector<PoseGuess>& guesses,
                                     const Pose& T_world_camera, const Scene& scene, int icp_iterations) const;

  /// Whether a detection passes the acceptance thresholds (inliers, coverage, free space).
  bool accepted(const Detection& detection) const;

  const ViewDatabase& database() const;
  /// The parameters in use (hypotheses falls back to Cvfh where point pairs cannot work).
  const EstimatorParams& params() const;
  /// What construction noticed and did about it (a part too small for point-pair features).
  const std::vector<std::string>& warnings() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::perception
