#pragma once
/// @file
/// Pose aliases, point types and the frame-naming rule used throughout binpick.
///
/// Frame-naming rule: `T_a_b` is the pose of frame b expressed in frame a; it maps
/// coordinates in b to coordinates in a, so `T_world_object = T_world_camera * T_camera_object`.
/// All lengths are metres, all angles radians unless a name says otherwise (`_deg`).

#include <Eigen/Geometry>

namespace binpick {

using Pose = Eigen::Isometry3d;  ///< rigid transform T_a_b
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;

/// Instance ids in rendered ground truth that are not objects.
constexpr int kNoReturn = -1;    ///< pixel without a depth return
constexpr int kBackground = -2;  ///< bin, table or other static geometry

}  // namespace binpick
