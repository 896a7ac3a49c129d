#pragma once
/// @file
/// Ray casting against posed triangle meshes with Embree 3 (the Embree types stay in src/).

#include <memory>
#include <optional>
#include <vector>

#include "binpick/geometry/triangle_mesh.hpp"

namespace binpick::render {

/// A static scene of posed meshes, each tagged with an integer id.
/// @note Build it (add, then commit) from one thread; once committed, intersect() and
///       occluded() are thread-safe.
class RayCaster {
 public:
  struct Hit {
    double distance;  ///< [m] along the (unit) ray direction
    int id;           ///< id of the mesh that was hit
    Vec3 normal;      ///< unit geometric normal of the hit triangle, world frame
  };

  struct Ray {
    Vec3 origin;
    Vec3 direction;       ///< unit
    double max_distance;  ///< [m]
  };

  RayCaster();
  ~RayCaster();
  RayCaster(RayCaster&&) noexcept;
  RayCaster& operator=(RayCaster&&) noexcept;

  /// Adds `mesh` placed at T_world_mesh; hits on it report `id`. Empty meshes are ignored.
  void add(const geometry::TriangleMesh& mesh, const Pose& T_world_mesh, int id);
  /// Builds the acceleration structure. Required before the first query.
  void commit();

  /// Nearest hit of the ray origin + t * direction, 0 < t < max_distance (direction: unit).
  std::optional<Hit> intersect(const Vec3& origin, const Vec3& direction, double max_distance) const;
  /// True when anything lies on the ray within (0, max_distance).
  bool occluded(const Vec3& origin, const Vec3& direction, double max_distance) const;

  /// Many rays at once, traced in packets of 16 (several times faster for coherent rays,
  /// e.g. neighbouring pixels). Same results as the single-ray calls.
  std::vector<std::optional<Hit>> intersect(const std::vector<Ray>& rays) const;
  std::vector<bool> occluded(const std::vector<Ray>& rays) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::render
