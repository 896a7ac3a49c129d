#pragma once
/// @file
/// The object to pick: its surface, its physics decomposition and its symmetries.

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

}  // namespace binpick::geometry
