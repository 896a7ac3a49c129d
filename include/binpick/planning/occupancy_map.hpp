#pragma once
/// @file
/// OccupancyMap (paper Sec. 3, later trials): an OctoMap of the bin built from the previous
/// captures and their sensor origins. Cells holding captured points are occupied, cells their
/// rays crossed are free, and the unknown cells inside the bin volume are the occluded ones,
/// hidden behind occupied cells from every view so far. A candidate view is scored by the
/// occluded cells it would reveal (RevealPredictor).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/triangle_mesh.hpp"
#include "binpick/params.hpp"
#include "binpick/types.hpp"

namespace binpick::planning {

struct OccupancyMapParams {
  double resolution = 0.01;  ///< [m] cell size
  double max_range = 2.0;    ///< [m] rays longer than this are cut (OctoMap's maxrange)

  /// The cell file's fields of it (`view_planning.occupancy_resolution`).
  static const ParamSchema<OccupancyMapParams>& schema();
};

/// Not thread-safe while inserting; the queries are const and may run in parallel.
class OccupancyMap {
 public:
  /// @throws InputError for a resolution that is not positive
  OccupancyMap(geometry::Bin bin, OccupancyMapParams params = {});
  ~OccupancyMap();
  OccupancyMap(const OccupancyMap& other);  ///< a deep copy
  OccupancyMap& operator=(const OccupancyMap& other);
  OccupancyMap(OccupancyMap&&) noexcept;
  OccupancyMap& operator=(OccupancyMap&&) noexcept;

  /// Adds a capture: world-frame points (NaN skipped; only those inside the bin's volume and
  /// up to 5 cm above its rim are kept) seen from sensor_origin.
  void insert(const std::vector<Eigen::Vector3f>& points_world, const Vec3& sensor_origin);

  /// The point insert() stores for a world-frame point (moved just inside the bin when it lies
  /// up to 1 cm behind a wall or the bottom), or none when it drops it.
  std::optional<Vec3> kept_point(const Vec3& p_world) const;

  /// Centres of the cells inside the bin volume that are occupied / never observed (occluded).
  std::vector<Vec3> occupied_cells() const;
  std::vector<Vec3> occluded_cells() const;

  /// OctoMap's full form (every cell's log-odds: a map read back updates as the original) and
  /// back, for the step state.
  std::string to_bytes() const;
  /// @throws InputError for bytes that are not an OctoMap of this resolution
  static OccupancyMap from_bytes(geometry::Bin bin, OccupancyMapParams params, const std::string& bytes);

  /// How many of `cells` have been observed (occupied or free).
  int observed(const std::vector<Vec3>& cells) const;

  /// A removed object (the pick target, in the world frame): the cells its surface passes
  /// through become free, so later plans look through where it was at what it hid.
  void clear(const geometry::TriangleMesh& mesh_world);

  /// Marks a cell occupied (tests, known obstacles).
  void set_occupied(const Vec3& p_world);
  /// Marks a cell free.
  void set_free(const Vec3& p_world);

  const geometry::Bin& bin() const;
  double resolution() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Does the segment from a to b pass through the box (end points excluded)?
bool segment_hits_box(const Vec3& a, const Vec3& b, const geometry::Primitive& box);

}  // namespace binpick::planning
