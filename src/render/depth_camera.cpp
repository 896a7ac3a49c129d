#include "binpick/render/depth_camera.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "binpick/error.hpp"
#include "binpick/detail/parallel.hpp"
#include "internal/random.hpp"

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

double axial_sigma(const NoiseParams& n, double z) { return n.axial_a + n.axial_b * (z - n.axial_z0) * (z - n.axial_z0); }

double DepthCamera::axial_sigma(double z) const { return render::axial_sigma(params_.noise, z); }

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

  // One row per task, traced in packets: primary rays, then the projector's shadow rays.
  binpick::detail::parallel_for(k.height, params_.num_threads, [&](int v) {
    std::vector<internal::Rng> rngs;
    std::vector<RayCaster::Ray> rays;
    std::vector<Vec3> rays_camera;
    rngs.reserve(k.width);
    for (int u = 0; u < k.width; ++u) {
      internal::Rng rng(seed, static_cast<std::size_t>(v) * k.width + u);  // one stream per pixel
      // Lateral noise: the pixel samples the surface a little off its nominal ray.
      double su = u, sv = v;
      if (noisy && noise.lateral_px > 0) {
        su += noise.lateral_px * rng.gaussian();
        sv += noise.lateral_px * rng.gaussian();
      }
      rays_camera.push_back(k.ray(su, sv));
      rays.push_back({origin, (R * rays_camera.back()).normalized(), max_distance});
      rngs.push_back(rng);
    }
    const auto hits = scene.intersect(rays);
    std::vector<double> depth(k.width, -1.0);
    std::vector<RayCaster::Ray> shadow_rays;
    std::vector<int> shadow_pixels;
    for (int u = 0; u < k.width; ++u) {
      if (!hits[u]) continue;
      const double z = hits[u]->distance / rays_camera[u].norm();  // depth along the optical axis
      if (z < params_.min_range || z > params_.max_range) continue;
      depth[u] = z;
      if (noisy && noise.projector_shadow && noise.baseline > 0) {
        const Vec3 to_point = origin + hits[u]->distance * rays[u].direction - projector;
        const double d = to_point.norm();
        shadow_rays.push_back({projector, to_point / d, d - 1e-4 - 1e-4 * d});
        shadow_pixels.push_back(u);
      }
    }
    const auto shadowed = scene.occluded(shadow_rays);
    for (std::size_t s = 0; s < shadowed.size(); ++s)
      if (shadowed[s]) depth[shadow_pixels[s]] = -1.0;
    for (int u = 0; u < k.width; ++u) {
      double z = depth[u];
      if (z < 0) continue;
      if (noisy) {
        z += axial_sigma(z) * rngs[u].gaussian();
        if (noise.disparity_step_px > 0 && noise.baseline > 0) {
          const double fb = k.fx * noise.baseline;
          const double disparity = std::round(fb / z / noise.disparity_step_px) * noise.disparity_step_px;
          if (disparity <= 0) continue;
          z = fb / disparity;
        }
        if (z < params_.min_range || z > params_.max_range) continue;
      }
      const std::size_t index = static_cast<std::size_t>(v) * k.width + u;
      frame.points[index] = (z * k.ray(u, v)).cast<float>();
      frame.ids[index] = hits[u]->id;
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
  binpick::detail::parallel_for(h, params_.num_threads, [&](int row) {
    std::vector<RayCaster::Ray> rays;
    std::vector<double> ray_norms;
    for (int col = 0; col < w; ++col) {
      const Vec3 ray_camera = k.ray(window.u0 + col, window.v0 + row);
      rays.push_back({origin, (R * ray_camera).normalized(), params_.max_range * 4.0});
      ray_norms.push_back(ray_camera.norm());
    }
    const auto hits = scene.intersect(rays);
    for (int col = 0; col < w; ++col) {
      if (!hits[col]) continue;
      const double z = hits[col]->distance / ray_norms[col];
      if (z >= params_.min_range && z <= params_.max_range) ids[static_cast<std::size_t>(row) * w + col] = hits[col]->id;
    }
  });
  return ids;
}

}  // namespace binpick::render
