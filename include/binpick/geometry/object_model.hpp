#pragma once
/// @file
/// The object to pick: its surface, its physics decomposition and its symmetries.

#include <cstdint>
#include <string>
#include <vector>

#include "binpick/geometry/primitive.hpp"
#include "binpick/geometry/symmetry.hpp"
#include "binpick/geometry/triangle_mesh.hpp"

namespace binpick::geometry {

/// Everything binpick knows about the object type in the bin, in the object frame, metres.
struct ObjectModel {
  std::string name;
  TriangleMesh mesh;                ///< visual surface (rendering, views, pose metrics)
  std::vector<Primitive> collision; ///< convex decomposition used by the physics
  Symmetries symmetries;            ///< its symmetry group (docs/architecture.md, "Metrics"): poses equal under it are one
  double density = 1200.0;          ///< [kg/m^3] for the physics
  std::vector<std::string> warnings;///< what loading noticed (a mesh that is not watertight)

  double diameter() const { return mesh.diameter(); }
};

/// What tells one object from another, so that a view database or a step state made for one
/// part is not used for another: its name and a hash of its surface as loaded (the vertices in
/// metres, so the scale counts, and the triangles) and of its symmetry group.
struct ObjectIdentity {
  std::string name;
  std::uint64_t hash = 0;  ///< 0: unknown (a view database built from scans)
  bool known() const { return hash != 0; }
  /// "NAME (surface hash 0123456789abcdef)"
  std::string describe() const;
};

/// The identity of an object: its coordinates rounded to 1 micrometre (and the symmetry
/// elements to 1e-6), so the same part loaded on any machine gives the same hash.
ObjectIdentity identity_of(const ObjectModel& object);

}  // namespace binpick::geometry
