#pragma once
/// @file
/// A depth sensor simulated by ray casting (docs/architecture.md, "The simulated cell"): a
/// Kinect-like structured-light camera, and the artefacts of other kinds (sensor_profiles.hpp).

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "binpick/geometry/camera.hpp"
#include "binpick/render/ray_caster.hpp"

namespace binpick::render {

/// An organized capture: row-major, width * height pixels.
struct DepthFrame {
  int width = 0;
  int height = 0;
  std::vector<Eigen::Vector3f> points;  ///< camera frame [m]; NaN where there is no return
  std::vector<int> ids;                 ///< id of the mesh each pixel saw; kNoReturn where none

  std::size_t valid_count() const;
};

/// A rectangle of pixels [u0, u1) x [v0, v1).
struct PixelWindow {
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  int area() const { return std::max(0, u1 - u0) * std::max(0, v1 - v0); }
};

/// Renders depth frames of a RayCaster scene. Thread-safe; stateless between calls.
class DepthCamera {
 public:
  /// @throws InputError for non-positive sizes, focal lengths or ranges
  explicit DepthCamera(const geometry::DepthCameraParams& params);

  const geometry::DepthCameraParams& params() const { return params_; }

  /// One capture from T_world_camera; the noise is drawn from `seed` (same seed, same frame,
  /// for any num_threads).
  DepthFrame render(const RayCaster& scene, const Pose& T_world_camera, std::uint64_t seed) const;

  /// Noise-free ids over a window (no noise, no shadow, range still applies): the geometric
  /// visibility used for ground truth. Row-major over the window.
  std::vector<int> render_ids(const RayCaster& scene, const Pose& T_world_camera, const PixelWindow& window) const;

  /// Axial noise standard deviation [m] at depth z [m].
  double axial_sigma(double z) const;

 private:
  geometry::DepthCameraParams params_;
};

}  // namespace binpick::render
