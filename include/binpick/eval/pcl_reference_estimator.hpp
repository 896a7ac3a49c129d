#pragma once
/// @file
/// The peer binpick is measured against: pose estimation composed of PCL's own classes the way
/// PCL's 3D recognition framework composes its global pipeline (Aldoma et al., IEEE RAM 2012):
/// per segment, the CVFH signatures (pcl::CVFHEstimation) matched to the ViewDatabase's
/// nearest views, the camera rolls of CRH, pcl::IterativeClosestPoint of every hypothesis onto
/// the model, then a verification of all the frame's hypotheses at once by pcl::PapazovHV
/// (support, penalty, conflict graph). It takes the same segments and database as
/// CvfhCrhIcpEstimator, so a comparison measures the estimation.
///
/// Where PCL 1.13 (Debian 12) is broken, binpick's code stands in:
/// - pcl::GlobalHypothesesVerification, the framework's usual verifier, keeps of each model
///   only the points whose normal it could *not* estimate (an inverted test in addModel), so
///   it verifies nothing meaningfully: PapazovHV, PCL's other global verifier, replaces it;
/// - PCL's occlusion reasoning (occlusion_reasoning::ZBuffering) fills only part of its depth
///   buffer and reads the rest uninitialised, which changes the verified set from run to run:
///   the visible part of each hypothesis is computed here (self-occlusion by a z-buffer, then
///   against the capture through the cell's intrinsics);
/// - pcl::CRHAlignment reads uninitialised memory too: crh_roll_peaks() computes its phase
///   correlation.
/// Nearest views are found by brute force (exact, where the framework asks FLANN).
///
/// With point-pair hypotheses (`hypotheses`), PCL's own PPF (Drost et al. 2010) is the peer of
/// binpick's PpfMatcher: pcl::PPFEstimation over the oriented surface of the view database,
/// pcl::PPFHashMapSearch, and per segment pcl::PPFRegistration's pose (PCL 1.13 gives the best
/// cluster's only), refined and verified with the others.

#include <memory>
#include <vector>

#include "binpick/perception/cvfh_crh_icp_estimator.hpp"

namespace binpick::eval {

struct PclReferenceParams {
  perception::HypothesisSource hypotheses = perception::HypothesisSource::Cvfh;  ///< CVFH + CRH, PCL's PPF, or both
  double ppf_sampling = 0.05;       ///< [x diameter] model and segment voxel, the hash map's distance step
  /// The hash map's angle step, made as fine as the next one that PCL 1.13's PPFRegistration
  /// indexes without writing past its accumulator (12 becomes 10.59).
  double ppf_angle_step_deg = 12;
  int ppf_reference_stride = 5;     ///< PPFRegistration's scene reference point sampling rate
  double ppf_normal_radius = 0.1;   ///< [x diameter] segment normals (pcl::NormalEstimation)
  int nearest_views = 5;            ///< database signatures per segment signature (the framework's NN; as binpick's)
  int max_rolls = 5;                ///< CRH peaks per match (CRHAlignment's default)
  int icp_iterations = 30;          ///< pcl::IterativeClosestPoint per hypothesis ...
  double icp_max_distance = 0.015;  ///< [m] ... correspondence distance
  /// pcl::PapazovHV (Papazov and Burschka, ACCV 2010), PCL's defaults for its thresholds.
  double resolution = 0.005;          ///< [m] voxel of the verification's scene and models
  double inlier_threshold = 0.005;    ///< [m] a scene point this close to a model point is explained
  double occlusion_threshold = 0.01;  ///< [m] model points this far behind the capture are occluded
  double support_threshold = 0.1;     ///< explained scene points / model points, at least
  double penalty_threshold = 0.1;     ///< visible model points explaining nothing / model points, at most
  double conflict_threshold = 0.02;   ///< shared explained points / model points above which two hypotheses conflict
  int num_threads = 2;                ///< ICP in parallel; 0: all cores
};

/// The reference's distances taken from binpick's own for the same object, so that both are
/// scaled to the model alike: ICP as the estimator's icp_* settings, the verification's inlier
/// and occlusion thresholds as its inlier_distance and free_space_tolerance, its voxel as the
/// database's view voxel; the hypothesis sources and the point pairs' steps as the estimator's.
PclReferenceParams reference_params_like(const perception::EstimatorParams& estimator, const perception::ViewDatabase& database);

struct PclReferenceResult {
  std::vector<perception::Detection> detections;  ///< verified, in segment order (score = inlier_ratio)
  int hypotheses = 0;                 ///< ICP runs, all verified together
  double descriptor_seconds = 0.0;    ///< descriptors, matching, CRH
  double icp_seconds = 0.0;
  double verification_seconds = 0.0;  ///< visible parts and PapazovHV
};

/// Thread-safe after construction (estimate() is const).
class PclReferenceEstimator {
 public:
  /// @throws InputError for a database without descriptors or bad parameters
  PclReferenceEstimator(perception::ViewDatabase database, geometry::Intrinsics intrinsics, PclReferenceParams params = {});
  ~PclReferenceEstimator();
  PclReferenceEstimator(PclReferenceEstimator&&) noexcept;
  PclReferenceEstimator& operator=(PclReferenceEstimator&&) noexcept;

  /// The poses of the objects in the segments (world frame) of a capture taken from
  /// T_world_camera; `points_camera` is the whole capture, row-major over the intrinsics'
  /// image (NaN allowed), for the occlusion reasoning.
  /// @throws InputError when points_camera does not match the intrinsics
  PclReferenceResult estimate(const std::vector<perception::Segment>& segments, const Pose& T_world_camera,
                              const std::vector<Eigen::Vector3f>& points_camera) const;

  const perception::ViewDatabase& database() const;
  const PclReferenceParams& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::eval
