#pragma once
/// @file
/// The sensor profiles a cell names (`sensor.model`): each a camera's intrinsics, ranges and
/// noise (plain values; the cell file's own fields override them).

#include <string>
#include <vector>

#include "binpick/error.hpp"
#include "binpick/geometry/camera.hpp"

namespace binpick::geometry {

/// "kinect" (the defaults: 640 x 480 structured light), "industrial_structured_light" (about
/// 2 MP, sub-millimetre noise), "active_stereo" (848 x 480, noise growing with the square of
/// depth, holes on steep surfaces and where the second camera cannot see, flying pixels) and
/// "time_of_flight" (640 x 576, noise nearly flat with depth, no shadow, multipath near walls,
/// flying pixels).
inline const std::vector<std::string>& sensor_models() {
  static const std::vector<std::string> names{"kinect", "industrial_structured_light", "active_stereo", "time_of_flight"};
  return names;
}

/// @throws InputError naming `sensor.model` and the known names for an unknown one
inline DepthCameraParams sensor_profile(const std::string& model) {
  DepthCameraParams p;  // kinect: the defaults
  auto& n = p.noise;
  if (model == "kinect") return p;
  if (model == "industrial_structured_light") {
    // About 2 MP over the Kinect's field of view, sub-millimetre noise, a wider projector baseline.
    p.intrinsics = {1920, 1200, 1575.0, 1575.0, 959.5, 599.5};
    n.axial_a = 0.0002;
    n.axial_b = 0.0006;
    n.axial_z0 = 0.4;
    n.lateral_px = 0.3;
    n.disparity_step_px = 0;
    n.baseline = 0.15;
    n.max_incidence_deg = 80;
    return p;
  }
  if (model == "active_stereo") {
    // D435-like: 848 x 480, baseline 5 cm, subpixel disparity noise 0.08 px: sigma = z^2 0.08 / (f B).
    p.intrinsics = {848, 480, 430.0, 430.0, 423.5, 239.5};
    p.min_range = 0.2;
    n.axial_a = 0;
    n.axial_z0 = 0;
    n.axial_b = 0.08 / (430.0 * 0.05);
    n.lateral_px = 0.5;
    n.disparity_step_px = 0;
    n.baseline = 0.05;  // the second camera: no match where it cannot see the surface
    n.max_incidence_deg = 70;
    n.flying_pixel_share = 0.5;
    return p;
  }
  if (model == "time_of_flight") {
    // Azure-Kinect-like (NFOV): 640 x 576, noise nearly flat with depth, the emitter beside the lens.
    p.intrinsics = {640, 576, 504.0, 504.0, 319.5, 287.5};
    p.min_range = 0.25;
    n.axial_a = 0.0015;
    n.axial_b = 0.0005;
    n.axial_z0 = 0;
    n.lateral_px = 0.3;
    n.disparity_step_px = 0;
    n.baseline = 0;
    n.projector_shadow = false;
    n.max_incidence_deg = 85;
    n.flying_pixel_share = 0.5;
    n.multipath_bias = 0.006;
    n.multipath_range = 0.08;
    return p;
  }
  std::string known;
  for (const auto& m : sensor_models()) known += (known.empty() ? "" : ", ") + m;
  throw InputError("parameter", "sensor.model", "unknown sensor model '" + model + "' (known: " + known + ")");
}

}  // namespace binpick::geometry
