#pragma once
/// @file
/// Segmentation-free pose hypotheses from point-pair features (beyond the paper): Drost, Ulrich,
/// Navab and Ilic 2010, "Model globally, match locally", with the refinements of Vidal, Lin and
/// Martí 2018 (the best classical method of the BOP challenge): normal-aware subsampling of
/// model and scene, votes into the neighbouring feature bins against the sensor's noise, one
/// vote per (quantized feature, rotation bin) of a scene reference point, and pose clustering.
/// The poses go on to the estimator's ICP and verification like CVFH + CRH's
/// (cvfh_crh_icp_estimator.hpp).

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "binpick/types.hpp"

namespace binpick::perception {

/// Points with unit normals (the normal points out of the surface, towards where it was seen).
struct OrientedPoints {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;
  std::size_t size() const { return points.size(); }
};

struct PpfParams {
  /// [x object diameter] model and scene subsampling, and the feature's distance step
  /// (Drost's 0.05; Vidal's as well).
  double sampling = 0.05;
  /// The cost of voting grows with the square of the model's points: where the sampling
  /// leaves more than this many (a large surface for its diameter: a cup's inside and
  /// outside), the step grows until it leaves no more.
  int max_model_points = 400;
  double angle_step_deg = 12.0;  ///< the feature's angle step (Drost: 30 bins over a turn)
  int rotation_bins = 30;        ///< of the vote's rotation about the reference normal
  int reference_stride = 5;      ///< every n-th subsampled scene point is a reference point (Drost: 5)
  /// Vidal's subsampling: points of one voxel whose normals differ by more than this are kept apart.
  double subsample_normal_deg = 30.0;
  /// Vidal's noise handling: a feature within this fraction of a bin's edge (in each of its four
  /// dimensions) also votes into the neighbouring bin.
  double neighbour_margin = 0.25;
  /// Pose clustering: poses within these of a cluster's best pose join it.
  double cluster_distance = 0.1;  ///< [x object diameter]
  double cluster_angle_deg = 30.0;
  double min_votes_share = 0.1;   ///< clusters with fewer votes than this x the best one's are dropped
  int max_poses = 200;            ///< clusters returned at most
  int num_threads = 2;            ///< 0: all cores; the result does not depend on it
};

/// A clustered pose hypothesis.
struct PpfPose {
  Eigen::Matrix4f T_scene_model = Eigen::Matrix4f::Identity();  ///< the best-voted pose of the cluster
  int votes = 0;  ///< of all poses in the cluster
};

/// Thread-safe after construction (match() is const).
class PpfMatcher {
 public:
  /// Subsamples the model (object frame) and builds the hash table of all its point pairs.
  /// @param diameter [m] of the object: the largest pair distance and the unit of the steps
  /// @throws InputError for fewer than 3 model points, normals that are not unit, or bad params
  PpfMatcher(const OrientedPoints& model, double diameter, PpfParams params = {});
  ~PpfMatcher();
  PpfMatcher(PpfMatcher&&) noexcept;
  PpfMatcher& operator=(PpfMatcher&&) noexcept;

  /// The poses of the model in the scene (the frame of the points given), most votes first.
  /// Reference points are every reference_stride-th point of the subsampled scene; each pairs
  /// with every subsampled scene point within the diameter.
  std::vector<PpfPose> match(const OrientedPoints& scene) const;

  /// The model after subsampling (object frame).
  const OrientedPoints& model() const;
  /// [m] the distance step: subsampling voxel and feature distance quantum (sampling x the
  /// diameter, or more for max_model_points).
  double step() const;
  const PpfParams& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Normal-aware voxel subsampling (Vidal et al. 2018): per voxel of `voxel` [m], the points
/// are grouped by normal (a point joins the first group whose first normal is within
/// `max_normal_deg` of its own); each group gives its mean point and normalized mean normal.
/// In order of first appearance: the same input gives the same output.
OrientedPoints subsample_oriented(const OrientedPoints& points, double voxel, double max_normal_deg);

/// Unit normals of `points` from the covariance of their neighbours within `radius` [m],
/// turned towards `viewpoint` (the camera). A point with fewer than 3 neighbours is dropped.
OrientedPoints estimate_normals(const std::vector<Eigen::Vector3f>& points, double radius,
                                const Eigen::Vector3f& viewpoint, int num_threads = 1);

}  // namespace binpick::perception
