#include "binpick/perception/view_coverage.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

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
  const std::size_t cells = static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height);
  c.measured.assign(cells, 0);
  c.nearest.assign(cells, std::numeric_limits<float>::infinity());
  for (const auto& p : points_camera)
    if (in_view(p)) {
      const Eigen::Vector2f t = (p.head<2>() / p.z() - low) / cell;
      const int u = std::min(c.width - 1, static_cast<int>(t.x())), v = std::min(c.height - 1, static_cast<int>(t.y()));
      const std::size_t k = static_cast<std::size_t>(v) * static_cast<std::size_t>(c.width) + static_cast<std::size_t>(u);
      c.measured[k] = 1;
      c.nearest[k] = std::min(c.nearest[k], p.z());
    }
  return c;
}

namespace {

// Whether `test` (cell index, p's depth) holds for the cell of p (world) and its 4 neighbours,
// all measured.
template <class Test>
bool all_five(const ViewCoverage& c, const Eigen::Vector3f& p_world, Test test) {
  if (c.empty()) return false;
  const Eigen::Vector3f p = c.T_world_camera.inverse().cast<float>() * p_world;
  if (!in_view(p)) return false;
  const Eigen::Vector2f t = (p.head<2>() / p.z() - c.origin) / c.cell;
  const int u = static_cast<int>(std::floor(t.x())), v = static_cast<int>(std::floor(t.y()));
  const auto at = [&](int du, int dv) {
    const int x = u + du, y = v + dv;
    if (x < 0 || y < 0 || x >= c.width || y >= c.height) return false;
    const std::size_t k = static_cast<std::size_t>(y) * static_cast<std::size_t>(c.width) + static_cast<std::size_t>(x);
    return c.measured[k] != 0 && test(k, p.z());
  };
  return at(0, 0) && at(-1, 0) && at(1, 0) && at(0, -1) && at(0, 1);
}

}  // namespace

bool ViewCoverage::observed(const Eigen::Vector3f& p_world) const {
  return all_five(*this, p_world, [](std::size_t, float) { return true; });
}

bool ViewCoverage::seen_through(const Eigen::Vector3f& p_world, float tolerance) const {
  if (nearest.size() != measured.size()) return false;
  return all_five(*this, p_world, [&](std::size_t k, float depth) { return nearest[k] > depth + tolerance; });
}

}  // namespace binpick::perception
