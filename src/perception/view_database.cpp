#include "binpick/perception/view_database.hpp"

#include <algorithm>
#include <cmath>

#include <pcl/filters/voxel_grid.h>

#include "binpick/error.hpp"
#include "binpick/geometry/point_set.hpp"
#include "binpick/geometry/polyhedron.hpp"
#include "binpick/perception/segmentation.hpp"
#include "binpick/render/depth_camera.hpp"
#include "internal/pcl_cloud.hpp"
#include "internal/binary_file.hpp"
#include "binpick/detail/parallel.hpp"
#include "internal/random.hpp"

namespace binpick::perception {
namespace {

constexpr char kMagic[9] = "BPVIEWS\n";
constexpr std::uint64_t kMaxCount = 50'000'000;  // bounds every array read from a file

void require(bool ok, const char* field, const std::string& problem, const std::string& source = "parameter") {
  if (!ok) throw InputError(source, field, problem);
}

bool positive(double x) { return x > 0 && std::isfinite(x); }

// `source`: "parameter" for the caller's params, the file for params read from one.
void check_params(const ViewDatabaseParams& p, const std::string& source = "parameter") {
  require(p.icosphere_level >= 0 && p.icosphere_level <= 3, "icosphere_level", "must be in [0, 3]", source);
  require(positive(p.distance), "distance", "must be > 0", source);
  require(positive(p.voxel_size), "voxel_size", "must be > 0", source);
  require(positive(p.model_voxel_size), "model_voxel_size", "must be > 0", source);
  const auto& d = p.descriptors;
  require(positive(d.normal_radius), "descriptors.normal_radius", "must be > 0", source);
  require(positive(d.cluster_tolerance), "descriptors.cluster_tolerance", "must be > 0", source);
  require(positive(d.eps_angle_deg) && d.eps_angle_deg <= 180, "descriptors.eps_angle_deg", "must be in (0, 180]", source);
  require(d.curvature_threshold >= 0 && std::isfinite(d.curvature_threshold), "descriptors.curvature_threshold",
          "must be >= 0", source);
  require(d.min_region_points >= 1, "descriptors.min_region_points", "must be >= 1", source);
}

// Normal-aware subsample of what rays along each direction (a square grid of `spacing` over
// the mesh's bounding sphere) hit first, with the normal turned against the ray.
OrientedPoints ray_cast_surface(const render::RayCaster& scene, const std::vector<Vec3>& directions, const Vec3& centre,
                                double radius, double spacing) {
  const int side = static_cast<int>(std::ceil(2 * radius / spacing)) + 1;
  OrientedPoints all;
  for (const Vec3& direction : directions) {
    const Vec3 d = -direction.normalized();  // from the view position towards the centre
    const Vec3 u = d.unitOrthogonal(), v = d.cross(u);
    std::vector<render::RayCaster::Ray> rays;
    rays.reserve(static_cast<std::size_t>(side * side));
    for (int i = 0; i < side; ++i)
      for (int j = 0; j < side; ++j)
        rays.push_back({centre - 2 * radius * d + (i * spacing - radius) * u + (j * spacing - radius) * v, d, 4 * radius});
    const auto hits = scene.intersect(rays);
    for (std::size_t k = 0; k < rays.size(); ++k) {
      if (!hits[k]) continue;
      const Vec3 n = hits[k]->normal.dot(d) > 0 ? Vec3(-hits[k]->normal) : hits[k]->normal;
      all.points.push_back((rays[k].origin + hits[k]->distance * d).cast<float>());
      all.normals.push_back(n.cast<float>());
    }
  }
  return subsample_oriented(all, spacing, 30.0);
}

double diameter_of(const std::vector<Eigen::Vector3f>& points) {
  float best = 0.0f;
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::size_t j = i + 1; j < points.size(); ++j) best = std::max(best, (points[i] - points[j]).squaredNorm());
  return std::sqrt(static_cast<double>(best));
}

}  // namespace

Pose look_at(const Vec3& position, const Vec3& target) {
  const Vec3 z = (target - position).normalized();
  Vec3 up = Vec3::UnitZ();
  if (std::abs(z.dot(up)) > 0.99) up = Vec3::UnitY();
  const Vec3 y = -(up - up.dot(z) * z).normalized();  // image down = world down
  Pose T = Pose::Identity();
  T.linear().col(0) = y.cross(z);
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = position;
  return T;
}

std::vector<Eigen::Vector3f> voxel_downsample(const std::vector<Eigen::Vector3f>& points, double voxel_size) {
  auto cloud = std::make_shared<Cloud>();
  for (const auto& p : points)
    if (p.allFinite()) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  if (cloud->empty()) return {};
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  const auto leaf = static_cast<float>(voxel_size);
  grid.setLeafSize(leaf, leaf, leaf);
  Cloud out;
  grid.filter(out);
  std::vector<Eigen::Vector3f> result;
  result.reserve(out.size());
  for (const auto& p : out) result.push_back(p.getVector3fMap());
  return result;
}

ViewDatabaseParams scaled_to_object(ViewDatabaseParams p, const geometry::TriangleMesh& mesh) {
  const ViewDatabaseParams defaults;
  const double diameter = mesh.diameter();
  const double footprint = p.distance / p.intrinsics.fx;  // one pixel at the view distance
  const double voxel = std::min(defaults.voxel_size, std::max(diameter / 20, footprint));
  if (!(voxel < defaults.voxel_size)) return p;
  p.voxel_size = voxel;
  p.model_voxel_size = std::min(defaults.model_voxel_size, voxel / 2);
  const double radius = std::max(diameter / 6, 3 * voxel);
  p.descriptors.normal_radius = std::min(defaults.descriptors.normal_radius, radius);
  p.descriptors.cluster_tolerance = std::min(defaults.descriptors.cluster_tolerance, radius);
  // A region of the object holds (diameter / 20 / voxel)^2 as many points as at the default scale.
  const double share = std::pow(diameter / 20 / voxel, 2);
  // ... and a small face (extents, largest first) half of one.
  std::vector<Eigen::Vector3f> surface;
  for (const auto& q : mesh.surface_points(voxel / 2)) surface.push_back(q.cast<float>());
  const Eigen::Vector3d e = geometry::oriented_extents(surface);
  const double small_face = 0.5 * e[1] * e[2] / (voxel * voxel);
  p.descriptors.min_region_points =
      std::clamp(static_cast<int>(std::lround(std::min(defaults.descriptors.min_region_points * share, small_face))), 10,
                 defaults.descriptors.min_region_points);
  return p;
}

ViewDatabase ViewDatabase::from_mesh(const geometry::TriangleMesh& mesh, const ViewDatabaseParams& params) {
  check_params(params);
  if (mesh.empty()) throw InputError("parameter", "mesh", "the object mesh is empty");
  const Vec3 centre = mesh.bounds().center();
  require(params.distance > 0.6 * mesh.diameter(), "distance", "the camera would be inside the object");
  render::RayCaster scene;
  scene.add(mesh, Pose::Identity(), 0);
  scene.commit();
  geometry::DepthCameraParams camera_params;
  camera_params.intrinsics = params.intrinsics;
  camera_params.min_range = 0.01;
  camera_params.max_range = params.distance + mesh.diameter();
  camera_params.noise = params.noise_model;
  camera_params.noise.enabled = params.noise;
  camera_params.num_threads = 1;  // the views run in parallel instead
  const render::DepthCamera camera(camera_params);

  const auto directions = geometry::icosphere(params.icosphere_level).vertices;
  ViewDatabase db;
  db.params_ = params;
  db.views_.resize(directions.size());
  binpick::detail::parallel_for(static_cast<int>(directions.size()), params.num_threads, [&](int i) {
    const Pose T_object_camera = look_at(centre + params.distance * directions[static_cast<std::size_t>(i)], centre);
    const std::uint64_t seed = internal::Rng(params.seed, static_cast<std::uint64_t>(i)).next();
    const auto frame = camera.render(scene, T_object_camera, seed);
    std::vector<Eigen::Vector3f> points;
    for (std::size_t p = 0; p < frame.points.size(); ++p)
      if (frame.ids[p] == 0) points.push_back(frame.points[p]);
    ModelView& view = db.views_[static_cast<std::size_t>(i)];
    view.T_camera_object = T_object_camera.inverse();
    view.points = voxel_downsample(points, params.voxel_size);
    view.descriptors = compute_global_descriptors(view.points, params.descriptors);
  });
  db.finish();
  db.object_diameter_ = mesh.diameter();
  db.oriented_surface_ = ray_cast_surface(scene, directions, centre, 0.5 * db.object_diameter_ + params.model_voxel_size,
                                          params.model_voxel_size);
  return db;
}

ViewDatabase ViewDatabase::from_object(const geometry::ObjectModel& object, const ViewDatabaseParams& params) {
  ViewDatabase db = from_mesh(object.mesh, params);
  db.object_ = geometry::identity_of(object);
  return db;
}

ViewDatabase ViewDatabase::from_recorded(const std::vector<RecordedView>& views, const ViewDatabaseParams& params) {
  check_params(params);
  ViewDatabase db;
  db.params_ = params;
  db.views_.resize(views.size());
  binpick::detail::parallel_for(static_cast<int>(views.size()), params.num_threads, [&](int i) {
    ModelView& view = db.views_[static_cast<std::size_t>(i)];
    view.T_camera_object = views[static_cast<std::size_t>(i)].T_camera_object;
    view.points = voxel_downsample(views[static_cast<std::size_t>(i)].points, params.voxel_size);
    view.descriptors = compute_global_descriptors(view.points, params.descriptors);
  });
  std::size_t described = 0;
  for (const auto& v : db.views_) described += v.descriptors.size() > 0;
  if (described == 0) throw InputError("parameter", "views", "no recorded view has enough points for a descriptor");
  db.finish();
  db.object_diameter_ = diameter_of(db.model_points_);
  // Each scan's normals (turned towards its camera), in the object frame.
  OrientedPoints all;
  for (std::size_t i = 0; i < views.size(); ++i) {
    const auto& v = db.views_[i];
    const auto scan = estimate_normals(v.points, 2.5 * params.voxel_size, Eigen::Vector3f::Zero());
    const Eigen::Isometry3f T_object_camera = v.T_camera_object.inverse().cast<float>();
    for (std::size_t k = 0; k < scan.size(); ++k) {
      all.points.push_back(T_object_camera * scan.points[k]);
      all.normals.push_back(T_object_camera.linear() * scan.normals[k]);
    }
  }
  db.oriented_surface_ = subsample_oriented(all, params.model_voxel_size, 30.0);
  return db;
}

void ViewDatabase::finish() {
  std::vector<Eigen::Vector3f> all;
  for (const auto& v : views_) {
    const Eigen::Isometry3f T_object_camera = v.T_camera_object.inverse().cast<float>();
    for (const auto& p : v.points) all.push_back(T_object_camera * p);
  }
  model_points_ = voxel_downsample(all, params_.model_voxel_size);
}

void ViewDatabase::save(const std::filesystem::path& path) const {
  internal::BinaryWriter w;
  const auto& p = params_;
  w.put<std::int32_t>(p.icosphere_level);
  w.put(p.distance);
  const double intrinsics[6] = {double(p.intrinsics.width), double(p.intrinsics.height), p.intrinsics.fx,
                                p.intrinsics.fy, p.intrinsics.cx, p.intrinsics.cy};
  w.put_array(intrinsics, 6);
  w.put<std::uint8_t>(p.noise);
  w.put(p.seed);
  w.put(p.voxel_size);
  w.put(p.model_voxel_size);
  const auto& d = p.descriptors;
  const double descriptor_params[5] = {d.normal_radius, d.cluster_tolerance, d.eps_angle_deg, d.curvature_threshold,
                                       double(d.min_region_points)};
  w.put_array(descriptor_params, 5);
  w.put<std::uint8_t>(d.our_cvfh);
  w.put(object_diameter_);
  w.put_array(object_.name.data(), object_.name.size());
  w.put(object_.hash);
  w.put_array(model_points_.data(), model_points_.size());
  w.put_array(oriented_surface_.points.data(), oriented_surface_.points.size());
  w.put_array(oriented_surface_.normals.data(), oriented_surface_.normals.size());
  w.put<std::uint64_t>(views_.size());
  for (const auto& v : views_) {
    const Mat4 T = v.T_camera_object.matrix();
    w.put_array(T.data(), 16);
    w.put_array(v.points.data(), v.points.size());
    w.put_array(v.descriptors.signatures.data(), v.descriptors.signatures.size());
    w.put_array(v.descriptors.centroids.data(), v.descriptors.centroids.size());
    w.put_array(v.descriptors.roll_histograms.data(), v.descriptors.roll_histograms.size());
  }
  w.save(path, kMagic, kViewDatabaseVersion);
}

ViewDatabase ViewDatabase::load(const std::filesystem::path& path) {
  internal::BinaryReader r(path, kMagic, kViewDatabaseVersion, "binpick view database");
  ViewDatabase db;
  auto& p = db.params_;
  p.icosphere_level = r.get<std::int32_t>("icosphere_level");
  p.distance = r.get<double>("distance");
  const auto intrinsics = r.get_array<double>("intrinsics", 6);
  if (intrinsics.size() != 6) throw InputError(r.source(), "intrinsics", "expected 6 values");
  for (int k = 0; k < 2; ++k)
    if (!(intrinsics[static_cast<std::size_t>(k)] >= 1 && intrinsics[static_cast<std::size_t>(k)] <= 100000))
      throw InputError(r.source(), "intrinsics", "width and height must be in [1, 100000] pixels");
  if (!positive(intrinsics[2]) || !positive(intrinsics[3]) || !std::isfinite(intrinsics[4]) || !std::isfinite(intrinsics[5]))
    throw InputError(r.source(), "intrinsics", "fx and fy must be > 0, cx and cy finite");
  p.intrinsics = {int(intrinsics[0]), int(intrinsics[1]), intrinsics[2], intrinsics[3], intrinsics[4], intrinsics[5]};
  p.noise = r.get<std::uint8_t>("noise") != 0;
  p.seed = r.get<std::uint64_t>("seed");
  p.voxel_size = r.get<double>("voxel_size");
  p.model_voxel_size = r.get<double>("model_voxel_size");
  const auto d = r.get_array<double>("descriptor_params", 5);
  if (d.size() != 5) throw InputError(r.source(), "descriptor_params", "expected 5 values");
  // Range-checked before the cast to int (a double beyond int's range is undefined behaviour).
  if (!(d[4] >= 1 && d[4] <= kMaxCount)) throw InputError(r.source(), "descriptor_params", "min_region_points out of range");
  p.descriptors = {d[0], false, d[1], d[2], d[3], int(d[4])};
  p.descriptors.our_cvfh = r.get<std::uint8_t>("our_cvfh") != 0;
  check_params(p, r.source());
  db.object_diameter_ = r.get<double>("object_diameter");
  if (!positive(db.object_diameter_)) throw InputError(r.source(), "object_diameter", "must be > 0");
  const auto name = r.get_array<char>("object_name", 4096);
  db.object_.name.assign(name.begin(), name.end());
  db.object_.hash = r.get<std::uint64_t>("object_hash");
  db.model_points_ = r.get_array<Eigen::Vector3f>("model_points", kMaxCount);
  db.oriented_surface_.points = r.get_array<Eigen::Vector3f>("surface_points", kMaxCount);
  db.oriented_surface_.normals = r.get_array<Eigen::Vector3f>("surface_normals", kMaxCount);
  if (db.oriented_surface_.normals.size() != db.oriented_surface_.points.size())
    throw InputError(r.source(), "surface_normals", "the surface's points and normals differ in number");
  for (const auto& n : db.oriented_surface_.normals)
    if (!(std::abs(n.norm() - 1.0f) < 1e-3f)) throw InputError(r.source(), "surface_normals", "a normal is not of unit length");
  const auto count = r.get<std::uint64_t>("views");
  if (count > 10'000) throw InputError(r.source(), "views", "count " + std::to_string(count) + " is out of range");
  for (std::uint64_t i = 0; i < count; ++i) {
    ModelView v;
    const auto T = r.get_array<double>("T_camera_object", 16);
    if (T.size() != 16) throw InputError(r.source(), "T_camera_object", "expected 16 values");
    v.T_camera_object.matrix() = Eigen::Map<const Mat4>(T.data());
    v.points = r.get_array<Eigen::Vector3f>("points", kMaxCount);
    v.descriptors.signatures = r.get_array<CvfhSignature>("cvfh", kMaxCount);
    v.descriptors.centroids = r.get_array<Eigen::Vector3f>("centroids", kMaxCount);
    v.descriptors.roll_histograms = r.get_array<CrhHistogram>("crh", kMaxCount);
    if (v.descriptors.centroids.size() != v.descriptors.signatures.size() ||
        v.descriptors.roll_histograms.size() != v.descriptors.signatures.size())
      throw InputError(r.source(), "views", "descriptor counts disagree");
    db.views_.push_back(std::move(v));
  }
  if (!r.done()) throw InputError(r.source(), "", "corrupt binpick view database (trailing bytes)");
  return db;
}

}  // namespace binpick::perception
