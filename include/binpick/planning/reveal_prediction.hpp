#pragma once
/// @file
/// What a candidate view would reveal (paper Sec. 3, later trials), predicted by rendering
/// what the robot believes lies in the bin: the bin, the recognized objects' meshes at their
/// poses (the one about to be picked left out by the caller), and the occupancy map's occupied
/// cells that no mesh explains, as cubes. Rays are cast (Embree) from the candidate's pose with
/// the sensor's intrinsics at reduced resolution: one ray per block of pixels, whose pixels are
/// splatted on the plane it hit inside a surface and ray-cast one by one (up to 4 x 4) at the
/// surfaces' edges. As in the map's own (discretized) insertion, every cell holding a returned
/// point the map keeps is observed, with the cells on the line from the sensor to its centre.
/// The sensor model is the camera's: its range, its projector's shadow (points the projector
/// does not light return nothing) and its depth noise (a point also returns one standard
/// deviation nearer and farther). The score is the number of the map's occluded (never
/// observed) cells observed that way. Unlike a line of sight to each occluded cell through
/// unknown space, the recognized meshes also stand where the map knows nothing (the objects'
/// hidden sides), so the rays stop where the real ones will.

#include <memory>
#include <vector>

#include "binpick/geometry/triangle_mesh.hpp"
#include "binpick/geometry/camera.hpp"
#include "binpick/types.hpp"

namespace binpick::planning {

class OccupancyMap;

struct RevealPredictionParams {
  /// Spacing of the blocks' rays where they meet the bin's centre, in map cells: a block is
  /// max(1, spacing x resolution x f / distance) pixels wide. 0.25 predicts a noise-free capture
  /// cell for cell (tests/test_reveal_prediction.cpp); 1 ranks the views as well, faster.
  double ray_spacing = 1.0;
  /// Occupied cells this many cells (or fewer) from a mesh's cell are the mesh's, not cubes.
  int explained_cells = 1;
};

struct RevealPrediction {
  std::vector<Vec3> revealed_cells;  ///< centres (world) of the occluded cells observed
  int object_cells = 0;              ///< cells in which it sees a recognized object's surface
};

class RevealPredictor {
 public:
  /// Builds the scene model. `objects_world`: the recognized objects' meshes, world frame.
  /// Refers to `map`, which must outlive it.
  RevealPredictor(const OccupancyMap& map, const std::vector<geometry::TriangleMesh>& objects_world,
                  const geometry::DepthCameraParams& camera, RevealPredictionParams params = {});
  ~RevealPredictor();
  RevealPredictor(RevealPredictor&&) noexcept;
  RevealPredictor& operator=(RevealPredictor&&) noexcept;

  /// What a capture from T_world_camera would observe. Thread-safe.
  RevealPrediction predict(const Pose& T_world_camera) const;
  /// How many of the map's occluded cells it would observe.
  int revealed(const Pose& T_world_camera) const;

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
