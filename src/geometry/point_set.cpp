#include "binpick/geometry/point_set.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <tuple>

#include <Eigen/Eigenvalues>

namespace binpick::geometry {

PrincipalAxes principal_axes(const std::vector<Eigen::Vector3f>& points) {
  PrincipalAxes pca;
  if (points.empty()) return pca;
  for (const auto& p : points) pca.centroid += p.cast<double>();
  pca.centroid /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : points) scatter += (p.cast<double>() - pca.centroid) * (p.cast<double>() - pca.centroid).transpose();
  pca.axes = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors();
  return pca;
}

Eigen::Vector3d oriented_extents(const std::vector<Eigen::Vector3f>& points) {
  if (points.size() < 2) return Eigen::Vector3d::Zero();
  const PrincipalAxes pca = principal_axes(points);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e18), hi = -lo;
  for (const auto& p : points) {
    const Eigen::Vector3d q = pca.axes.transpose() * (p.cast<double>() - pca.centroid);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  Eigen::Vector3d extents = hi - lo;
  std::sort(extents.data(), extents.data() + 3, std::greater<>());
  return extents;
}

std::vector<Eigen::Vector3f> extreme_points(const std::vector<Eigen::Vector3f>& points) {
  // 128 directions spread over a half sphere (golden spiral), at most ~8 degrees from any
  // direction: the extremes of a point set along them are vertices of its convex hull, where
  // the diameter's end points lie.
  static const std::vector<Eigen::Vector3f> directions = [] {
    std::vector<Eigen::Vector3f> d;
    for (int i = 0; i < 128; ++i) {
      const double z = (i + 0.5) / 128.0, r = std::sqrt(1 - z * z), phi = i * M_PI * (3 - std::sqrt(5.0));
      d.emplace_back(static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z));
    }
    return d;
  }();
  if (points.size() <= 2 * directions.size()) return points;
  std::vector<std::size_t> chosen;
  for (const auto& u : directions) {
    std::size_t low = 0, high = 0;
    float t_low = u.dot(points[0]), t_high = t_low;
    for (std::size_t i = 1; i < points.size(); ++i) {
      const float t = u.dot(points[i]);
      if (t < t_low) std::tie(low, t_low) = std::make_pair(i, t);
      if (t > t_high) std::tie(high, t_high) = std::make_pair(i, t);
    }
    chosen.push_back(low);
    chosen.push_back(high);
  }
  std::sort(chosen.begin(), chosen.end());
  chosen.erase(std::unique(chosen.begin(), chosen.end()), chosen.end());
  std::vector<Eigen::Vector3f> extremes;
  for (std::size_t i : chosen) extremes.push_back(points[i]);
  return extremes;
}

double point_set_diameter(const std::vector<Eigen::Vector3f>& points) {
  const auto extremes = extreme_points(points);
  float best = 0.0f;
  for (std::size_t i = 0; i < extremes.size(); ++i)
    for (std::size_t j = i + 1; j < extremes.size(); ++j) best = std::max(best, (extremes[i] - extremes[j]).squaredNorm());
  return std::sqrt(static_cast<double>(best));
}

}  // namespace binpick::geometry
