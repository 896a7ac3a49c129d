#include "binpick/perception/view_coverage.hpp"

#include <cmath>

#include <Eigen/Geometry>

namespace binpick::perception {

template ViewCoverage ViewCoverage::of_capture(const std::vector<Eigen::Vector3f>&, const Pose&, float);

namespace {

// Whether `test` (cell index, p's depth) holds for the cell of p (world) and its 4 neighbours,
// all measured.
template <class Test>
bool all_five(const ViewCoverage& c, const Eigen::Vector3f& p_world, Test test) {
  if (c.empty()) return false;
  const Eigen::Vector3f p = c.T_world_camera.inverse().cast<float>() * p_world;
  if (!ViewCoverage::in_view(p)) return false;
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

bool ViewCoverage::hidden(const Eigen::Vector3f& p_world, float tolerance) const {
  if (empty() || nearest.size() != measured.size()) return false;
  const Eigen::Vector3f p = T_world_camera.inverse().cast<float>() * p_world;
  if (!in_view(p)) return true;
  const Eigen::Vector2f t = (p.head<2>() / p.z() - origin) / cell;
  const int u = static_cast<int>(std::floor(t.x())), v = static_cast<int>(std::floor(t.y()));
  if (u < 0 || v < 0 || u >= width || v >= height) return true;
  const std::size_t k = static_cast<std::size_t>(v) * static_cast<std::size_t>(width) + static_cast<std::size_t>(u);
  return measured[k] == 0 || nearest[k] < p.z() - tolerance;
}

}  // namespace binpick::perception
