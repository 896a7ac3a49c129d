#pragma once
/// @file
/// The depth sensor's model: pinhole intrinsics, ranges and the noise and artefacts of its
/// kind (plain values: the cell file holds them, render::DepthCamera simulates them).

#include <Eigen/Core>

#include "binpick/params.hpp"
#include "binpick/types.hpp"

namespace binpick::geometry {

/// Pinhole intrinsics, camera optical frame: x right, y down, z forward.
struct Intrinsics {
  int width = 640;   ///< [px]
  int height = 480;  ///< [px]
  double fx = 525.0; ///< [px]
  double fy = 525.0; ///< [px]
  double cx = 319.5; ///< [px]
  double cy = 239.5; ///< [px]

  /// The image's size (1 to 8192 px), the focal lengths (> 0) and the principal point.
  static const ParamSchema<Intrinsics>& schema();

  /// Direction through pixel (u, v), with z = 1 (not normalized).
  Vec3 ray(double u, double v) const { return {(u - cx) / fx, (v - cy) / fy, 1.0}; }
  /// Pixel of a camera-frame point (z > 0).
  Eigen::Vector2d project(const Vec3& p_camera) const {
    return {fx * p_camera.x() / p_camera.z() + cx, fy * p_camera.y() / p_camera.z() + cy};
  }
};

/// The sensor's noise and artefacts; the defaults are a Kinect/Xtion-like structured-light
/// camera (Nguyen, Izadi, Lovell 2012). The axial model covers the other kinds too: an active
/// stereo camera's sigma = z^2 sigma_d / (f B) is a = z0 = 0, b = sigma_d / (f B).
struct NoiseParams {
  bool enabled = true;             ///< false: an ideal sensor (exact depth, no shadows)
  double axial_a = 0.0012;         ///< [m]     sigma_z(z) = a + b (z - z0)^2
  double axial_b = 0.0019;         ///< [1/m]
  double axial_z0 = 0.4;           ///< [m]
  double lateral_px = 0.5;         ///< [px] std. dev. of where on the surface a pixel samples
  double disparity_step_px = 0.125;///< [px] disparity quantization step; 0 disables
  double baseline = 0.075;         ///< [m] projector (or second camera) offset along camera +x
  bool projector_shadow = true;    ///< no return where the projector (second camera) cannot see the surface
  /// No return where the ray meets the surface more than this from its normal (stereo matching
  /// and projected patterns fail on steep surfaces); 90: never.
  double max_incidence_deg = 90.0;
  /// Flying pixels at depth edges (stereo, time of flight): a pixel with a 4-neighbour more than
  /// flying_edge nearer or farther takes, with this probability, a depth between the two.
  double flying_pixel_share = 0.0;
  double flying_edge = 0.01;       ///< [m]
  /// Time-of-flight multipath: light that reaches a point over other nearby surface returns
  /// late: the depth grows by multipath_bias x the share of multipath_rays, cast from the point
  /// over the hemisphere about its normal, that meet a surface within multipath_range.
  double multipath_bias = 0.0;     ///< [m] 0: none
  double multipath_range = 0.1;    ///< [m]
  int multipath_rays = 8;

  /// The cell file's `sensor.noise` fields.
  static const ParamSchema<NoiseParams>& schema();
};

/// Axial noise standard deviation [m] at depth z [m].
inline double axial_sigma(const NoiseParams& noise, double z) {
  return noise.axial_a + noise.axial_b * (z - noise.axial_z0) * (z - noise.axial_z0);
}

struct DepthCameraParams {
  Intrinsics intrinsics;
  double min_range = 0.3;  ///< [m] nearest valid depth (z)
  double max_range = 3.0;  ///< [m] farthest valid depth (z)
  NoiseParams noise;
  int num_threads = 2;     ///< 0: all hardware threads; output does not depend on it
};

}  // namespace binpick::geometry
