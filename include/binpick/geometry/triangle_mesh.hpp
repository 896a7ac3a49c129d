#pragma once
/// @file
/// Indexed triangle mesh, the geometry every other module renders, collides or samples.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "binpick/types.hpp"

namespace binpick::geometry {

/// Indexed triangle mesh in metres. Triangles are counter-clockwise seen from outside.
struct TriangleMesh {
  std::vector<Vec3> vertices;
  std::vector<Eigen::Vector3i> triangles;  ///< vertex indices

  bool empty() const { return triangles.empty(); }
  Eigen::AlignedBox3d bounds() const;

  /// @return this mesh with every vertex mapped by T_new_this.
  TriangleMesh transformed(const Pose& T_new_this) const;

  /// Appends the vertices and triangles of another mesh (indices are shifted).
  void append(const TriangleMesh& other);

  double surface_area() const;

  /// Enclosed volume by the divergence theorem (positive for outward-facing triangles).
  double volume() const;

  /// True when every edge is shared by exactly two triangles with opposite orientation
  /// (closed, manifold, consistently oriented).
  bool is_watertight() const;

  /// Largest distance between two vertices (exact, brute force: O(n^2) in the vertices).
  double diameter() const;

  /// Unit normal of triangle i (zero for a degenerate triangle).
  Vec3 face_normal(std::size_t i) const;

  /// Points covering the surface: the vertices and a barycentric grid on each triangle with
  /// edges of at most `spacing` [m] (at most 50 steps per edge).
  std::vector<Vec3> surface_points(double spacing) const;
};

}  // namespace binpick::geometry
