#include "binpick/perception/segmentation_agreement.hpp"

#include <algorithm>
#include <unordered_map>

#include "binpick/error.hpp"

namespace binpick::perception {

int SegmentationAgreement::well_segmented() const {
  return static_cast<int>(std::count_if(objects.begin(), objects.end(), [](const auto& o) { return o.well_segmented(); }));
}

SegmentationAgreement compare_with_truth(const std::vector<int>& segment_of_point, const std::vector<int>& object_of_point,
                                         const std::vector<int>& object_ids, int segments) {
  if (segment_of_point.size() != object_of_point.size())
    throw InputError("parameter", "labels", "segment and ground-truth labels differ in size");
  const std::size_t n_objects = object_ids.size(), n_segments = static_cast<std::size_t>(std::max(segments, 0));
  std::unordered_map<int, std::size_t> index_of_id;
  for (std::size_t o = 0; o < n_objects; ++o) index_of_id[object_ids[o]] = o;
  // overlap[s][o]: points of object o in segment s; the last column counts the background.
  std::vector<std::vector<int>> overlap(n_segments, std::vector<int>(n_objects + 1));
  std::vector<int> object_points(n_objects), segment_points(n_segments);
  for (std::size_t i = 0; i < segment_of_point.size(); ++i) {
    const auto it = index_of_id.find(object_of_point[i]);
    const std::size_t o = it == index_of_id.end() ? n_objects : it->second;
    if (o < n_objects) ++object_points[o];
    const int s = segment_of_point[i];
    if (s < 0 || s >= segments) continue;
    ++overlap[static_cast<std::size_t>(s)][o];
    ++segment_points[static_cast<std::size_t>(s)];
  }
  SegmentationAgreement result;
  for (std::size_t s = 0; s < n_segments; ++s) {
    int most = 0;
    for (std::size_t o = 0; o < n_objects; ++o) most = std::max(most, overlap[s][o]);
    result.impure_segments += most < 0.8 * segment_points[s];
  }
  for (std::size_t o = 0; o < n_objects; ++o) {
    ObjectAgreement a;
    a.id = object_ids[o];
    a.points = object_points[o];
    for (std::size_t s = 0; s < n_segments; ++s)
      if (overlap[s][o] > 0 && (a.segment < 0 || overlap[s][o] > overlap[static_cast<std::size_t>(a.segment)][o]))
        a.segment = static_cast<int>(s);
    if (a.segment >= 0) {
      const int shared = overlap[static_cast<std::size_t>(a.segment)][o];
      a.share = object_points[o] > 0 ? static_cast<double>(shared) / object_points[o] : 0.0;
      a.purity = static_cast<double>(shared) / segment_points[static_cast<std::size_t>(a.segment)];
    }
    result.objects.push_back(a);
  }
  return result;
}

}  // namespace binpick::perception
