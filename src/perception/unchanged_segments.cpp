#include "binpick/perception/unchanged_segments.hpp"

namespace binpick::perception {

template MergeResult merge_unchanged_segments(const std::vector<Eigen::Vector3f>&, const std::vector<int>&,
                                              const std::vector<Eigen::Vector3f>&, const MergeParams&,
                                              const std::optional<Eigen::Vector3f>&, const ViewCoverage*,
                                              const ViewCoverage*);

const ParamSchema<MergeParams>& MergeParams::schema() {
  static const auto schema = [] {
    ParamSchema<MergeParams> s;
    s.add("merge_min_distance", &MergeParams::min_distance, "[m] Algorithm 1's MinDistance: a point this near a previous one is near(t)")
        .above(0);
    s.add("merge_threshold", &MergeParams::threshold, "Algorithm 1's Threshold: a previous segment with far/near below it is unchanged")
        .above(0);
    return s;
  }();
  return schema;
}

}  // namespace binpick::perception
