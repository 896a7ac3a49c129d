#pragma once
/// @file
/// PointToPointIcp::align for any point type (included by point_to_point_icp.hpp).

#include <Eigen/Geometry>

#include "binpick/perception/point_to_point_icp.hpp"

namespace binpick::perception {

template <class Points, EnableIfPoints<Points>>
IcpResult PointToPointIcp::align(const Points& source, const Eigen::Matrix4f& guess, const IcpParams& params) const {
  IcpResult result;
  Eigen::Matrix4d T = guess.cast<double>();
  const auto max_distance = static_cast<float>(params.max_distance);
  Eigen::Matrix3Xd from(3, source.size()), to(3, source.size());
  // Each point's correspondence of the previous iteration: the next search starts from it.
  std::vector<NearestNeighbors::Hit> previous(source.size(), {target_.size(), 0.0f, Eigen::Vector3f::Zero()});
  for (result.iterations = 0; result.iterations < params.max_iterations;) {
    ++result.iterations;
    // Correspondences: each source point, moved by T, to its nearest target point.
    Eigen::Index n = 0;
    for (std::size_t i = 0; i < source.size(); ++i) {
      const Eigen::Vector3d moved = T.topLeftCorner<3, 3>() * position_of(source[i]).template cast<double>() + T.topRightCorner<3, 1>();
      const NearestNeighbors::Hit hit = previous[i] = target_.nearest(moved.cast<float>(), previous[i], max_distance);
      if (hit.index == target_.size()) continue;
      from.col(n) = moved;
      to.col(n) = hit.point.cast<double>();
      ++n;
    }
    if (n < 3) break;
    // The rigid update minimizing the squared distances (Umeyama / Kabsch, no scaling).
    const Eigen::Matrix4d update = Eigen::umeyama(from.leftCols(n), to.leftCols(n), false);
    T = update * T;
    const double moved = update.topRightCorner<3, 1>().norm();
    const double turned = Eigen::AngleAxisd(Eigen::Matrix3d(update.topLeftCorner<3, 3>())).angle();
    if (moved < params.translation_epsilon && turned < params.rotation_epsilon) {
      result.converged = true;
      break;
    }
  }
  result.T_target_source = T.cast<float>();
  return result;
}

}  // namespace binpick::perception
