#include "binpick/planning/reveal_prediction.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/planning/occupancy_map.hpp"
#include "binpick/render/ray_caster.hpp"

namespace binpick::planning {
namespace {

using Index3 = Eigen::Vector3i;

// The map's cells over the bin, world-aligned as OctoMap's: cell i covers
// [i r, (i + 1) r) on each axis.
struct CellGrid {
  double r = 0;
  Index3 low = Index3::Zero(), size = Index3::Zero();

  Index3 index_of(const Vec3& p) const { return (p / r).array().floor().cast<int>().matrix(); }
  bool inside(const Index3& i) const { return ((i - low).array() >= 0).all() && ((i - low).array() < size.array()).all(); }
  std::size_t flat(const Index3& i) const {
    const Index3 k = i - low;
    return (static_cast<std::size_t>(k.z()) * static_cast<std::size_t>(size.y()) + static_cast<std::size_t>(k.y())) *
               static_cast<std::size_t>(size.x()) +
           static_cast<std::size_t>(k.x());
  }
  std::size_t count() const { return static_cast<std::size_t>(size.prod()); }
  Vec3 centre(const Index3& i) const { return (i.cast<double>().array() + 0.5).matrix() * r; }

  // Visits the cells the segment a -> b crosses inside the grid, b's cell included
  // (Amanatides and Woo's traversal, as OctoMap's computeRayKeys).
  template <typename Visit>
  void traverse(const Vec3& a, const Vec3& b, Visit&& visit) const {
    const Vec3 d = b - a;
    const Vec3 box_low = low.cast<double>() * r, box_high = (low + size).cast<double>() * r;
    double t0 = 0, t1 = 1;  // clip to the grid's box
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-15) {
        if (a[k] < box_low[k] || a[k] >= box_high[k]) return;
        continue;
      }
      double near = (box_low[k] - a[k]) / d[k], far = (box_high[k] - a[k]) / d[k];
      if (near > far) std::swap(near, far);
      t0 = std::max(t0, near);
      t1 = std::min(t1, far);
      if (t0 > t1) return;
    }
    const Vec3 start = a + t0 * d;
    Index3 i = index_of(start).cwiseMax(low).cwiseMin(low + size - Index3::Ones());
    const Index3 end = index_of(b);
    Index3 step;
    Vec3 t_max, t_delta;
    for (int k = 0; k < 3; ++k) {
      step[k] = d[k] > 0 ? 1 : (d[k] < 0 ? -1 : 0);
      if (step[k] == 0) {
        t_max[k] = t_delta[k] = std::numeric_limits<double>::infinity();
        continue;
      }
      const double boundary = (i[k] + (step[k] > 0 ? 1 : 0)) * r;
      t_max[k] = (boundary - a[k]) / d[k];
      t_delta[k] = r / std::abs(d[k]);
    }
    for (int guard = size.sum() + 3; guard > 0 && inside(i); --guard) {
      visit(i);
      if (i == end) return;
      int k = 0;
      if (t_max[1] < t_max[k]) k = 1;
      if (t_max[2] < t_max[k]) k = 2;
      if (t_max[k] > t1) return;
      i[k] += step[k];
      t_max[k] += t_delta[k];
    }
  }
};

}  // namespace

struct RevealPredictor::Impl {
  const OccupancyMap* map;
  render::DepthCameraParams camera;
  RevealPredictionParams params;
  CellGrid grid;
  std::vector<std::uint8_t> occluded;  // per grid cell
  int occluded_count = 0, unexplained = 0;
  render::RayCaster scene;
  Vec3 bin_centre;

  // The rays of one capture that return a point the map keeps, and the point.
  template <typename Visit>
  void for_each_return(const Pose& T_world_camera, Visit&& visit) const;
};

RevealPredictor::RevealPredictor(const OccupancyMap& map, const std::vector<geometry::TriangleMesh>& objects_world,
                                 const render::DepthCameraParams& camera, RevealPredictionParams params)
    : impl_(std::make_unique<Impl>()) {
  auto& im = *impl_;
  im.map = &map;
  im.camera = camera;
  im.params = params;
  const auto& bin = map.bin();
  im.bin_centre = bin.T_world_bin.translation();
  const double r = map.resolution();
  im.grid.r = r;

  // The grid spans the bin's inner volume and 5 cm above its rim (what the map keeps).
  const Vec3 h = bin.inner_size / 2;
  Eigen::AlignedBox3d box;
  for (double x : {-h.x(), h.x()})
    for (double y : {-h.y(), h.y()})
      for (double z : {0.0, bin.inner_size.z() + 0.05}) box.extend(bin.T_world_bin * Vec3(x, y, z));
  im.grid.low = im.grid.index_of(box.min()) - Index3::Ones();
  im.grid.size = im.grid.index_of(box.max()) + Index3::Constant(2) - im.grid.low;
  im.occluded.assign(im.grid.count(), 0);
  for (const Vec3& c : map.occluded_cells()) {
    const Index3 i = im.grid.index_of(c);
    if (im.grid.inside(i) && !im.occluded[im.grid.flat(i)]) {
      im.occluded[im.grid.flat(i)] = 1;
      ++im.occluded_count;
    }
  }

  // The scene: bin, meshes, and the occupied cells above the bottom's layer that lie more than
  // explained_cells from every mesh's surface, as cubes.
  im.scene.add(bin.mesh(), Pose::Identity(), 0);
  std::vector<std::uint8_t> explained(im.grid.count(), 0);
  const int e = std::max(0, params.explained_cells);
  for (std::size_t k = 0; k < objects_world.size(); ++k) {
    im.scene.add(objects_world[k], Pose::Identity(), static_cast<int>(k) + 1);
    for (const Vec3& p : objects_world[k].surface_points(r / 2)) {
      const Index3 c = im.grid.index_of(p);
      for (int dz = -e; dz <= e; ++dz)
        for (int dy = -e; dy <= e; ++dy)
          for (int dx = -e; dx <= e; ++dx) {
            const Index3 n = c + Index3(dx, dy, dz);
            if (im.grid.inside(n)) explained[im.grid.flat(n)] = 1;
          }
    }
  }
  geometry::TriangleMesh cubes;
  const geometry::TriangleMesh cube = geometry::box_mesh(Vec3::Constant(r / 2));
  const Pose T_bin_world = bin.T_world_bin.inverse();
  for (const Vec3& c : map.occupied_cells()) {
    const Index3 i = im.grid.index_of(c);
    if ((T_bin_world * c).z() < r || (im.grid.inside(i) && explained[im.grid.flat(i)])) continue;
    Pose T_world_cube = Pose::Identity();
    T_world_cube.translation() = c;
    cubes.append(cube.transformed(T_world_cube));
    ++im.unexplained;
  }
  im.scene.add(cubes, Pose::Identity(), -1);
  im.scene.commit();
}

RevealPredictor::~RevealPredictor() = default;
RevealPredictor::RevealPredictor(RevealPredictor&&) noexcept = default;
RevealPredictor& RevealPredictor::operator=(RevealPredictor&&) noexcept = default;

int RevealPredictor::occluded_cells() const { return impl_->occluded_count; }
int RevealPredictor::unexplained_cells() const { return impl_->unexplained; }

template <typename Visit>
void RevealPredictor::Impl::for_each_return(const Pose& T_world_camera, Visit&& visit) const {
  const auto& K = camera.intrinsics;
  const Vec3 eye = T_world_camera.translation();
  const Mat3 R = T_world_camera.linear();
  // Sample every `stride` pixels: about ray_spacing cells apart at the bin's centre.
  const double distance = std::max(camera.min_range, (bin_centre - eye).norm());
  const int stride = std::max(1, static_cast<int>(params.ray_spacing * grid.r * std::min(K.fx, K.fy) / distance));
  std::vector<render::RayCaster::Ray> rays;
  std::vector<double> z_per_metre;  // the ray's depth (camera z) per metre along it
  for (int v = stride / 2; v < K.height; v += stride)
    for (int u = stride / 2; u < K.width; u += stride) {
      const Vec3 d_camera = K.ray(u, v).normalized();
      rays.push_back({eye, R * d_camera, camera.max_range / d_camera.z()});
      z_per_metre.push_back(d_camera.z());
    }
  const auto hits = scene.intersect(rays);
  std::vector<Vec3> points(hits.size());
  std::vector<std::uint8_t> returned(hits.size(), 0);
  for (std::size_t k = 0; k < hits.size(); ++k) {
    if (!hits[k] || hits[k]->distance * z_per_metre[k] < camera.min_range) continue;
    points[k] = eye + hits[k]->distance * rays[k].direction;
    returned[k] = 1;
  }
  const auto& noise = camera.noise;
  if (noise.enabled && noise.projector_shadow && noise.baseline > 0) {  // as DepthCamera::render
    const Vec3 projector = T_world_camera * Vec3(noise.baseline, 0, 0);
    std::vector<render::RayCaster::Ray> shadow_rays;
    std::vector<std::size_t> which;
    for (std::size_t k = 0; k < hits.size(); ++k) {
      if (!returned[k]) continue;
      const Vec3 to_point = points[k] - projector;
      const double d = to_point.norm();
      shadow_rays.push_back({projector, to_point / d, d - 1e-4 - 1e-4 * d});
      which.push_back(k);
    }
    const auto shadowed = scene.occluded(shadow_rays);
    for (std::size_t j = 0; j < which.size(); ++j)
      if (shadowed[j]) returned[which[j]] = 0;
  }
  for (std::size_t k = 0; k < hits.size(); ++k)
    if (returned[k])
      if (const auto kept = map->kept_point(points[k])) visit(eye, *kept);
}

std::vector<Vec3> RevealPredictor::revealed_cells(const Pose& T_world_camera) const {
  const auto& im = *impl_;
  std::vector<std::uint8_t> seen(im.grid.count(), 0);
  std::vector<Vec3> cells;
  im.for_each_return(T_world_camera, [&](const Vec3& eye, const Vec3& point) {
    im.grid.traverse(eye, point, [&](const Index3& i) {
      const std::size_t f = im.grid.flat(i);
      if (im.occluded[f] && !seen[f]) {
        seen[f] = 1;
        cells.push_back(im.grid.centre(i));
      }
    });
  });
  return cells;
}

int RevealPredictor::revealed(const Pose& T_world_camera) const { return static_cast<int>(revealed_cells(T_world_camera).size()); }

double rank_correlation(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size() || a.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  const auto ranks = [](const std::vector<double>& x) {
    std::vector<std::size_t> order(x.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return x[i] < x[j]; });
    std::vector<double> rank(x.size());
    for (std::size_t i = 0; i < order.size();) {
      std::size_t j = i;
      while (j + 1 < order.size() && x[order[j + 1]] == x[order[i]]) ++j;
      for (std::size_t k = i; k <= j; ++k) rank[order[k]] = 0.5 * static_cast<double>(i + j);
      i = j + 1;
    }
    return rank;
  };
  const auto ra = ranks(a), rb = ranks(b);
  const double mean = 0.5 * static_cast<double>(a.size() - 1);
  double ab = 0, aa = 0, bb = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ab += (ra[i] - mean) * (rb[i] - mean);
    aa += (ra[i] - mean) * (ra[i] - mean);
    bb += (rb[i] - mean) * (rb[i] - mean);
  }
  return aa > 0 && bb > 0 ? ab / std::sqrt(aa * bb) : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace binpick::planning
