#pragma once
/// @file
/// Poses from outside (a robot controller, a JSON request, a Python array) as rigid
/// transforms. A controller's pose in float32 is orthonormal to about 1e-6 only; such a pose is
/// taken, its rotation re-orthonormalized, and the caller may report the correction.

#include <string>

#include "binpick/types.hpp"

namespace binpick {

/// ||R^T R - I|| (Frobenius) up to which a rotation is re-orthonormalized rather than refused.
constexpr double kOrthonormalTolerance = 1e-4;

/// The rigid transform of a 4x4 matrix: its rotation re-orthonormalized (the nearest rotation,
/// by SVD) when ||R^T R - I|| <= kOrthonormalTolerance; `deviation`, when given, gets that norm.
/// @throws InputError naming `source` and `field`: a non-finite entry, a last row other than
///         0 0 0 1, a reflection, or a rotation further from orthonormal (with the deviation)
Pose rigid_transform(const Mat4& m, const std::string& source, const std::string& field, double* deviation = nullptr);

}  // namespace binpick
