#pragma once
/// @file
/// Point-to-point ICP (Besl & McKay 1992) of a small source cloud onto a fixed target whose
/// kd-tree (NearestNeighbors) is built once. binpick uses it for the estimator's many hypotheses because
/// PCL's IterativeClosestPoint costs about 6x its own nearest-neighbour queries here
/// (per-query OpenMP regions in Debian's build, allocations per run); it is tested against
/// PCL's ICP, which remains the reference (tests/test_estimator.cpp, bench_recognition).

#include <limits>
#include <vector>

#include <Eigen/Core>

#include "binpick/perception/nearest_neighbors.hpp"

namespace binpick::perception {

struct IcpParams {
  int max_iterations = 25;
  double max_distance = 0.015;        ///< [m] correspondences farther apart are ignored
  double translation_epsilon = 1e-6;  ///< [m] converged when an update moves less ...
  double rotation_epsilon = 1e-6;     ///< [rad] ... and turns less than this
};

struct IcpResult {
  Eigen::Matrix4f T_target_source = Eigen::Matrix4f::Identity();
  int iterations = 0;
  bool converged = false;
};

/// Thread-safe after construction. Source and target may be any containers of points
/// PointAccess reads (binpick/point_access.hpp).
class PointToPointIcp {
 public:
  template <class Points = std::vector<Eigen::Vector3f>, EnableIfPoints<Points> = 0>
  explicit PointToPointIcp(const Points& target) : target_(target) {}

  /// Aligns `source` onto the target starting from `T_target_source_guess`.
  template <class Points = std::vector<Eigen::Vector3f>, EnableIfPoints<Points> = 0>
  IcpResult align(const Points& source, const Eigen::Matrix4f& T_target_source_guess, const IcpParams& params) const;

  /// Squared distance from p to the nearest target point within max_distance [m] (infinite
  /// when there is none).
  float nearest_squared_distance(const Eigen::Vector3f& p, float max_distance = std::numeric_limits<float>::infinity()) const {
    return target_.nearest(p, max_distance).squared_distance;
  }
  /// Whether a target point lies within `distance` [m] of p.
  bool any_within(const Eigen::Vector3f& p, float distance) const { return target_.any_within(p, distance); }

 private:
  NearestNeighbors target_;
};

extern template PointToPointIcp::PointToPointIcp(const std::vector<Eigen::Vector3f>&);
extern template IcpResult PointToPointIcp::align(const std::vector<Eigen::Vector3f>&, const Eigen::Matrix4f&,
                                                 const IcpParams&) const;

}  // namespace binpick::perception

#include "binpick/perception/point_to_point_icp-inl.hpp"
