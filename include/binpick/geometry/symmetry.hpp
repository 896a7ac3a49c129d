#pragma once
/// @file
/// Symmetries of an object (docs/architecture.md, "Metrics"): the rigid transformations that map its surface
/// onto itself within a tolerance, as the BOP benchmark defines them: discrete ones, and
/// continuous ones (any angle about an axis), discretized where a metric needs a finite set.

#include <cstdint>
#include <vector>

#include "binpick/geometry/triangle_mesh.hpp"
#include "binpick/types.hpp"

namespace binpick::geometry {

/// A rotation by any angle about the line through `offset` along `axis` (object frame).
struct ContinuousSymmetry {
  Vec3 axis = Vec3::UnitZ();   ///< unit
  Vec3 offset = Vec3::Zero();  ///< [m] a point on the axis
};

/// An object's symmetry group in its own frame, in BOP's form (models_info.json's
/// `symmetries_discrete` and `symmetries_continuous`): the group is every discrete element
/// (and the identity) followed by any rotation about the continuous axes.
struct Symmetries {
  std::vector<Pose> discrete;                  ///< T_object_object', the identity not included
  std::vector<ContinuousSymmetry> continuous;  ///< at most one axis for a rigid part that is not a ball

  bool empty() const { return discrete.empty() && continuous.empty(); }

  /// Every transformation of the group, the identity first: each discrete element (and the
  /// identity) composed with the continuous rotations, discretized as BOP does so that a point
  /// on a circle of diameter `diameter` moves at most `max_step` x `diameter` per step
  /// (ceil(pi / max_step) angles; BOP uses 0.01: 315 angles).
  std::vector<Pose> transformations(double max_step = 0.01) const;
};

struct SymmetryDetectionParams {
  double tolerance = 0.01;  ///< x the mesh diameter: every surface point must land this close to the surface
  int max_order = 48;       ///< highest order of a discrete rotation about one axis that is looked for
  int test_points = 1500;   ///< surface points mapped per candidate transformation (0.5 % may miss)
  std::uint64_t seed = 1;   ///< surface sampling
};

/// Finds the symmetry group of a mesh: the proper rotations about its area centroid under
/// which every sampled surface point lands within the tolerance of the surface, both ways.
/// Candidates: 2-fold turns about the principal axes of the surface's second moments; where
/// two moments are equal, n-fold (up to max_order) or continuous rotation about the third axis
/// and flips about every direction across it (swept every 0.25 degrees); where all three are
/// equal, axes through the centroid and the mesh's face centres, vertices and edge midpoints.
/// The group is the closure of what passes. Works on the surface alone: a mesh that is not
/// watertight is fine.
/// @throws InputError for an empty mesh or one without area
Symmetries detect_symmetries(const TriangleMesh& mesh, const SymmetryDetectionParams& params = {});

/// Largest distance [m] from a surface point mapped by `T_object_object` to the surface
/// (sampled both ways as detect_symmetries does, nearest neighbour among dense surface
/// samples); infinity when a point lands farther than 3 tolerances away.
double symmetry_deviation(const TriangleMesh& mesh, const Pose& T_object_object, const SymmetryDetectionParams& params = {});

}  // namespace binpick::geometry
