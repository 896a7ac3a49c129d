#pragma once
/// @file
/// Which viewing directions a capture measured. Beyond the paper: Algorithm 1 counts a current
/// point as near or far only where the previous capture measured something along its ray. A
/// point where the previous capture had no depth (the ragged border of a real depth image,
/// shadows, dark or shiny surfaces) is new information, not a change: on the real grabber
/// frames in ../shared/data every far point of the one interior segment Algorithm 1 kept as
/// changed lay where the previous frame had no depth. The current capture's coverage tells the
/// opposite case: a previous point it sees through (it measured farther along the ray) is gone.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "binpick/error.hpp"
#include "binpick/point_access.hpp"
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
  /// `points_camera`: any container of points PointAccess reads (binpick/point_access.hpp).
  template <class Points = std::vector<Eigen::Vector3f>, EnableIfPoints<Points> = 0>
  static ViewCoverage of_capture(const Points& points_camera, const Pose& T_world_camera, float cell = 0.003f);

  bool empty() const { return measured.empty(); }
  /// True when the capture measured the direction of p (world) and the 4 directions next to it.
  bool observed(const Eigen::Vector3f& p_world) const;
  /// True when the capture measured the direction of p (world) and the 4 next to it, each more
  /// than `tolerance` [m] deeper than p: the ray passed where p was.
  bool seen_through(const Eigen::Vector3f& p_world, float tolerance) const;
  /// True when the capture could not have seen p (world): its direction is out of the view or
  /// was not measured, or something more than `tolerance` [m] nearer stands in front of it.
  /// False without nearest depths.
  bool hidden(const Eigen::Vector3f& p_world, float tolerance) const;

  /// Directions more than 76 degrees off the optical axis are left out: a point at the lens
  /// cannot stretch the grid.
  static constexpr float kMaxTangent = 4.0f;
  static bool in_view(const Eigen::Vector3f& p_camera) {
    return p_camera.allFinite() && p_camera.z() > 0 && std::abs(p_camera.x()) <= kMaxTangent * p_camera.z() &&
           std::abs(p_camera.y()) <= kMaxTangent * p_camera.z();
  }
};

template <class Points, EnableIfPoints<Points>>
ViewCoverage ViewCoverage::of_capture(const Points& points_camera, const Pose& T_world_camera, float cell) {
  if (!(cell > 0)) throw InputError("parameter", "coverage.cell", "must be > 0");
  ViewCoverage c;
  c.T_world_camera = T_world_camera;
  c.cell = cell;
  Eigen::Vector2f low = Eigen::Vector2f::Constant(kMaxTangent), high = -low;
  for (const auto& q : points_camera) {
    const Eigen::Vector3f p = position_of(q);
    if (!in_view(p)) continue;
    const Eigen::Vector2f t = p.head<2>() / p.z();
    low = low.cwiseMin(t);
    high = high.cwiseMax(t);
  }
  if (low.x() > high.x()) return c;  // nothing measured
  c.origin = low;
  c.width = static_cast<int>((high.x() - low.x()) / cell) + 1;
  c.height = static_cast<int>((high.y() - low.y()) / cell) + 1;
  const std::size_t cells = static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height);
  c.measured.assign(cells, 0);
  c.nearest.assign(cells, std::numeric_limits<float>::infinity());
  for (const auto& q : points_camera) {
    const Eigen::Vector3f p = position_of(q);
    if (!in_view(p)) continue;
    const Eigen::Vector2f t = (p.head<2>() / p.z() - low) / cell;
    const int u = std::min(c.width - 1, static_cast<int>(t.x())), v = std::min(c.height - 1, static_cast<int>(t.y()));
    const std::size_t k = static_cast<std::size_t>(v) * static_cast<std::size_t>(c.width) + static_cast<std::size_t>(u);
    c.measured[k] = 1;
    c.nearest[k] = std::min(c.nearest[k], p.z());
  }
  return c;
}

extern template ViewCoverage ViewCoverage::of_capture(const std::vector<Eigen::Vector3f>&, const Pose&, float);

}  // namespace binpick::perception
