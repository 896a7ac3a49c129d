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
  geometry::DepthCameraParams camera;
  RevealPredictionParams params;
  CellGrid grid;
  std::vector<std::uint8_t> occluded;  // per grid cell
  int occluded_count = 0, unexplained = 0;
  render::RayCaster scene;
  Vec3 bin_centre;

  // The blocks of pixels a capture is rendered in (stride x stride pixels each, m x m
  // sub-pixels), over the window where the grid projects.
  struct Blocks {
    const geometry::Intrinsics* K = nullptr;
    Vec3 eye;
    Mat3 R;
    double max_range = 0;
    int stride = 1, m = 1, u_low = 0, v_low = 0, columns = 0, rows = 0;

    render::RayCaster::Ray ray_through(double u, double v) const {
      const Vec3 d = K->ray(u, v).normalized();
      return {eye, R * d, max_range / d.z()};
    }
    Eigen::Vector2d sub_pixel(int block, int i, int j) const {
      return Eigen::Vector2d(u_low + (block % columns) * stride + (i + 0.5) * stride / m - 0.5,
                             v_low + (block / columns) * stride + (j + 0.5) * stride / m - 0.5);
    }
    int count() const { return columns * rows; }
  };

  // A point the capture returns: a block's own ray (splatted later), or an edge block's
  // sub-pixel ray.
  struct Return {
    Vec3 point;
    int id;           // the mesh hit
    int splat_block;  // >= 0: splat this block's pixels on the plane at `point`
  };
  using Hits = std::vector<std::optional<render::RayCaster::Hit>>;

  Blocks blocks_of(const Pose& T_world_camera) const;
  std::vector<Return> returns_of(const Blocks& blocks, const Hits& hits) const;
  std::vector<std::uint8_t> lit(const std::vector<Return>& returns, const Pose& T_world_camera) const;

  // The points a capture would return that the map keeps (as it keeps them).
  template <typename Visit>
  void for_each_return(const Pose& T_world_camera, Visit&& visit) const;
};

RevealPredictor::RevealPredictor(const OccupancyMap& map, const std::vector<geometry::TriangleMesh>& objects_world,
                                 const geometry::DepthCameraParams& camera, RevealPredictionParams params)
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

  // The scene: bin, meshes, and the occupied cells off the bin's bottom and walls that lie more
  // than explained_cells from every mesh's surface, as cubes.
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
    const Vec3 q = T_bin_world * c;  // the bin explains the cells on its bottom and walls
    const bool on_bin = q.z() < r || h.x() - std::abs(q.x()) < r || h.y() - std::abs(q.y()) < r;
    if (on_bin || (im.grid.inside(i) && explained[im.grid.flat(i)])) continue;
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

RevealPredictor::Impl::Blocks RevealPredictor::Impl::blocks_of(const Pose& T_world_camera) const {
  const auto& K = camera.intrinsics;
  Blocks b;
  b.K = &K;
  b.eye = T_world_camera.translation();
  b.R = T_world_camera.linear();
  b.max_range = camera.max_range;
  const Pose T_camera_world = T_world_camera.inverse();
  const double distance = std::max(camera.min_range, (bin_centre - b.eye).norm());
  b.stride = std::max(1, static_cast<int>(params.ray_spacing * grid.r * std::min(K.fx, K.fy) / distance));
  b.m = std::min(b.stride, 4);
  // The window where the grid's box projects (the whole image when part of it is behind).
  int u_high = K.width, v_high = K.height;
  Eigen::AlignedBox2d window;
  bool in_front = true;
  for (int c = 0; c < 8 && in_front; ++c) {
    const Index3 corner = grid.low + Index3(c & 1 ? grid.size.x() : 0, c & 2 ? grid.size.y() : 0, c & 4 ? grid.size.z() : 0);
    const Vec3 q = T_camera_world * (corner.cast<double>() * grid.r);
    in_front = q.z() > 1e-3;
    if (in_front) window.extend(K.project(q));
  }
  if (in_front) {
    b.u_low = std::clamp(static_cast<int>(std::floor(window.min().x())), 0, K.width);
    b.v_low = std::clamp(static_cast<int>(std::floor(window.min().y())), 0, K.height);
    u_high = std::clamp(static_cast<int>(std::ceil(window.max().x())) + 1, 0, K.width);
    v_high = std::clamp(static_cast<int>(std::ceil(window.max().y())) + 1, 0, K.height);
  }
  b.columns = (u_high - b.u_low + b.stride - 1) / b.stride;
  b.rows = (v_high - b.v_low + b.stride - 1) / b.stride;
  return b;
}

// The returns of the blocks' rays: inside a surface (the 8 neighbouring blocks' rays hit the
// same mesh, their normals within 25 degrees) a block's own hit, to be splatted; at a
// surface's edges, where its pixels may see other surfaces, its sub-pixels ray-cast.
std::vector<RevealPredictor::Impl::Return> RevealPredictor::Impl::returns_of(const Blocks& b, const Hits& hits) const {
  const double cos_smooth = std::cos(25 * M_PI / 180);
  const auto hit_at = [&](int r, int c) -> const std::optional<render::RayCaster::Hit>* {
    if (r < 0 || c < 0 || r >= b.rows || c >= b.columns) return nullptr;
    return &hits[static_cast<std::size_t>(r * b.columns + c)];
  };
  const auto inside_surface = [&](int block) {
    const auto& hit = hits[static_cast<std::size_t>(block)];
    if (!hit) return false;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        const auto* other = hit_at(block / b.columns + dr, block % b.columns + dc);
        if (!other || !*other || (*other)->id != hit->id || (*other)->normal.dot(hit->normal) < cos_smooth) return false;
      }
    return true;
  };
  std::vector<Return> returns;
  std::vector<render::RayCaster::Ray> edge_rays;
  for (int block = 0; block < b.count(); ++block) {
    const auto& hit = hits[static_cast<std::size_t>(block)];
    if (b.m > 1 && !inside_surface(block)) {
      bool near_a_hit = static_cast<bool>(hit);  // no surface in or around the block: no return
      for (int dr = -1; dr <= 1 && !near_a_hit; ++dr)
        for (int dc = -1; dc <= 1 && !near_a_hit; ++dc) {
          const auto* other = hit_at(block / b.columns + dr, block % b.columns + dc);
          near_a_hit = other && *other;
        }
      if (!near_a_hit) continue;
      for (int j = 0; j < b.m; ++j)
        for (int i = 0; i < b.m; ++i) {
          const Eigen::Vector2d uv = b.sub_pixel(block, i, j);
          edge_rays.push_back(b.ray_through(uv.x(), uv.y()));
        }
      continue;
    }
    if (hit) {
      const Vec3 direction = b.ray_through(b.u_low + (block % b.columns) * b.stride + 0.5 * (b.stride - 1),
                                           b.v_low + (block / b.columns) * b.stride + 0.5 * (b.stride - 1)).direction;
      returns.push_back({b.eye + hit->distance * direction, hit->id, b.m > 1 ? block : -1});
    }
  }
  const auto edge_hits = scene.intersect(edge_rays);
  for (std::size_t k = 0; k < edge_hits.size(); ++k)
    if (edge_hits[k]) returns.push_back({b.eye + edge_hits[k]->distance * edge_rays[k].direction, edge_hits[k]->id, -1});
  return returns;
}

// Which returns the sensor gives: within range, and lit by the projector (as DepthCamera::render).
std::vector<std::uint8_t> RevealPredictor::Impl::lit(const std::vector<Return>& returns, const Pose& T_world_camera) const {
  const auto& noise = camera.noise;
  const Pose T_camera_world = T_world_camera.inverse();
  std::vector<std::uint8_t> returned(returns.size(), 1);
  for (std::size_t k = 0; k < returns.size(); ++k) {
    const double depth = (T_camera_world * returns[k].point).z();
    returned[k] = depth >= camera.min_range && depth <= camera.max_range;
  }
  if (!(noise.enabled && noise.projector_shadow && noise.baseline > 0)) return returned;
  const Vec3 projector = T_world_camera * Vec3(noise.baseline, 0, 0);
  std::vector<render::RayCaster::Ray> shadow_rays;
  std::vector<std::size_t> which;
  for (std::size_t k = 0; k < returns.size(); ++k) {
    if (!returned[k]) continue;
    const Vec3 to_point = returns[k].point - projector;
    const double d = to_point.norm();
    shadow_rays.push_back({projector, to_point / d, d - 1e-4 - 1e-4 * d});
    which.push_back(k);
  }
  const auto shadowed = scene.occluded(shadow_rays);
  for (std::size_t j = 0; j < which.size(); ++j)
    if (shadowed[j]) returned[which[j]] = 0;
  return returned;
}

// A capture rendered at reduced resolution: one ray per block of pixels, splatted on the
// plane it hit inside a surface, its sub-pixels ray-cast at a surface's edges (returns_of).
template <typename Visit>
void RevealPredictor::Impl::for_each_return(const Pose& T_world_camera, Visit&& visit) const {
  const auto& noise = camera.noise;
  const Blocks b = blocks_of(T_world_camera);
  std::vector<render::RayCaster::Ray> rays;
  rays.reserve(static_cast<std::size_t>(b.count()));
  for (int r = 0; r < b.rows; ++r)
    for (int c = 0; c < b.columns; ++c)
      rays.push_back(b.ray_through(b.u_low + c * b.stride + 0.5 * (b.stride - 1), b.v_low + r * b.stride + 0.5 * (b.stride - 1)));
  const Hits hits = scene.intersect(rays);
  const std::vector<Return> returns = returns_of(b, hits);
  const std::vector<std::uint8_t> returned = lit(returns, T_world_camera);

  // With the sensor's depth noise, a point also returns one standard deviation nearer and
  // farther along its ray: noisy points spread over the cells around the surface.
  const Pose T_camera_world = T_world_camera.inverse();
  const auto keep = [&](const Vec3& p, int id) {
    if (const auto kept = map->kept_point(p)) visit(*kept, id);
    if (!noise.enabled) return;
    const Vec3 along = (p - b.eye).normalized() * geometry::axial_sigma(noise, (T_camera_world * p).z());
    for (const Vec3& q : {Vec3(p - along), Vec3(p + along)})
      if (const auto kept = map->kept_point(q)) visit(*kept, id);
  };
  for (std::size_t k = 0; k < returns.size(); ++k) {
    if (!returned[k]) continue;
    const Vec3& p = returns[k].point;
    const int block = returns[k].splat_block;
    if (block < 0) {
      keep(p, returns[k].id);
      continue;
    }
    // The splat: the block's sub-pixels on the hit plane (not past a cell from the hit, where a
    // plane seen at a grazing angle may have ended).
    const Vec3& n = hits[static_cast<std::size_t>(block)]->normal;
    const double offset = n.dot(p - b.eye);
    for (int j = 0; j < b.m; ++j)
      for (int i = 0; i < b.m; ++i) {
        const Eigen::Vector2d uv = b.sub_pixel(block, i, j);
        const Vec3 d = b.R * b.K->ray(uv.x(), uv.y()).normalized();
        const double facing = n.dot(d);
        if (std::abs(facing) < 1e-9) continue;
        const Vec3 q = b.eye + offset / facing * d;
        if (offset / facing > 0 && (q - p).squaredNorm() <= grid.r * grid.r) keep(q, returns[k].id);
      }
  }
}

RevealPrediction RevealPredictor::predict(const Pose& T_world_camera) const {
  const auto& im = *impl_;
  // As OctoMap's insertion (discretized): one ray per cell holding returned points, from the
  // sensor to the cell's centre; the cells it crosses and that one are observed.
  std::vector<std::uint8_t> ends(im.grid.count(), 0), seen(im.grid.count(), 0);
  std::vector<Index3> end_cells;
  RevealPrediction prediction;
  im.for_each_return(T_world_camera, [&](const Vec3& point, int id) {
    const Index3 i = im.grid.index_of(point);
    if (!im.grid.inside(i)) return;
    auto& end = ends[im.grid.flat(i)];
    if (!end) end_cells.push_back(i);
    if (id > 0 && end < 2) ++prediction.object_cells;  // the first return from a recognized object in the cell
    end = std::max<std::uint8_t>(end, id > 0 ? 2 : 1);
  });
  const Vec3 eye = T_world_camera.translation();
  for (const Index3& end : end_cells)
    im.grid.traverse(eye, im.grid.centre(end), [&](const Index3& i) {
      const std::size_t f = im.grid.flat(i);
      if (im.occluded[f] && !seen[f]) {
        seen[f] = 1;
        prediction.revealed_cells.push_back(im.grid.centre(i));
      }
    });
  return prediction;
}

int RevealPredictor::revealed(const Pose& T_world_camera) const { return static_cast<int>(predict(T_world_camera).revealed_cells.size()); }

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
