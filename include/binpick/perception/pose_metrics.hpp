#pragma once
/// @file
/// Pose errors (DESIGN.md Sec. 6): ADD, the mean distance between model points under two
/// poses, and ADD-S, the mean distance from each model point under one pose to the closest
/// model point under the other (for symmetric objects).

#include <vector>

#include <Eigen/Core>

#include "binpick/types.hpp"

namespace binpick::perception {

/// Mean || T_a p - T_b p || over the model points [m].
double add_error(const std::vector<Eigen::Vector3f>& model, const Pose& T_a, const Pose& T_b);

/// Mean over p of min over q || T_a p - T_b q || [m] (exact, kd-tree).
double adds_error(const std::vector<Eigen::Vector3f>& model, const Pose& T_a, const Pose& T_b);

/// ADD-S for symmetric objects, ADD otherwise.
double pose_error(const std::vector<Eigen::Vector3f>& model, const Pose& T_a, const Pose& T_b, bool symmetric);

/// Rotation angle between two poses [rad].
double rotation_error(const Pose& T_a, const Pose& T_b);

}  // namespace binpick::perception
