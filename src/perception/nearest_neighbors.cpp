#include "binpick/perception/nearest_neighbors.hpp"

#include <algorithm>
#include <limits>
#include <thread>

#include "../parallel.hpp"
#include "binpick/error.hpp"

namespace binpick::perception {
namespace {

constexpr std::uint32_t kLeafSize = 16;

// Nodes of the tree over n points: it depends on n only, so subtrees can be built apart.
std::uint32_t count_nodes(std::uint32_t n) { return n <= kLeafSize ? 1 : 1 + count_nodes(n / 2) + count_nodes(n - n / 2); }

}  // namespace

float NearestNeighbors::box_squared_distance(const Node& node, const Eigen::Vector3f& p) {
  return (node.low - p).cwiseMax(p - node.high).cwiseMax(0.0f).squaredNorm();
}

NearestNeighbors::NearestNeighbors(const std::vector<Eigen::Vector3f>& points, int num_threads) {
  if (points.empty()) throw InputError("parameter", "points", "a nearest-neighbour index needs points");
  if (points.size() > std::numeric_limits<std::uint32_t>::max() / 2)
    throw InputError("parameter", "points", "too many points for a nearest-neighbour index");
  entries_.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) throw InputError("parameter", "points", "a nearest-neighbour index needs finite points");
    entries_.push_back({points[i], static_cast<std::uint32_t>(i)});
  }
  const auto n = static_cast<std::uint32_t>(points.size());
  nodes_.resize(count_nodes(n));
  int depth = 0;  // subtrees below this depth are built by threads of their own
  while ((1 << depth) < std::min(detail::resolve_threads(num_threads), 64)) ++depth;
  build(0, 0, n, depth);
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
    for (std::uint32_t k = n.begin; k < n.end; ++k) {
      const float d2 = (entries_[k].p - p).squaredNorm();
      if (d2 < best.squared_distance || (d2 == best.squared_distance && entries_[k].index < best.index))
        best = {entries_[k].index, d2, entries_[k].p};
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

NearestNeighbors::Hit NearestNeighbors::nearest(const Eigen::Vector3f& p) const {
  Hit best{std::numeric_limits<std::size_t>::max(), std::numeric_limits<float>::infinity(), p};
  search(0, p, best);
  return best;
}

}  // namespace binpick::perception
