#include "binpick/perception/point_to_point_icp.hpp"

#include <limits>

#include <Eigen/Geometry>
#include <flann/flann.hpp>

#include "binpick/error.hpp"

namespace binpick::perception {

struct PointToPointIcp::Impl {
  std::vector<float> data;  // target, 3 floats per point
  std::unique_ptr<flann::Index<flann::L2_Simple<float>>> index;

  float nearest(const Eigen::Vector3f& p, std::size_t* which) const {
    float query[3] = {p.x(), p.y(), p.z()};
    std::size_t found = 0;
    float distance = std::numeric_limits<float>::max();
    flann::Matrix<float> q(query, 1, 3);
    flann::Matrix<std::size_t> i(&found, 1, 1);
    flann::Matrix<float> d(&distance, 1, 1);
    index->knnSearch(q, i, d, 1, flann::SearchParams(-1));
    if (which) *which = found;
    return distance;
  }
};

PointToPointIcp::PointToPointIcp(const std::vector<Eigen::Vector3f>& target) : impl_(std::make_unique<Impl>()) {
  if (target.empty()) throw InputError("parameter", "target", "ICP needs a non-empty target");
  for (const auto& p : target) impl_->data.insert(impl_->data.end(), {p.x(), p.y(), p.z()});
  flann::Matrix<float> m(impl_->data.data(), target.size(), 3);
  impl_->index = std::make_unique<flann::Index<flann::L2_Simple<float>>>(m, flann::KDTreeSingleIndexParams(15));
  impl_->index->buildIndex();
}

PointToPointIcp::~PointToPointIcp() = default;
PointToPointIcp::PointToPointIcp(PointToPointIcp&&) noexcept = default;
PointToPointIcp& PointToPointIcp::operator=(PointToPointIcp&&) noexcept = default;

float PointToPointIcp::nearest_squared_distance(const Eigen::Vector3f& p) const { return impl_->nearest(p, nullptr); }

IcpResult PointToPointIcp::align(const std::vector<Eigen::Vector3f>& source, const Eigen::Matrix4f& guess,
                                 const IcpParams& params) const {
  IcpResult result;
  Eigen::Matrix4d T = guess.cast<double>();
  const float max2 = static_cast<float>(params.max_distance * params.max_distance);
  Eigen::Matrix3Xd from(3, source.size()), to(3, source.size());
  for (result.iterations = 0; result.iterations < params.max_iterations;) {
    ++result.iterations;
    // Correspondences: each source point, moved by T, to its nearest target point.
    int n = 0;
    for (const auto& p : source) {
      const Eigen::Vector3d moved = T.topLeftCorner<3, 3>() * p.cast<double>() + T.topRightCorner<3, 1>();
      std::size_t k = 0;
      if (impl_->nearest(moved.cast<float>(), &k) > max2) continue;
      from.col(n) = moved;
      to.col(n) = Eigen::Vector3d(impl_->data[3 * k], impl_->data[3 * k + 1], impl_->data[3 * k + 2]);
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
