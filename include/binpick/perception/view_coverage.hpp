#pragma once
/// @file
/// Which viewing directions a capture measured. Beyond the paper: Algorithm 1 counts a current
/// point as near or far only where the previous capture measured something along its ray. A
/// point where the previous capture had no depth (the ragged border of a real depth image,
/// shadows, dark or shiny surfaces) is new information, not a change: on the real grabber
/// frames in ../shared/data every far point of the one interior segment Algorithm 1 kept as
/// changed lay where the previous frame had no depth. The current capture's coverage tells the
/// opposite case: a previous point it sees through (it measured farther along the ray) is gone.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "binpick/types.hpp"

namespace binpick::perception {

struct ViewCoverage {
  Pose T_world_camera = Pose::Identity();  ///< the capture's sensor pose
  float cell = 0.003f;                     ///< cell size in the image-plane tangents x/z, y/z (~1.6 px at f = 525)
  Eigen::Vector2f origin = Eigen::Vector2f::Zero();  ///< tangents of cell (0, 0)'s corner
  int width = 0, height = 0;
  std::vector<std::uint8_t> measured;  ///< width x height, row-major: 1 where the capture has a point
  /// Per cell as `measured`: the nearest depth (camera z) [m] measured in it. Optional: a
  /// coverage read back from a step state has none (seen_through() is then false).
  std::vector<float> nearest;

  /// The coverage of a capture (camera frame, NaN allowed) taken from T_world_camera; directions
  /// more than 76 degrees off the optical axis are left out.
  /// @throws InputError for a cell size that is not positive
  static ViewCoverage of_capture(const std::vector<Eigen::Vector3f>& points_camera, const Pose& T_world_camera,
                                 float cell = 0.003f);

  bool empty() const { return measured.empty(); }
  /// True when the capture measured the direction of p (world) and the 4 directions next to it.
  bool observed(const Eigen::Vector3f& p_world) const;
  /// True when the capture measured the direction of p (world) and the 4 next to it, each more
  /// than `tolerance` [m] deeper than p: the ray passed where p was.
  bool seen_through(const Eigen::Vector3f& p_world, float tolerance) const;
};

}  // namespace binpick::perception
