#pragma once
/// @file
/// Static geometry of the bin cell: an open box (bin) standing on a table.

#include <array>
#include <vector>

#include "binpick/geometry/primitive.hpp"
#include "binpick/geometry/triangle_mesh.hpp"

namespace binpick::geometry {

/// An open rectangular bin. Its frame sits at the centre of the inner bottom surface,
/// z up, x along the inner length.
struct Bin {
  Vec3 inner_size{0.40, 0.30, 0.15};  ///< [m] inner length, width, wall height above the bottom
  double wall_thickness = 0.01;       ///< [m] walls and bottom
  Pose T_world_bin = Pose::Identity();

  /// The five boxes in the world frame: the bottom first, then the four walls.
  std::vector<Primitive> boxes() const;
  /// The closed surfaces of those boxes, in the world frame.
  TriangleMesh mesh() const;
  /// True when a world point lies inside the bin's inner volume (up to the rim), with margin.
  bool contains(const Vec3& p_world, double margin = 0.0) const;
  /// From a point (bin frame) to each inner wall, +x, -x, +y, -y in turn; negative beyond it.
  std::array<double, 4> wall_gaps(const Vec3& p_bin) const;
  /// The inward unit normal (bin frame) of inner wall `w` (0..3: +x, -x, +y, -y).
  static Vec3 wall_inward(int w);
};

/// A table top: a box whose upper face is at the frame origin, z up.
struct Table {
  Vec3 size{1.2, 0.8, 0.05};  ///< [m] length, width, thickness
  Pose T_world_table = Pose::Identity();

  Primitive box() const;  ///< in the world frame
  TriangleMesh mesh() const;
};

/// Closed box mesh with the given half extents, centred at the origin.
TriangleMesh box_mesh(const Vec3& half_extents);

}  // namespace binpick::geometry
