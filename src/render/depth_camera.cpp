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

// Multipath (time of flight): each measured depth of a row grows with the nearby surface.
void add_multipath(const geometry::NoiseParams& noise, const RayCaster& scene, const std::vector<RayCaster::Ray>& rays,
                                const std::vector<std::optional<RayCaster::Hit>>& hits, std::vector<internal::Rng>& rngs,
                                std::vector<double>& depth) {
  const int n = noise.multipath_rays;
  std::vector<RayCaster::Ray> bounce;
  std::vector<int> pixel_of;
  for (std::size_t u = 0; u < depth.size(); ++u) {
    if (depth[u] < 0) continue;
    const Vec3 p = rays[u].origin + hits[u]->distance * rays[u].direction;
    const Vec3 normal = hits[u]->normal.dot(rays[u].direction) < 0 ? hits[u]->normal : Vec3(-hits[u]->normal);
    const Vec3 a = normal.unitOrthogonal(), b = normal.cross(a);
    const double turn = 2 * M_PI * rngs[u].uniform();
    // Directions 45 degrees off the normal, evenly around it from a random start.
    for (int i = 0; i < n; ++i) {
      const double phi = turn + 2 * M_PI * i / n;
      const Vec3 d = (normal + std::cos(phi) * a + std::sin(phi) * b).normalized();
      bounce.push_back({p + 1e-4 * normal, d, noise.multipath_range});
      pixel_of.push_back(static_cast<int>(u));
    }
  }
  const auto blocked = scene.occluded(bounce);
  std::vector<int> count(depth.size(), 0);
  for (std::size_t i = 0; i < blocked.size(); ++i) count[static_cast<std::size_t>(pixel_of[i])] += blocked[i];
  for (std::size_t u = 0; u < depth.size(); ++u)
    if (depth[u] > 0) depth[u] += noise.multipath_bias * count[u] / n;
}

// Flying pixels at the depth edges of a frame's depths (-1: none).
std::vector<double> with_flying_pixels(const geometry::DepthCameraParams& params, const std::vector<double>& depth, std::uint64_t seed) {
  const auto& k = params.intrinsics;
  const auto& noise = params.noise;
  std::vector<double> out = depth;
  binpick::detail::parallel_for(k.height, params.num_threads, [&](int v) {
    for (int u = 0; u < k.width; ++u) {
      const std::size_t index = static_cast<std::size_t>(v) * k.width + u;
      const double z = depth[index];
      if (z <= 0) continue;
      // The 4-neighbour across the largest depth step.
      double other = z;
      for (const auto& [du, dv] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
        const int uu = u + du, vv = v + dv;
        if (uu < 0 || vv < 0 || uu >= k.width || vv >= k.height) continue;
        const double zn = depth[static_cast<std::size_t>(vv) * k.width + uu];
        if (zn > 0 && std::abs(zn - z) > std::abs(other - z)) other = zn;
      }
      if (std::abs(other - z) <= noise.flying_edge) continue;
      internal::Rng rng(seed ^ 0xF1F1F1F1F1F1F1F1ull, index);  // its own stream: the other noise stays as it was
      if (rng.uniform() >= noise.flying_pixel_share) continue;
      out[index] = z + rng.uniform(0.2, 0.8) * (other - z);
    }
  });
  return out;
}

}  // namespace

std::size_t DepthFrame::valid_count() const {
  std::size_t n = 0;
  for (int id : ids) n += id != kNoReturn;
  return n;
}

DepthCamera::DepthCamera(const geometry::DepthCameraParams& params) : params_(params) {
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
  require(n.max_incidence_deg > 0 && n.max_incidence_deg <= 90, "noise", "max_incidence_deg must be in (0, 90]");
  require(n.flying_pixel_share >= 0 && n.flying_pixel_share <= 1 && n.flying_edge > 0, "noise",
          "flying_pixel_share must be in [0, 1], flying_edge > 0");
  require(n.multipath_bias >= 0 && n.multipath_range > 0 && n.multipath_rays >= 1 && n.multipath_rays <= 64, "noise",
          "multipath_bias must be >= 0, multipath_range > 0, multipath_rays in [1, 64]");
}


double DepthCamera::axial_sigma(double z) const { return geometry::axial_sigma(params_.noise, z); }

DepthFrame DepthCamera::render(const RayCaster& scene, const Pose& T_world_camera, std::uint64_t seed) const {
  const auto& k = params_.intrinsics;
  const auto& noise = params_.noise;
  const bool noisy = noise.enabled;
  DepthFrame frame;
  frame.width = k.width;
  frame.height = k.height;
  frame.points.assign(static_cast<std::size_t>(k.width) * k.height, Eigen::Vector3f::Constant(kNaN));
  frame.ids.assign(frame.points.size(), kNoReturn);
  std::vector<double> depth_of(frame.points.size(), -1.0);  // measured depth per pixel; -1: none
  const Mat3 R = T_world_camera.linear();
  const Vec3 origin = T_world_camera.translation();
  const Vec3 projector = T_world_camera * Vec3(noise.baseline, 0, 0);
  const double max_distance = params_.max_range * 4.0;  // z <= max_range is checked per pixel
  const double min_cos_incidence = std::cos(noise.max_incidence_deg * M_PI / 180.0);

  // One row per task, traced in packets: primary rays, then the projector's shadow rays (and
  // the multipath rays).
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
      if (noisy && std::abs(hits[u]->normal.dot(rays[u].direction)) < min_cos_incidence) continue;  // too steep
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
    if (noisy && noise.multipath_bias > 0) add_multipath(noise, scene, rays, hits, rngs, depth);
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
      depth_of[index] = z;
      frame.ids[index] = hits[u]->id;
    }
  });
  if (noisy && noise.flying_pixel_share > 0) depth_of = with_flying_pixels(params_, depth_of, seed);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const std::size_t index = static_cast<std::size_t>(v) * k.width + u;
      if (depth_of[index] > 0) frame.points[index] = (depth_of[index] * k.ray(u, v)).cast<float>();
    }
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
