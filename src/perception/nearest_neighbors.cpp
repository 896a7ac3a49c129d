#include "binpick/perception/nearest_neighbors.hpp"

#include <algorithm>
#include <limits>
#include <thread>

#include "binpick/error.hpp"
#include "binpick/detail/parallel.hpp"

namespace binpick::perception {
namespace {

constexpr std::uint32_t kLeafSize = 128;

// Nodes of the tree over n points: it depends on n only, so subtrees can be built apart.
bool closer(const NearestNeighbors::Hit& a, const NearestNeighbors::Hit& b) {
  return a.squared_distance < b.squared_distance || (a.squared_distance == b.squared_distance && a.index < b.index);
}

std::uint32_t count_nodes(std::uint32_t n) { return n <= kLeafSize ? 1 : 1 + count_nodes(n / 2) + count_nodes(n - n / 2); }

}  // namespace


template NearestNeighbors::NearestNeighbors(const std::vector<Eigen::Vector3f>&, int);

void NearestNeighbors::build_tree(int num_threads) {
  if (entries_.empty()) throw InputError("parameter", "points", "a nearest-neighbour index needs points");
  for (const auto& e : entries_)
    if (!e.p.allFinite()) throw InputError("parameter", "points", "a nearest-neighbour index needs finite points");
  const auto n = static_cast<std::uint32_t>(entries_.size());
  nodes_.resize(count_nodes(n));
  int depth = 0;  // subtrees below this depth are built by threads of their own
  while ((1 << depth) < std::min(binpick::detail::resolve_threads(num_threads), 64)) ++depth;
  build(0, 0, n, depth);
  const std::size_t stride = static_cast<std::size_t>(n) + 3;
  coordinates_.assign(3 * stride, 0.0f);
  for (std::uint32_t k = 0; k < n; ++k)
    for (int c = 0; c < 3; ++c) coordinates_[static_cast<std::size_t>(c) * stride + k] = entries_[k].p[c];
}

void NearestNeighbors::build(std::uint32_t node, std::uint32_t begin, std::uint32_t end, int parallel_depth) {
  Node& current = nodes_[node];
  current.begin = begin;
  current.end = end;
  current.low = current.high = entries_[begin].p;
  for (std::uint32_t k = begin + 1; k < end; ++k) {
    current.low = current.low.cwiseMin(entries_[k].p);
    current.high = current.high.cwiseMax(entries_[k].p);
  }
  if (end - begin <= kLeafSize) return;
  int dim = 0;
  (current.high - current.low).maxCoeff(&dim);
  const std::uint32_t mid = begin + (end - begin) / 2;
  std::nth_element(entries_.begin() + begin, entries_.begin() + mid, entries_.begin() + end,
                   [dim](const Entry& a, const Entry& b) { return a.p[dim] < b.p[dim]; });
  current.right = node + 1 + count_nodes(mid - begin);
  if (parallel_depth > 0) {
    std::thread left([&] { build(node + 1, begin, mid, parallel_depth - 1); });
    build(current.right, mid, end, parallel_depth - 1);
    left.join();
  } else {
    build(node + 1, begin, mid, 0);
    build(current.right, mid, end, 0);
  }
}

void NearestNeighbors::search(std::uint32_t node, const Eigen::Vector3f& p, Hit& best) const {
  const Node& n = nodes_[node];
  if (n.right == 0) {
    // The leaf's squared distances first, four at a time from its coordinates column by
    // column (Eigen's packets; the sum in squaredNorm()'s order, dx^2 + (dy^2 + dz^2), so the
    // distances are the same), then the scan for a nearer point only where there is one.
    const std::size_t stride = entries_.size() + 3;  // each column padded for the last chunk
    const float* x = coordinates_.data() + n.begin;
    const std::uint32_t count = n.end - n.begin;
    alignas(16) float d2[kLeafSize + 3];
    Eigen::Array4f nearest4 = Eigen::Array4f::Constant(std::numeric_limits<float>::infinity());
    for (std::uint32_t k = 0; k < count; k += 4) {
      const Eigen::Array4f dx = Eigen::Map<const Eigen::Array4f>(x + k) - p.x();
      const Eigen::Array4f dy = Eigen::Map<const Eigen::Array4f>(x + stride + k) - p.y();
      const Eigen::Array4f dz = Eigen::Map<const Eigen::Array4f>(x + 2 * stride + k) - p.z();
      Eigen::Array4f d = dx.square() + (dy.square() + dz.square());
      if (k + 4 > count) d.tail(k + 4 - count).setConstant(std::numeric_limits<float>::infinity());
      Eigen::Map<Eigen::Array4f, Eigen::Aligned16>(d2 + k) = d;
      nearest4 = nearest4.min(d);
    }
    const float nearest = nearest4.minCoeff();
    if (nearest > best.squared_distance) return;
    for (std::uint32_t k = 0; k < count; ++k) {
      const Entry& e = entries_[n.begin + k];
      if (d2[k] < best.squared_distance || (d2[k] == best.squared_distance && e.index < best.index)) best = {e.index, d2[k], e.p};
    }
    return;
  }
  // The nearer child first; a child whose box is farther than the best so far cannot hold a
  // nearer point (<=: it may hold an equally near one with a lower index).
  const std::uint32_t child[2] = {node + 1, n.right};
  const float d[2] = {box_squared_distance(nodes_[child[0]], p), box_squared_distance(nodes_[child[1]], p)};
  const int first = d[1] < d[0] ? 1 : 0;
  if (d[first] <= best.squared_distance) search(child[first], p, best);
  if (d[1 - first] <= best.squared_distance) search(child[1 - first], p, best);
}

// k nearest: `best` kept sorted, at most k long; a node is visited while it may hold a point
// closer than the k-th so far.
void NearestNeighbors::search(std::uint32_t node, const Eigen::Vector3f& p, std::size_t k, std::vector<Hit>& best) const {
  const Node& n = nodes_[node];
  if (n.right == 0) {
    for (std::uint32_t e = n.begin; e < n.end; ++e) {
      const Hit hit{entries_[e].index, (entries_[e].p - p).squaredNorm(), entries_[e].p};
      if (best.size() == k && !closer(hit, best.back())) continue;
      if (best.size() == k) best.pop_back();
      best.insert(std::upper_bound(best.begin(), best.end(), hit, closer), hit);
    }
    return;
  }
  const std::uint32_t child[2] = {node + 1, n.right};
  const float d[2] = {box_squared_distance(nodes_[child[0]], p), box_squared_distance(nodes_[child[1]], p)};
  const int first = d[1] < d[0] ? 1 : 0;
  for (int c : {first, 1 - first})
    if (best.size() < k || d[c] <= best.back().squared_distance) search(child[c], p, k, best);
}

void NearestNeighbors::search(std::uint32_t node, const Eigen::Vector3f& p, float radius2, std::vector<Hit>& found) const {
  const Node& n = nodes_[node];
  if (box_squared_distance(n, p) > radius2) return;
  if (n.right == 0) {
    for (std::uint32_t e = n.begin; e < n.end; ++e) {
      const float d2 = (entries_[e].p - p).squaredNorm();
      if (d2 <= radius2) found.push_back({entries_[e].index, d2, entries_[e].p});
    }
    return;
  }
  search(node + 1, p, radius2, found);
  search(n.right, p, radius2, found);
}

bool NearestNeighbors::any(std::uint32_t node, const Eigen::Vector3f& p, float radius2) const {
  const Node& n = nodes_[node];
  if (n.right == 0) {
    for (std::uint32_t e = n.begin; e < n.end; ++e)
      if ((entries_[e].p - p).squaredNorm() <= radius2) return true;
    return false;
  }
  // The nearer child first: a point within the radius is most likely there.
  const std::uint32_t child[2] = {node + 1, n.right};
  const float d[2] = {box_squared_distance(nodes_[child[0]], p), box_squared_distance(nodes_[child[1]], p)};
  const int first = d[1] < d[0] ? 1 : 0;
  return (d[first] <= radius2 && any(child[first], p, radius2)) || (d[1 - first] <= radius2 && any(child[1 - first], p, radius2));
}

bool NearestNeighbors::any_within(const Eigen::Vector3f& p, float radius) const { return any(0, p, radius * radius); }

bool NearestNeighbors::any_in_box(std::uint32_t node, const Eigen::Affine3f& T_box_world, const Eigen::Matrix3f& abs_rotation,
                                  const Eigen::AlignedBox3f& box, const std::function<bool(const Eigen::Vector3f&)>& accept) const {
  const Node& n = nodes_[node];
  // The node's box in the box frame, as the box around it there: kept when it overlaps.
  const Eigen::Vector3f centre = T_box_world * (0.5f * (n.low + n.high)), half = abs_rotation * (0.5f * (n.high - n.low));
  if (((centre - half).array() > box.max().array()).any() || ((centre + half).array() < box.min().array()).any()) return false;
  if (n.right == 0) {
    for (std::uint32_t e = n.begin; e < n.end; ++e)
      if (box.contains(T_box_world * entries_[e].p) && accept(entries_[e].p)) return true;
    return false;
  }
  return any_in_box(node + 1, T_box_world, abs_rotation, box, accept) || any_in_box(n.right, T_box_world, abs_rotation, box, accept);
}

bool NearestNeighbors::any_in_box(const Eigen::Affine3f& T_box_world, const Eigen::AlignedBox3f& box,
                                  const std::function<bool(const Eigen::Vector3f&)>& accept) const {
  constexpr float slack = 1e-5f;  // [m] beyond float rounding at a few metres
  const Eigen::AlignedBox3f widened(box.min().array() - slack, box.max().array() + slack);
  return any_in_box(0, T_box_world, T_box_world.linear().cwiseAbs(), widened, accept);
}

std::vector<NearestNeighbors::Hit> NearestNeighbors::k_nearest(const Eigen::Vector3f& p, std::size_t k) const {
  std::vector<Hit> best;
  if (k == 0) return best;
  best.reserve(std::min(k, entries_.size()) + 1);
  search(0, p, k, best);
  return best;
}

std::vector<NearestNeighbors::Hit> NearestNeighbors::within(const Eigen::Vector3f& p, float radius, bool sorted) const {
  std::vector<Hit> found;
  found.reserve(32);
  search(0, p, radius * radius, found);
  if (sorted) std::sort(found.begin(), found.end(), closer);
  return found;
}

NearestNeighbors::Hit NearestNeighbors::nearest(const Eigen::Vector3f& p, float max_distance) const {
  // The bound as the best so far: farther boxes are never visited.
  Hit best{entries_.size(), max_distance * max_distance, p};
  search(0, p, best);
  if (best.index == entries_.size()) best.squared_distance = std::numeric_limits<float>::infinity();
  return best;
}

NearestNeighbors::Hit NearestNeighbors::nearest(const Eigen::Vector3f& p, const Hit& guess, float max_distance) const {
  // The guess, when within the bound, as the best so far: search() then finds a nearer point
  // or an equally near one with a lower index, as from the bound alone.
  const float d2 = (guess.point - p).squaredNorm();
  if (guess.index >= entries_.size() || !(d2 <= max_distance * max_distance)) return nearest(p, max_distance);
  Hit best{guess.index, d2, guess.point};
  search(0, p, best);
  return best;
}

}  // namespace binpick::perception
