#include "binpick/perception/unchanged_segments.hpp"

namespace binpick::perception {

template MergeResult merge_unchanged_segments(const std::vector<Eigen::Vector3f>&, const std::vector<int>&,
                                              const std::vector<Eigen::Vector3f>&, const MergeParams&,
                                              const std::optional<Eigen::Vector3f>&, const ViewCoverage*,
                                              const ViewCoverage*);

}  // namespace binpick::perception
