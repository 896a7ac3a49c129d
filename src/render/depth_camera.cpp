#include "binpick/render/depth_camera.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "binpick/error.hpp"
#include "../parallel.hpp"
#include "../random.hpp"

namespace binpick::render {
namespace {

void require(bool ok, const char* field, const std::string& what) {
  if (!ok) throw InputError("parameter", field, what);
}

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

std::size_t DepthFrame::valid_count() const {
  std::size_t n = 0;
  for (int id : ids) n += id != kNoReturn;
  return n;
}

DepthCamera::DepthCamera(const DepthCameraParams& params) : params_(params) {
  const auto& k = params.intrinsics;
  require(k.width > 0 && k.height > 0, "intrinsics", "width and height must be > 0");
  require(k.fx > 0 && k.fy > 0 && std::isfinite(k.fx) && std::isfinite(k.fy), "intrinsics", "fx, fy must be > 0");
  require(std::isfinite(k.cx) && std::isfinite(k.cy), "intrinsics", "cx, cy must be finite");
  require(params.min_range > 0 && params.max_range > params.min_range && std::isfinite(params.max_range), "range",
          "need 0 < min_range < max_range");
  const auto& n = params.noise;
  require(n.axial_a >= 0 && n.axial_b >= 0 && std::isfinite(n.axial_z0), "noise", "axial terms must be >= 0");
  require(n.lateral_px >= 0 && n.disparity_step_px >= 0 && n.baseline >= 0, "noise",
          "lateral_px, disparity_step_px, baseline must be >= 0");
}

double DepthCamera::axial_sigma(double z) const {
  const auto& n = params_.noise;
  return n.axial_a + n.axial_b * (z - n.axial_z0) * (z - n.axial_z0);
}

DepthFrame DepthCamera::render(const RayCaster& scene, const Pose& T_world_camera, std::uint64_t seed) const {
  const auto& k = params_.intrinsics;
  const auto& noise = params_.noise;
  const bool noisy = noise.enabled;
  DepthFrame frame;
  frame.width = k.width;
  frame.height = k.height;
  frame.points.assign(static_cast<std::size_t>(k.width) * k.height, Eigen::Vector3f::Constant(kNaN));
  frame.ids.assign(frame.points.size(), kNoReturn);
  const Mat3 R = T_world_camera.linear();
  const Vec3 origin = T_world_camera.translation();
  const Vec3 projector = T_world_camera * Vec3(noise.baseline, 0, 0);
  const double max_distance = params_.max_range * 4.0;  // z <= max_range is checked per pixel

  detail::parallel_for(k.height, params_.num_threads, [&](int v) {
    for (int u = 0; u < k.width; ++u) {
      const std::size_t index = static_cast<std::size_t>(v) * k.width + u;
      detail::Rng rng(seed, index);  // one stream per pixel: independent of the thread count
      // Lateral noise: the pixel samples the surface a little off its nominal ray.
      double su = u, sv = v;
      if (noisy && noise.lateral_px > 0) {
        su += noise.lateral_px * rng.gaussian();
        sv += noise.lateral_px * rng.gaussian();
      }
      const Vec3 ray_camera = k.ray(su, sv);
      const Vec3 direction = (R * ray_camera).normalized();
      const auto hit = scene.intersect(origin, direction, max_distance);
      if (!hit) continue;
      double z = hit->distance / ray_camera.norm();  // depth along the optical axis
      if (z < params_.min_range || z > params_.max_range) continue;
      if (noisy && noise.projector_shadow && noise.baseline > 0) {
        const Vec3 p = origin + hit->distance * direction;
        const Vec3 to_point = p - projector;
        const double d = to_point.norm();
        if (scene.occluded(projector, to_point / d, d - 1e-4 - 1e-4 * d)) continue;
      }
      if (noisy) {
        z += axial_sigma(z) * rng.gaussian();
        if (noise.disparity_step_px > 0 && noise.baseline > 0) {
          const double fb = k.fx * noise.baseline;
          const double disparity = std::round(fb / z / noise.disparity_step_px) * noise.disparity_step_px;
          if (disparity <= 0) continue;
          z = fb / disparity;
        }
        if (z < params_.min_range || z > params_.max_range) continue;
      }
      frame.points[index] = (z * k.ray(u, v)).cast<float>();
      frame.ids[index] = hit->id;
    }
  });
  return frame;
}

std::vector<int> DepthCamera::render_ids(const RayCaster& scene, const Pose& T_world_camera,
                                         const PixelWindow& window) const {
  const auto& k = params_.intrinsics;
  const int w = std::max(0, window.u1 - window.u0), h = std::max(0, window.v1 - window.v0);
  std::vector<int> ids(static_cast<std::size_t>(w) * h, kNoReturn);
  const Mat3 R = T_world_camera.linear();
  const Vec3 origin = T_world_camera.translation();
  detail::parallel_for(h, params_.num_threads, [&](int row) {
    for (int col = 0; col < w; ++col) {
      const Vec3 ray_camera = k.ray(window.u0 + col, window.v0 + row);
      const auto hit = scene.intersect(origin, (R * ray_camera).normalized(), params_.max_range * 4.0);
      if (!hit) continue;
      const double z = hit->distance / ray_camera.norm();
      if (z >= params_.min_range && z <= params_.max_range) ids[static_cast<std::size_t>(row) * w + col] = hit->id;
    }
  });
  return ids;
}

}  // namespace binpick::render
