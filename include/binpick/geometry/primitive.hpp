#pragma once
/// @file
/// Convex collision primitives: the physics decomposition of an object or of the cell.

#include <vector>

#include "binpick/types.hpp"

namespace binpick::geometry {

/// One convex collision shape in its parent's frame.
struct Primitive {
  enum class Shape { Box, Cylinder, Capsule, Sphere, ConvexHull };

  Shape shape = Shape::Box;
  Pose T_parent_primitive = Pose::Identity();
  /// Box: half extents. Cylinder/Capsule: (radius, half length along local z, unused).
  /// Sphere: (radius, unused, unused). ConvexHull: unused.
  Vec3 size = Vec3::Zero();
  std::vector<Vec3> hull_vertices;  ///< ConvexHull only, in the primitive frame

  static Primitive box(const Vec3& half_extents, const Pose& T_parent_primitive = Pose::Identity());
  static Primitive cylinder(double radius, double half_length, const Pose& T_parent_primitive = Pose::Identity());
  static Primitive capsule(double radius, double half_length, const Pose& T_parent_primitive = Pose::Identity());
  static Primitive sphere(double radius, const Pose& T_parent_primitive = Pose::Identity());
  static Primitive convex_hull(std::vector<Vec3> vertices, const Pose& T_parent_primitive = Pose::Identity());
};

}  // namespace binpick::geometry
