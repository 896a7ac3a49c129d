#include "binpick/perception/view_coverage.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "binpick/error.hpp"

namespace binpick::perception {
namespace {

constexpr float kMaxTangent = 4.0f;  // 76 degrees off axis: a point at the lens cannot stretch the grid

bool in_view(const Eigen::Vector3f& p) {
  return p.allFinite() && p.z() > 0 && std::abs(p.x()) <= kMaxTangent * p.z() && std::abs(p.y()) <= kMaxTangent * p.z();
}

}  // namespace

ViewCoverage ViewCoverage::of_capture(const std::vector<Eigen::Vector3f>& points_camera, const Pose& T_world_camera,
                                      float cell) {
  if (!(cell > 0)) throw InputError("parameter", "coverage.cell", "must be > 0");
  ViewCoverage c;
  c.T_world_camera = T_world_camera;
  c.cell = cell;
  Eigen::Vector2f low = Eigen::Vector2f::Constant(kMaxTangent), high = -low;
  for (const auto& p : points_camera)
    if (in_view(p)) {
      const Eigen::Vector2f t = p.head<2>() / p.z();
      low = low.cwiseMin(t);
      high = high.cwiseMax(t);
    }
  if (low.x() > high.x()) return c;  // nothing measured
  c.origin = low;
  c.width = static_cast<int>((high.x() - low.x()) / cell) + 1;
  c.height = static_cast<int>((high.y() - low.y()) / cell) + 1;
  c.measured.assign(static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height), 0);
  for (const auto& p : points_camera)
    if (in_view(p)) {
      const Eigen::Vector2f t = (p.head<2>() / p.z() - low) / cell;
      const int u = std::min(c.width - 1, static_cast<int>(t.x())), v = std::min(c.height - 1, static_cast<int>(t.y()));
      c.measured[static_cast<std::size_t>(v) * static_cast<std::size_t>(c.width) + static_cast<std::size_t>(u)] = 1;
    }
  return c;
}

bool ViewCoverage::observed(const Eigen::Vector3f& p_world) const {
  if (empty()) return false;
  const Eigen::Vector3f p = T_world_camera.inverse().cast<float>() * p_world;
  if (!in_view(p)) return false;
  const Eigen::Vector2f t = (p.head<2>() / p.z() - origin) / cell;
  const int u = static_cast<int>(std::floor(t.x())), v = static_cast<int>(std::floor(t.y()));
  const auto at = [&](int du, int dv) {
    const int x = u + du, y = v + dv;
    return x >= 0 && y >= 0 && x < width && y < height &&
           measured[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)] != 0;
  };
  return at(0, 0) && at(-1, 0) && at(1, 0) && at(0, -1) && at(0, 1);
}

}  // namespace binpick::perception
