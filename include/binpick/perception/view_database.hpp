#pragma once
/// @file
/// The ViewDatabase: partial views of the object with their global descriptors, against
/// which segments are matched (paper Sec. 4.1: 42 views from the vertices of a level-1
/// icosphere). Built by rendering a mesh or from recorded scans; saved to one versioned file.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "binpick/geometry/object_model.hpp"
#include "binpick/geometry/triangle_mesh.hpp"
#include "binpick/perception/global_descriptors.hpp"
#include "binpick/perception/ppf_matcher.hpp"
#include "binpick/geometry/camera.hpp"

namespace binpick::perception {

/// One partial view of the object.
struct ModelView {
  Pose T_camera_object = Pose::Identity();  ///< the object in the view's camera frame
  std::vector<Eigen::Vector3f> points;      ///< the view, camera frame, downsampled [m]
  GlobalDescriptors descriptors;            ///< camera frame
};

/// A recorded partial view: a scan of the object alone and where the object was in it.
struct RecordedView {
  std::vector<Eigen::Vector3f> points;  ///< camera frame [m]
  Pose T_camera_object = Pose::Identity();
};

struct ViewDatabaseParams {
  int icosphere_level = 1;                 ///< level 1: 42 view directions
  double distance = 0.6;                   ///< [m] camera to object centre
  geometry::Intrinsics intrinsics;           ///< of the rendering camera (use the cell's)
  bool noise = false;                      ///< render views with the cell's sensor noise
  geometry::NoiseParams noise_model;         ///< used when `noise`
  std::uint64_t seed = 1;                  ///< noise seed
  double voxel_size = 0.003;               ///< [m] downsampling of the views (descriptors)
  double model_voxel_size = 0.0015;        ///< [m] downsampling of the model points (ICP target)
  DescriptorParams descriptors;
  int num_threads = 2;                     ///< 0: all cores; the database does not depend on it
};

/// The view database parameters scaled to the object's mesh (paper Sec. 4.1 leaves them to
/// the object): the defaults suit objects of 6 cm and more; a smaller object gets a view voxel
/// of diameter / 20 (but at least one pixel's footprint at `distance`), a model voxel of half
/// that, normal and CVFH region radii of diameter / 6 (at least 3 voxels), and smallest smooth
/// regions scaled by the points the object then has, but no more than half the points of a
/// face of its two smaller extents (a bolt's head seen end-on). Larger objects keep the
/// defaults. Everything else is `base`'s.
ViewDatabaseParams scaled_to_object(ViewDatabaseParams base, const geometry::TriangleMesh& mesh);

/// Current version of the .views file format (2: with the oriented surface; 3: the object's
/// identity).
constexpr std::uint32_t kViewDatabaseVersion = 3;

class ViewDatabase {
 public:
  ViewDatabase() = default;

  /// Renders the mesh (object frame = mesh frame, centred on its bounding box) from every
  /// icosphere vertex and computes each view's descriptors. The oriented surface is what rays
  /// from those directions hit, with the hit triangle's normal turned towards the ray (so the
  /// mesh's winding and its hidden inner faces do not matter).
  /// @throws InputError for an empty mesh or bad parameters
  static ViewDatabase from_mesh(const geometry::TriangleMesh& mesh, const ViewDatabaseParams& params);
  /// from_mesh() of the object's surface, recording its identity (object()).
  static ViewDatabase from_object(const geometry::ObjectModel& object, const ViewDatabaseParams& params);

  /// From scans of the object alone with known poses (objects that come as scans, not CAD).
  /// The oriented surface comes from each scan's normals, turned towards its camera.
  /// @throws InputError when no view has enough points
  static ViewDatabase from_recorded(const std::vector<RecordedView>& views, const ViewDatabaseParams& params);

  /// Writes the database atomically (temporary file, then rename).
  void save(const std::filesystem::path& path) const;
  /// @throws InputError for a missing file, another format version, or a corrupt file
  static ViewDatabase load(const std::filesystem::path& path);

  const std::vector<ModelView>& views() const { return views_; }
  /// The object's surface as the views saw it, object frame, voxel-downsampled (ICP target).
  const std::vector<Eigen::Vector3f>& model_points() const { return model_points_; }
  /// The object's outer surface with its normals, object frame, normal-aware voxel subsample
  /// at model_voxel_size: the model side of point-pair features (PpfMatcher).
  const OrientedPoints& oriented_surface() const { return oriented_surface_; }
  double object_diameter() const { return object_diameter_; }  ///< [m]
  /// The object the views were rendered from (from_object()); unknown for the others.
  const geometry::ObjectIdentity& object() const { return object_; }
  const ViewDatabaseParams& params() const { return params_; }

 private:
  void finish();  // model points and diameter from the views

  ViewDatabaseParams params_;
  std::vector<ModelView> views_;
  std::vector<Eigen::Vector3f> model_points_;
  OrientedPoints oriented_surface_;
  double object_diameter_ = 0.0;
  geometry::ObjectIdentity object_;
};

/// Pose of a camera at `position` looking at `target` (optical z towards it); the camera's
/// x axis is horizontal when possible (the roll is arbitrary: CRH recovers it).
Pose look_at(const Vec3& position, const Vec3& target);

/// Voxel-grid downsampling (PCL VoxelGrid): one centroid per occupied voxel, NaN dropped.
std::vector<Eigen::Vector3f> voxel_downsample(const std::vector<Eigen::Vector3f>& points, double voxel_size);

}  // namespace binpick::perception
