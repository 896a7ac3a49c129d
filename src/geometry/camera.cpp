#include "binpick/geometry/camera.hpp"

namespace binpick::geometry {

const ParamSchema<Intrinsics>& Intrinsics::schema() {
  static const auto schema = [] {
    using P = Intrinsics;
    ParamSchema<P> s;
    s.add("width", &P::width, "[px] image width").within(1, 8192);
    s.add("height", &P::height, "[px] image height").within(1, 8192);
    s.add("fx", &P::fx, "[px] focal length along x").above(0);
    s.add("fy", &P::fy, "[px] focal length along y").above(0);
    s.add("cx", &P::cx, "[px] principal point, x");
    s.add("cy", &P::cy, "[px] principal point, y");
    return s;
  }();
  return schema;
}

const ParamSchema<NoiseParams>& NoiseParams::schema() {
  static const auto schema = [] {
    using P = NoiseParams;
    ParamSchema<P> s;
    s.add("enabled", &P::enabled, "false: an ideal sensor (exact depth, no shadows)");
    s.add("axial_a", &P::axial_a, "[m] axial noise sigma_z(z) = a + b (z - z0)^2").at_least(0);
    s.add("axial_b", &P::axial_b, "[1/m]").at_least(0);
    s.add("axial_z0", &P::axial_z0, "[m]");
    s.add("lateral_px", &P::lateral_px, "[px] std. dev. of where on the surface a pixel samples").at_least(0);
    s.add("disparity_step_px", &P::disparity_step_px, "[px] disparity quantization step; 0: none").at_least(0);
    s.add("baseline", &P::baseline, "[m] projector (or second camera) offset along the camera's +x").at_least(0);
    s.add("projector_shadow", &P::projector_shadow, "no return where the projector (second camera) cannot see the surface");
    s.add("max_incidence_deg", &P::max_incidence_deg, "[deg] no return where the ray meets the surface further than this from its normal")
        .above(0)
        .at_most(90);
    s.add("flying_pixel_share", &P::flying_pixel_share, "probability that a pixel at a depth edge takes a depth between the two sides")
        .within(0, 1);
    s.add("flying_edge", &P::flying_edge, "[m] the depth step that makes an edge").above(0);
    s.add("multipath_bias", &P::multipath_bias, "[m] time-of-flight multipath: depth added x the share of rays meeting a surface; 0: none")
        .at_least(0);
    s.add("multipath_range", &P::multipath_range, "[m] how far those rays look").above(0);
    s.add("multipath_rays", &P::multipath_rays, "rays cast over the hemisphere about the normal").within(1, 64);
    return s;
  }();
  return schema;
}

}  // namespace binpick::geometry
