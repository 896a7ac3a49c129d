#pragma once
/// @file
/// What a candidate view would reveal (paper Sec. 3, later trials), predicted by rendering
/// what the robot believes lies in the bin: the bin, the recognized objects'
/// meshes at their poses (the one about to be picked left out by the caller), and the
/// occupancy map's occupied cells that no mesh explains, as cubes. Rays are cast (Embree) from
/// the candidate's pose with the sensor's intrinsics, at reduced resolution; each ray that
/// returns a point the map would keep observes the cells it crosses and ends in, as the map's
/// own insertion does; with the camera's projector shadow on, rays whose point the projector
/// does not light return nothing, as in DepthCamera. The score is the number of the map's occluded (never observed) cells
/// observed that way. Unlike scoring each occluded cell by a line of sight through unknown
/// space, the recognized meshes also stand where the map knows nothing (the objects' hidden
/// sides), so the rays stop where the real ones will.

#include <memory>
#include <vector>

#include "binpick/geometry/triangle_mesh.hpp"
#include "binpick/render/depth_camera.hpp"
#include "binpick/types.hpp"

namespace binpick::planning {

class OccupancyMap;

struct RevealPredictionParams {
  /// Spacing of the rays where they meet the bin bottom, in map cells: the image is sampled
  /// every max(1, spacing x resolution x f / distance) pixels.
  double ray_spacing = 0.5;
  /// Occupied cells this many cells (or fewer) from a mesh's cell are the mesh's, not cubes.
  int explained_cells = 1;
};

class RevealPredictor {
 public:
  /// Builds the scene model. `objects_world`: the recognized objects' meshes, world frame.
  RevealPredictor(const OccupancyMap& map, const std::vector<geometry::TriangleMesh>& objects_world,
                  const render::DepthCameraParams& camera, RevealPredictionParams params = {});
  ~RevealPredictor();
  RevealPredictor(RevealPredictor&&) noexcept;
  RevealPredictor& operator=(RevealPredictor&&) noexcept;

  /// How many of the map's occluded cells a capture from T_world_camera would observe.
  /// Thread-safe.
  int revealed(const Pose& T_world_camera) const;
  /// Their centres (world frame).
  std::vector<Vec3> revealed_cells(const Pose& T_world_camera) const;

  int occluded_cells() const;     ///< the map's occluded cells inside the bin
  int unexplained_cells() const;  ///< occupied cells no mesh explains, in the scene as cubes

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Spearman's rank correlation of two samples of equal size (ties get their mean rank): how
/// well predicted scores rank the candidates as the captures did. NaN when either sample is
/// constant or holds fewer than two values.
double rank_correlation(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace binpick::planning
