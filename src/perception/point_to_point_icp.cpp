#include "binpick/perception/point_to_point_icp.hpp"

namespace binpick::perception {

template PointToPointIcp::PointToPointIcp(const std::vector<Eigen::Vector3f>&);
template IcpResult PointToPointIcp::align(const std::vector<Eigen::Vector3f>&, const Eigen::Matrix4f&, const IcpParams&) const;

}  // namespace binpick::perception
