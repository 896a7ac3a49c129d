#pragma once
/// @file
/// The discriminator's input (paper Sec. 4.3): the points inside the volume each finger sweeps
/// while it closes, counted on a fixed grid per finger, plus what does not depend on which part
/// it is: the grasp's approach angle to the vertical, its distance to the nearest bin wall, its
/// contact quality, its opening, the object's size, and how the closed fingers take it (how
/// much of the pads it fills, how far the closing line passes from its centroid). The fingers
/// may touch neighbouring objects and still succeed; the learned model tells which
/// distributions of points do. A model trained on trials of many parts applies to a part it
/// never saw.

#include <array>
#include <vector>

#include <Eigen/Core>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/gripper.hpp"
#include "binpick/perception/nearest_neighbors.hpp"
#include "binpick/types.hpp"

namespace binpick::planning {

struct SweptVolumeParams {
  int cells_closing = 3;           ///< grid cells per finger along the closing direction
  int cells_width = 2;             ///< ... across it (the finger's width)
  int cells_length = 4;            ///< ... along the finger
  double saturation = 20;          ///< points in a cell that make its value 1 (2 mm voxel clouds)
  double target_clearance = 0.004; ///< [m] points this close to the target's model are its own
  double wall_scale = 0.10;        ///< [m] wall distances at or beyond this give 1
  double size_scale = 0.20;        ///< [m] object sizes at or beyond this give 1
  double arm_scale = 0.05;         ///< [m] gravity arms at or beyond this give 1
};

/// How the closing fingers take the target. A part gripped on a sliver of the pads, or far
/// from its centre of mass (it turns between the pads about the closing line as it is lifted),
/// slips out where the swept volume is empty.
struct Grip {
  double pad_depth = 0;    ///< [m] how far behind the fingertips the target reaches between the fingers (<= finger length)
  /// [m] the lever of gravity about the closing line: from the line (through the target's
  /// points between the fingers) to the centroid of the target's points, across the vertical.
  double gravity_arm = 0;
};

/// The grip of a grasp at T_world_tool opened to `opening` on the target's model points placed
/// at its pose (world frame, e.g. its surface every 3 mm; their centroid stands for the centre
/// of mass); `down`: the direction of gravity.
/// `target_world`: any container of points PointAccess reads (binpick/point_access.hpp).
template <class Points, EnableIfPoints<Points> = 0>
Grip grip_of(const Points& target_world, const Pose& T_world_tool, double opening, const geometry::GripperGeometry& gripper,
             const Vec3& down);

/// The same with the target's kd-tree and centroid_of() its points given (built once per
/// object for its many grasps): only the points between the fingers are visited.
Grip grip_of(const perception::NearestNeighbors& target, const Vec3& centroid, const Pose& T_world_tool, double opening,
             const geometry::GripperGeometry& gripper, const Vec3& down);

/// The mean of the points (zero for none), any container of points PointAccess reads.
template <class Points, EnableIfPoints<Points> = 0>
Vec3 centroid_of(const Points& points) {
  Vec3 sum = Vec3::Zero();
  for (const auto& q : points) sum += position_of(q).template cast<double>();
  return points.size() == 0 ? sum : Vec3(sum / static_cast<double>(points.size()));
}

template <class Points, EnableIfPoints<Points>>
Grip grip_of(const Points& target_world, const Pose& T_world_tool, double opening, const geometry::GripperGeometry& gripper,
             const Vec3& down) {
  if (target_world.size() == 0) return {};
  return grip_of(perception::NearestNeighbors(target_world), centroid_of(target_world), T_world_tool, opening, gripper, down);
}

/// What the feature takes from the grasp set and the model besides the points.
struct GraspTraits {
  double contact_quality = 1.0;  ///< Grasp::contact_quality
  double object_size = 0.0;      ///< [m] the model's bounding-box diagonal
  Grip grip;                     ///< grip_of() the grasp
};

/// The box (tool frame) that the finger on `side` (-1: the -x finger, +1: the +x one) sweeps
/// from `opening` to the centre line.
geometry::Primitive finger_swept_box(const geometry::GripperGeometry& gripper, double opening, int side);

struct GraspFeature {
  /// [0, 1] each: the two fingers' cells, then approach angle / pi, wall distance / wall_scale,
  /// contact quality, opening / max_opening, object size / size_scale, pad depth / finger
  /// length, gravity arm / arm_scale
  std::vector<float> values;
  int points_in_volume = 0;   ///< points counted (both fingers), before saturation
  double approach_angle = 0;  ///< [rad] of the approach from straight down
  double wall_distance = 0;   ///< [m] horizontal, tool origin to the nearest inner wall
};

/// Thread-safe.
class SweptVolume {
 public:
  /// @throws InputError for grid sizes < 1 or non-positive saturation, clearance or scales
  SweptVolume(geometry::GripperGeometry gripper, geometry::Bin bin, SweptVolumeParams params = {});

  /// The grid cells of both fingers: the first values of a feature.
  int cell_count() const;
  /// cell_count() + 7.
  int feature_size() const;

  /// Which points of `scene` (the merged cloud, world frame) are the target's own: within
  /// target_clearance of its model points placed at its pose (`target`). The fingers are meant
  /// to touch them, so feature() leaves them out. Computed once per object, not per grasp.
  std::vector<bool> target_points(const perception::NearestNeighbors& scene, const perception::NearestNeighbors& target) const;

  /// The feature of a grasp at T_world_tool opened to `opening`: the points of `scene` in the
  /// fingers' boxes, but for those `is_target` marks (from target_points(), one per scene point).
  /// Cell order: finger -x then +x; per finger closing (outer to inner) slowest, then width
  /// (-y to +y), then length (fingertip to palm).
  /// @throws InputError when is_target does not have one value per scene point
  GraspFeature feature(const perception::NearestNeighbors& scene, const std::vector<bool>& is_target, const Pose& T_world_tool,
                       double opening, const GraspTraits& traits) const;

  /// The feature of the same grasp turned half a turn about its approach: the fingers swap
  /// and their width axes reverse (exact up to points on cell boundaries); the grip is the same.
  GraspFeature half_turned(const GraspFeature& f) const;

  const SweptVolumeParams& params() const { return params_; }
  const geometry::GripperGeometry& gripper() const { return gripper_; }

 private:
  geometry::GripperGeometry gripper_;
  geometry::Bin bin_;
  SweptVolumeParams params_;
};

}  // namespace binpick::planning
