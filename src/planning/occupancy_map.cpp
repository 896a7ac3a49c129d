#include "binpick/planning/occupancy_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <sstream>

#include <octomap/OcTree.h>

#include "binpick/error.hpp"

namespace binpick::planning {

struct OccupancyMap::Impl {
  geometry::Bin bin;
  OccupancyMapParams params;
  octomap::OcTree tree;

  Pose T_bin_world;

  Impl(geometry::Bin b, OccupancyMapParams p) : bin(std::move(b)), params(p), tree(p.resolution), T_bin_world(bin.T_world_bin.inverse()) {}

  // Centres of the cells whose centre lies inside the bin's inner volume.
  template <typename Visit>
  void for_each_bin_cell(Visit&& visit) const {
    const Vec3 half(bin.inner_size.x() / 2, bin.inner_size.y() / 2, 0);
    // A cell centred on the bottom plane or a wall is in, whatever the float rounding of
    // OctoMap's coordinates (it differs between compilers at 1e-8).
    const Vec3 eps = Vec3::Constant(1e-6);
    const Eigen::AlignedBox3d inner(-half - eps, half + Vec3(0, 0, bin.inner_size.z()) + eps);
    Eigen::AlignedBox3d world;
    for (int c = 0; c < 8; ++c) world.extend(bin.T_world_bin * inner.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c)));
    const octomap::OcTreeKey low = tree.coordToKey(world.min().x(), world.min().y(), world.min().z());
    const octomap::OcTreeKey high = tree.coordToKey(world.max().x(), world.max().y(), world.max().z());
    for (unsigned x = low[0]; x <= high[0]; ++x)
      for (unsigned y = low[1]; y <= high[1]; ++y)
        for (unsigned z = low[2]; z <= high[2]; ++z) {
          const octomap::OcTreeKey key(static_cast<octomap::key_type>(x), static_cast<octomap::key_type>(y), static_cast<octomap::key_type>(z));
          const octomap::point3d c = tree.keyToCoord(key);
          const Vec3 p(c.x(), c.y(), c.z());
          if (inner.contains(T_bin_world * p)) visit(key, p);
        }
  }
};

OccupancyMap::OccupancyMap(geometry::Bin bin, OccupancyMapParams params) {
  OccupancyMapParams::schema().validate(params, "view_planning.");
  impl_ = std::make_unique<Impl>(std::move(bin), params);
}

OccupancyMap::~OccupancyMap() = default;
OccupancyMap::OccupancyMap(const OccupancyMap& other) : impl_(std::make_unique<Impl>(*other.impl_)) {}
OccupancyMap& OccupancyMap::operator=(const OccupancyMap& other) {
  if (this != &other) impl_ = std::make_unique<Impl>(*other.impl_);
  return *this;
}
OccupancyMap::OccupancyMap(OccupancyMap&&) noexcept = default;
OccupancyMap& OccupancyMap::operator=(OccupancyMap&&) noexcept = default;

const geometry::Bin& OccupancyMap::bin() const { return impl_->bin; }
double OccupancyMap::resolution() const { return impl_->params.resolution; }

std::optional<Vec3> OccupancyMap::kept_point(const Vec3& p_world) const {
  // Points on the bin's inner surfaces scatter to both sides of them (noise, rounding): those up
  // to kMargin behind the bottom or a wall are moved onto the inside, so that their rays still
  // mark free space. Points above the rim (objects sticking out) are kept up to 5 cm.
  constexpr double kMargin = 0.01, kInside = 1e-4, kAboveRim = 0.05;
  const auto& bin = impl_->bin;
  const Vec3 q = impl_->T_bin_world * p_world;
  const Vec3 half = bin.inner_size / 2;
  const double rim = bin.inner_size.z();
  const double out_xy = std::max(std::abs(q.x()) - half.x(), std::abs(q.y()) - half.y());
  if (!(q.z() >= -kMargin) || q.z() > rim + kAboveRim || out_xy > (q.z() < rim ? kMargin : 0.0)) return std::nullopt;
  const Vec3 low(-half.x() + kInside, -half.y() + kInside, kInside), high(half.x() - kInside, half.y() - kInside, rim + kAboveRim);
  return bin.T_world_bin * q.cwiseMax(low).cwiseMin(high);
}

void OccupancyMap::insert(const std::vector<Eigen::Vector3f>& points_world, const Vec3& sensor_origin) {
  if (!sensor_origin.allFinite()) throw InputError("parameter", "sensor_origin", "must be finite");
  octomap::Pointcloud cloud;
  for (const auto& p : points_world) {
    if (!p.allFinite()) continue;
    if (const auto r = kept_point(p.cast<double>()))
      cloud.push_back(static_cast<float>(r->x()), static_cast<float>(r->y()), static_cast<float>(r->z()));
  }
  impl_->tree.insertPointCloud(cloud, octomap::point3d(static_cast<float>(sensor_origin.x()), static_cast<float>(sensor_origin.y()),
                                                       static_cast<float>(sensor_origin.z())),
                               impl_->params.max_range, false, true);
}

// The tree's data without OctoMap's file header (whose reader prints to stderr); the
// resolution is the caller's to keep.
std::string OccupancyMap::to_bytes() const {
  std::ostringstream out;
  impl_->tree.writeData(out);
  return out.str();
}

namespace {

// Walks OctoMap's full tree data (per node its log-odds, a float, then a byte with a bit per
// child present, the children following depth-first) from `pos`; false when it ends early,
// holds a non-finite value or nests deeper than the tree. OctoMap's own reader checks none
// of this: past the end it recurses on indeterminate bytes, without a depth bound.
bool skip_octree_node(const std::string& bytes, std::size_t& pos, unsigned depth, unsigned tree_depth) {
  float log_odds = 0;
  if (depth > tree_depth || pos + sizeof(log_odds) + 1 > bytes.size()) return false;
  std::memcpy(&log_odds, bytes.data() + pos, sizeof(log_odds));
  const auto children = static_cast<unsigned char>(bytes[pos + sizeof(log_odds)]);
  pos += sizeof(log_odds) + 1;
  if (!std::isfinite(log_odds)) return false;
  for (unsigned child = 0; child < 8; ++child)
    if (((children >> child) & 1u) && !skip_octree_node(bytes, pos, depth + 1, tree_depth)) return false;
  return true;
}

}  // namespace

OccupancyMap OccupancyMap::from_bytes(geometry::Bin bin, OccupancyMapParams params, const std::string& bytes) {
  OccupancyMap map(std::move(bin), params);
  if (bytes.empty()) return map;
  std::size_t end = 0;
  if (!skip_octree_node(bytes, end, 0, map.impl_->tree.getTreeDepth()) || end != bytes.size())
    throw InputError("parameter", "occupancy", "is not an OctoMap's data (truncated, too deep, not finite or trailing bytes)");
  std::istringstream in(bytes);
  map.impl_->tree.readData(in);
  if (in.fail() || in.peek() != std::char_traits<char>::eof())
    throw InputError("parameter", "occupancy", "is not an OctoMap's data");
  return map;
}

int OccupancyMap::observed(const std::vector<Vec3>& cells) const {
  return static_cast<int>(std::count_if(cells.begin(), cells.end(), [&](const Vec3& c) {
    return impl_->tree.search(c.x(), c.y(), c.z()) != nullptr;
  }));
}

void OccupancyMap::clear(const geometry::TriangleMesh& mesh) {
  auto& tree = impl_->tree;
  octomap::KeySet keys;
  for (const Vec3& p : mesh.surface_points(impl_->params.resolution / 2)) {  // every cell a triangle crosses
    octomap::OcTreeKey key;
    if (tree.coordToKeyChecked(p.x(), p.y(), p.z(), key)) keys.insert(key);
  }
  for (const auto& key : keys) tree.setNodeValue(key, tree.getClampingThresMinLog());
}

void OccupancyMap::set_occupied(const Vec3& p) { impl_->tree.updateNode(p.x(), p.y(), p.z(), true); }
void OccupancyMap::set_free(const Vec3& p) { impl_->tree.updateNode(p.x(), p.y(), p.z(), false); }

std::vector<Vec3> OccupancyMap::occupied_cells() const {
  std::vector<Vec3> cells;
  impl_->for_each_bin_cell([&](const octomap::OcTreeKey& key, const Vec3& p) {
    const octomap::OcTreeNode* node = impl_->tree.search(key);
    if (node && impl_->tree.isNodeOccupied(node)) cells.push_back(p);
  });
  return cells;
}

std::vector<Vec3> OccupancyMap::occluded_cells() const {
  std::vector<Vec3> cells;
  impl_->for_each_bin_cell([&](const octomap::OcTreeKey& key, const Vec3& p) {
    if (!impl_->tree.search(key)) cells.push_back(p);
  });
  return cells;
}

bool segment_hits_box(const Vec3& a, const Vec3& b, const geometry::Primitive& box) {
  const Pose T_box_world = box.T_parent_primitive.inverse();
  const Vec3 p = T_box_world * a, d = T_box_world.linear() * (b - a);
  double t0 = 1e-9, t1 = 1.0 - 1e-6;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-15) {
      if (std::abs(p[k]) > box.size[k]) return false;
      continue;
    }
    double near = (-box.size[k] - p[k]) / d[k], far = (box.size[k] - p[k]) / d[k];
    if (near > far) std::swap(near, far);
    t0 = std::max(t0, near);
    t1 = std::min(t1, far);
    if (t0 > t1) return false;
  }
  return true;
}

const ParamSchema<OccupancyMapParams>& OccupancyMapParams::schema() {
  static const auto schema = [] {
    ParamSchema<OccupancyMapParams> s;
    s.add("occupancy_resolution", &OccupancyMapParams::resolution, "[m] the occupancy map's cell (OctoMap)").within(0.002, 0.1);
    s.add("max_range", &OccupancyMapParams::max_range, "[m] rays longer than this are cut (OctoMap's maxrange)").above(0).code_only();
    return s;
  }();
  return schema;
}

}  // namespace binpick::planning
