#include "binpick/perception/segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "binpick/error.hpp"
#include "binpick/geometry/point_set.hpp"
#include "binpick/perception/nearest_neighbors.hpp"
#include "segmentation_steps.hpp"

namespace binpick::perception {

const std::vector<std::pair<std::string, SegmenterType>>& segmenter_names() {
  static const std::vector<std::pair<std::string, SegmenterType>> names{
      {"euclidean", SegmenterType::Euclidean}, {"region_growing", SegmenterType::RegionGrowing}, {"lccp", SegmenterType::Lccp}};
  return names;
}

SegmenterType segmenter_from_string(const std::string& name) {
  for (const auto& [text, type] : segmenter_names())
    if (text == name) return type;
  throw InputError("parameter", "segmenter", SegmentationParams::schema().fields().front().info.problem(name));
}

std::string to_string(SegmenterType type) {
  for (const auto& [text, t] : segmenter_names())
    if (t == type) return text;
  return "euclidean";
}

const ParamSchema<SegmentationParams>& SegmentationParams::schema() {
  static const auto schema = [] {
    using P = SegmentationParams;
    ParamSchema<P> s;
    s.add("segmenter", &P::type, segmenter_names(),
          "euclidean: the paper's clustering; region_growing, lccp: the same, then clusters that do not fit one object split "
          "where objects meet (a crease; concave edges)")
        .in_a_cell(std::string("region_growing"));
    s.add("voxel_size", &P::voxel_size, "[m] downsampling before clustering")
        .above(0)
        .derived_from("the object's size and the sensor's pixel at the bin bottom (2 mm for parts of 6 cm and more)");
    s.add("cluster_tolerance", &P::cluster_tolerance, "[m] Euclidean clustering distance")
        .above(0)
        .derived_from("the voxel size (3 voxels)");
    s.add("keep_flat_parts", &P::keep_flat_parts,
          "points within the bottom's noise band stay object points where their neighbourhood stands above it (washers, thin webs)")
        .in_a_cell(true);
    return s;
  }();
  return schema;
}

SegmentationParams scaled_to_object(SegmentationParams p, double diameter, const Eigen::Vector3d& extents,
                                    double pixel_footprint, double sensor_sigma) {
  const SegmentationParams d;
  p.object_diameter = diameter;
  const double s = diameter / 0.06;
  if (s < 1.0) {
    p.voxel_size = std::max(d.voxel_size * s, pixel_footprint);
    p.cluster_tolerance = d.cluster_tolerance * p.voxel_size / d.voxel_size;
    p.normal_radius = std::max(d.normal_radius * s, 3 * p.voxel_size);
    p.seed_resolution = std::max(d.seed_resolution * s, 3 * p.voxel_size);
    p.merge_distance = d.merge_distance * s;
  }
  // A tenth of the largest face's voxels: a part seen edge-on or half hidden still counts.
  const double face = extents[0] * extents[1] / (p.voxel_size * p.voxel_size);
  p.min_points = std::clamp(static_cast<int>(std::lround(0.1 * face)), 10, d.min_points);
  if (sensor_sigma > 0) p.plane_distance = 3 * sensor_sigma;
  // Flat parts lying side by side may hold more of the visible bottom than the bottom itself:
  // their tops, one thickness up, are then the fit's best plane.
  p.max_bottom_offset = std::min(d.max_bottom_offset, 0.5 * extents[2]);
  p.keep_flat_parts = true;
  return p;
}

std::vector<Segment> cluster_object_points(const std::vector<Eigen::Vector3f>& points_world, const SegmentationParams& p,
                                           int* rejected_by_size, std::vector<int>* labels) {
  detail::check_segmentation_params(p);
  std::vector<Segment> segments;
  if (rejected_by_size) *rejected_by_size = 0;
  if (labels) labels->assign(points_world.size(), -1);
  if (points_world.size() < static_cast<std::size_t>(p.min_points)) return segments;
  auto objects = std::make_shared<Cloud>();
  for (const auto& q : points_world) objects->push_back(pcl::PointXYZ(q.x(), q.y(), q.z()));

  // 4. Clusters; with region growing or LCCP, clusters that do not fit one object are split.
  const bool size_known = p.object_diameter > 0;
  std::vector<std::vector<Eigen::Vector3f>> pieces;
  std::vector<std::vector<int>> piece_indices;
  for (const auto& cluster : detail::euclidean_clusters(objects, p)) {
    std::vector<std::vector<int>> parts{cluster.indices};
    if (p.type != SegmenterType::Euclidean) {
      std::vector<Eigen::Vector3f> points;
      for (int i : cluster.indices) points.push_back(points_world[static_cast<std::size_t>(i)]);
      if (!size_known || !detail::fits_object(points, p)) {
        parts = p.type == SegmenterType::Lccp ? detail::lccp_split(*objects, cluster.indices, p)
                                              : detail::region_growing_split(*objects, cluster.indices, p);
        if (p.type == SegmenterType::RegionGrowing && size_known) parts = detail::lccp_oversized(*objects, std::move(parts), p);
      }
    }
    for (const auto& part : parts) {
      pieces.emplace_back();
      for (int i : part) pieces.back().push_back(points_world[static_cast<std::size_t>(i)]);
      piece_indices.push_back(part);
    }
  }
  // 5. Fragments of one object merged, 6. the size filter.
  if (p.merge_fragments && size_known) detail::merge_fragments(pieces, piece_indices, p);
  if (p.split_oversized && size_known && p.type != SegmenterType::Euclidean) {
    std::vector<std::vector<Eigen::Vector3f>> split;
    std::vector<std::vector<int>> split_indices;
    for (std::size_t k = 0; k < pieces.size(); ++k) {
      for (auto& part : detail::fits_object(pieces[k], p) ? std::vector<std::vector<int>>{piece_indices[k]}
                                                          : detail::split_oversized(points_world, piece_indices[k], p)) {
        split.emplace_back();
        for (int i : part) split.back().push_back(points_world[static_cast<std::size_t>(i)]);
        split_indices.push_back(std::move(part));
      }
    }
    pieces = std::move(split);
    piece_indices = std::move(split_indices);
  }
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    Segment s;
    s.points = std::move(pieces[k]);
    s.extents = geometry::oriented_extents(s.points);
    s.diameter = geometry::point_set_diameter(s.points);
    if (size_known && (s.diameter < p.min_size_ratio * p.object_diameter ||
                       s.diameter > detail::largest_fitting_diameter(p))) {
      if (rejected_by_size) ++*rejected_by_size;
      continue;
    }
    s.id = static_cast<int>(segments.size());
    if (labels)
      for (int i : piece_indices[k]) (*labels)[static_cast<std::size_t>(i)] = s.id;
    segments.push_back(std::move(s));
  }
  return segments;
}

std::vector<int> label_points(const std::vector<Eigen::Vector3f>& points_world, const std::vector<Segment>& segments,
                              double radius) {
  std::vector<int> labels(points_world.size(), -1);
  std::vector<Eigen::Vector3f> kept;
  std::vector<int> ids;
  for (const auto& s : segments)
    for (const auto& q : s.points) {
      kept.push_back(q);
      ids.push_back(s.id);
    }
  if (kept.empty()) return labels;
  const NearestNeighbors tree(kept);
  const auto radius2 = static_cast<float>(radius * radius);
  for (std::size_t i = 0; i < points_world.size(); ++i) {
    if (!points_world[i].allFinite()) continue;
    const auto hit = tree.nearest(points_world[i], static_cast<float>(radius));
    if (hit.squared_distance <= radius2) labels[i] = ids[hit.index];
  }
  return labels;
}

SegmentationResult segment_cloud(const std::vector<Eigen::Vector3f>& points_world, const geometry::Bin& bin,
                                 const SegmentationParams& p) {
  std::vector<Eigen::Vector3f> in_bin;
  Eigen::Vector4d bottom;
  const ObjectPoints objects = detail::extract_in_bin(points_world, bin, p, in_bin, bottom);
  SegmentationResult result;
  result.points_in_bin = objects.points_in_bin;
  result.bottom_points = objects.bottom_points;
  result.floor_world = objects.floor_world;
  SegmentationParams in_bin_params = p;
  in_bin_params.up_world = bin.T_world_bin.linear().col(2);
  result.segments = cluster_object_points(objects.points, in_bin_params, &result.rejected_by_size);

  // Labels of the input points above the bottom: the segment of the nearest kept point.
  const Eigen::Isometry3f T_world_bin = bin.T_world_bin.cast<float>();
  std::vector<Eigen::Vector3f> above(in_bin.size(), Eigen::Vector3f::Constant(NAN));
  const double below = p.keep_flat_parts ? 0.0 : p.plane_distance;
  for (std::size_t i = 0; i < in_bin.size(); ++i)
    if (in_bin[i].allFinite() && bottom.head<3>().dot(in_bin[i].cast<double>()) + bottom.w() > below)
      above[i] = T_world_bin * in_bin[i];
  result.labels = label_points(above, result.segments, 1.5 * p.voxel_size);
  return result;
}

}  // namespace binpick::perception
