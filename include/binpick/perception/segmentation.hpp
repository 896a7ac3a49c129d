#pragma once
/// @file
/// Segmentation of one captured cloud in the world frame (paper Sec. 4.1): crop to the bin's
/// inner volume, voxel downsampling, removal of the bin bottom (RANSAC plane) and walls,
/// Euclidean clustering (PCL, as in the paper), optionally a split of the clusters too large for
/// one object (touching objects: PCL region growing on normals, or LCCP on supervoxels),
/// merging of fragments of one object, and a size filter against the object.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/params.hpp"

namespace binpick::perception {

/// Euclidean: the paper's clustering. RegionGrowing and Lccp: the same, then every cluster that
/// does not fit one object (every cluster when the object's size is unknown) is split where
/// touching objects meet: by PCL region growing on normals (a crease), or by PCL's LCCP
/// (Stein et al., CVPR 2014: supervoxels joined across convex edges, cut at concave ones).
/// Region growing's regions that still do not fit one object (coplanar parts side by side)
/// are split by LCCP too.
enum class SegmenterType { Euclidean, RegionGrowing, Lccp };

/// The segmenters' names: "euclidean", "region_growing", "lccp".
const std::vector<std::pair<std::string, SegmenterType>>& segmenter_names();
/// @throws InputError naming `segmenter` and the known names for an unknown one
SegmenterType segmenter_from_string(const std::string& name);
std::string to_string(SegmenterType type);

struct SegmentationParams {
  SegmenterType type = SegmenterType::Euclidean;
  double voxel_size = 0.002;            ///< [m] downsampling before clustering
  double wall_margin = 0.006;           ///< [m] points closer than this to an inner wall are wall points
  double above_rim = 0.05;              ///< [m] points up to this far above the rim still count
  double plane_distance = 0.004;        ///< [m] RANSAC inlier distance of the bin bottom plane
  /// Flat parts (a washer, a sheet-metal web thinner than the noise band): a point within
  /// plane_distance of the bottom is still an object point when the mean height of the band's
  /// points around it (3 x 3 voxel columns) is above the noise of such a mean (3 sigma, sigma
  /// measured on the band). This needs a planar bottom (a simulated or a rigid bin; a warped
  /// one or a real table stands out too); off: plane_distance alone decides.
  bool keep_flat_parts = false;
  double plane_max_tilt_deg = 10.0;     ///< [deg] the bottom plane's largest tilt from the bin's z
  /// [m] A plane fitted further than this from the bin's bottom is not the bottom but the top of
  /// flat parts covering it (the bin's own plane is used then).
  double max_bottom_offset = 0.015;
  int plane_iterations = 200;
  double cluster_tolerance = 0.006;     ///< [m] Euclidean clustering distance
  int min_points = 40;                  ///< smallest segment (after downsampling)
  int max_points = 200000;
  double normal_radius = 0.01;          ///< [m] region growing: normal estimation radius
  int neighbours = 20;                  ///< region growing: k nearest neighbours
  double smoothness_deg = 6.0;          ///< [deg] region growing: normal angle between neighbours
  double curvature_threshold = 0.1;     ///< region growing: seeds below this curvature
  double seed_resolution = 0.02;        ///< [m] LCCP: spacing of the supervoxels' seeds
  double concavity_deg = 10.0;          ///< [deg] LCCP: concave edges sharper than this cut
  /// World frame: the side the surfaces are seen from (convex and concave tell apart by it).
  /// cluster_object_points() uses it; segment_cloud() and the IncrementalRecognizer take the
  /// bin's z instead.
  Eigen::Vector3d up_world = Eigen::Vector3d::UnitZ();
  /// The object's diameter [m]; zero disables the size logic. A segment *fits* the object
  /// when its diameter (largest distance between two of its points, rotation invariant, never
  /// larger for a partial view than for the whole object) is at most max_size_ratio times the
  /// object's plus two voxels (noise); it is kept when it fits and its diameter is at least
  /// min_size_ratio times the object's.
  double object_diameter = 0.0;
  double min_size_ratio = 0.3;
  double max_size_ratio = 1.1;
  /// Fragments of one object (an upright part seen as two rings): two segments closer than
  /// merge_distance whose union still fits the object are merged.
  bool merge_fragments = true;
  double merge_distance = 0.02;         ///< [m]
  /// Beyond the paper, region growing and LCCP: a segment still larger than the object (flat
  /// parts side by side or on one another, touching profiles) is partitioned by k-means into
  /// pieces that fit it, for the estimator to accept or not; off: it is dropped by size.
  bool split_oversized = true;
  int num_threads = 0;  ///< region growing's normals and neighbours; 0: all cores. Results do not depend on it.

  /// The cell file's fields of it (`recognition`).
  static const ParamSchema<SegmentationParams>& schema();
};

/// The segmentation's distances and sizes scaled to the object (defaults suit objects of 6 cm
/// and more) and the sensor: voxel size in proportion to the diameter below 6 cm but no finer
/// than one pixel's footprint at the bin bottom, clustering, normal, supervoxel and merge
/// distances with it; the smallest segment from the object's largest face (extents, largest
/// first) at that voxel size; the bottom's band 3 sensor_sigma wide (the depth noise at the
/// bin bottom, if known), a fitted bottom at most half the thinnest extent off the bin's, and
/// flat parts kept (keep_flat_parts).
SegmentationParams scaled_to_object(SegmentationParams base, double diameter, const Eigen::Vector3d& extents,
                                    double pixel_footprint, double sensor_sigma);

struct Segment {
  int id = 0;
  std::vector<Eigen::Vector3f> points;  ///< world frame, downsampled
  Eigen::Vector3d extents = Eigen::Vector3d::Zero();  ///< oriented bounding box, largest first [m]
  double diameter = 0.0;                              ///< [m]
};

struct SegmentationResult {
  std::vector<Segment> segments;  ///< kept segments, ids 0..n-1
  std::vector<int> labels;        ///< per input point: segment id, or -1
  int points_in_bin = 0;          ///< input points inside the bin volume
  int bottom_points = 0;          ///< of those, removed as the bin bottom
  int rejected_by_size = 0;       ///< clusters the size filter dropped
  /// The bin bottom in the world frame, (n, d) with n.p + d = 0 and n pointing into the bin
  /// (the RANSAC plane refit by least squares, or the known bottom when none was found).
  Eigen::Vector4d floor_world = Eigen::Vector4d(0, 0, 1, 0);
};

/// The points that may belong to objects: stages 1-3 of segment_cloud().
struct ObjectPoints {
  std::vector<Eigen::Vector3f> points;  ///< world frame, in the bin, downsampled, above the bottom
  int points_in_bin = 0;
  int bottom_points = 0;
  Eigen::Vector4d floor_world = Eigen::Vector4d(0, 0, 1, 0);  ///< as SegmentationResult::floor_world
};

/// The points (world frame) inside stage 1's crop: the bin's inner volume away from the walls.
std::vector<Eigen::Vector3f> keep_in_bin_crop(const std::vector<Eigen::Vector3f>& points_world, const geometry::Bin& bin,
                                              const SegmentationParams& params);

/// Crop to the bin, voxel downsampling, bin bottom removal.
ObjectPoints extract_object_points(const std::vector<Eigen::Vector3f>& points_world, const geometry::Bin& bin,
                                   const SegmentationParams& params);

/// Clustering, region growing, fragment merging and the size filter (stages 4-6) of points
/// that extract_object_points() kept (or a merged cloud of such points). Segment ids 0..n-1.
/// @param rejected_by_size optional: receives the number of clusters the size filter dropped
/// @param labels optional: receives the segment id of every input point, or -1
std::vector<Segment> cluster_object_points(const std::vector<Eigen::Vector3f>& points_world,
                                           const SegmentationParams& params, int* rejected_by_size = nullptr,
                                           std::vector<int>* labels = nullptr);

/// Labels points (world frame, NaN allowed) with the id of the segment whose nearest point
/// lies within `radius` [m], else -1.
std::vector<int> label_points(const std::vector<Eigen::Vector3f>& points_world, const std::vector<Segment>& segments,
                              double radius);

/// Segments a world-frame cloud (NaN allowed) of the bin: extract_object_points(), then
/// cluster_object_points(), then a label per input point. An empty cloud, or one with nothing
/// in the bin, gives an empty result.
SegmentationResult segment_cloud(const std::vector<Eigen::Vector3f>& points_world, const geometry::Bin& bin,
                                 const SegmentationParams& params);

}  // namespace binpick::perception
