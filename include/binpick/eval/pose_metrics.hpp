#pragma once
/// @file
/// Pose errors (docs/architecture.md, "Metrics"). Symmetry-aware ones take the object's symmetry group as
/// the list of its transformations (geometry::Symmetries::transformations(), the identity
/// among them) and score the estimate against the nearest symmetric copy of the truth: ADD
/// under the group, and BOP's MSSD and MSPD. ADD-S (closest points) is kept for comparison:
/// it is lenient for discrete symmetries (a hexagon turned 30 degrees scores as right).

#include <vector>

#include <Eigen/Core>

#include "binpick/geometry/camera.hpp"
#include "binpick/types.hpp"

namespace binpick::eval {

/// Mean || T_a p - T_b p || over the model points [m].
double add_error(const std::vector<Eigen::Vector3f>& model, const Pose& T_a, const Pose& T_b);

/// Mean over p of min over q || T_a p - T_b q || [m] (exact, kd-tree).
double adds_error(const std::vector<Eigen::Vector3f>& model, const Pose& T_a, const Pose& T_b);

/// The smallest error of an estimate against the symmetric copies of the truth, and the copy.
struct SymmetricError {
  double error = 0.0;
  Pose T_truth = Pose::Identity();  ///< T_truth * S for the best symmetry S
};

/// ADD under the symmetry group: min over S of the mean || T_est p - T_truth S p || [m].
SymmetricError add_symmetric_error(const std::vector<Eigen::Vector3f>& model, const Pose& T_est, const Pose& T_truth,
                                   const std::vector<Pose>& symmetries);

/// BOP's Maximum Symmetry-aware Surface Distance: min over S of max over the mesh vertices of
/// || T_est v - T_truth S v || [m].
double mssd_error(const std::vector<Vec3>& vertices, const Pose& T_est, const Pose& T_truth,
                  const std::vector<Pose>& symmetries);

/// BOP's Maximum Symmetry-aware Projection Distance: min over S of max over the vertices of
/// the image distance between their projections [px]; poses in the camera frame.
double mspd_error(const std::vector<Vec3>& vertices, const geometry::Intrinsics& intrinsics, const Pose& T_camera_est,
                  const Pose& T_camera_truth, const std::vector<Pose>& symmetries);

/// Rotation angle between two poses [rad].
double rotation_error(const Pose& T_a, const Pose& T_b);

}  // namespace binpick::eval
