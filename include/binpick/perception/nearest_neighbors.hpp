#pragma once
/// @file
/// Exact nearest-neighbour queries on a fixed 3D point set: a balanced kd-tree (median splits
/// along the widest extent, leaves of up to 128 points, the points stored in tree order) whose
/// nodes keep their points' bounding boxes, so a query far above a surface visits only the
/// leaves below it; built once, by several threads if asked. binpick has its own because
/// FLANN's single kd-tree builds on one thread (~75 ms over a 300k-point capture here):
/// Algorithm 1 on 300k x 300k points took 189 ms with FLANN and takes 88 ms with this tree
/// (2 threads, bench_incremental, which also compares the two on one thread). PCL's
/// algorithms use it through src/perception/neighbor_search.hpp, which also avoids the OpenMP
/// region FLANN's Index opens per query. Tested against FLANN and brute force
/// (tests/test_estimator.cpp).

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "binpick/error.hpp"
#include "binpick/point_access.hpp"

namespace binpick::perception {

/// Thread-safe after construction.
class NearestNeighbors {
 public:
  struct Hit {
    std::size_t index = 0;       ///< into the points given at construction
    float squared_distance = 0;  ///< [m^2]
    Eigen::Vector3f point = Eigen::Vector3f::Zero();
  };

  /// @param points any container of points PointAccess reads (binpick/point_access.hpp);
  ///        Hit::index is an index into it
  /// @param num_threads for the build (the tree is the same for any count); 0: all cores
  /// @throws InputError for an empty point set or a non-finite point
  template <class Points = std::vector<Eigen::Vector3f>, EnableIfPoints<Points> = 0>
  explicit NearestNeighbors(const Points& points, int num_threads = 1);

  /// The nearest point to p; of equally near points, the lowest index (as a brute force).
  /// Only points within max_distance [m] are searched (much faster for a small bound): when
  /// there is none, the Hit has index size() and an infinite squared_distance.
  Hit nearest(const Eigen::Vector3f& p, float max_distance = std::numeric_limits<float>::infinity()) const;
  /// The same Hit, found faster from a guess near p (a Hit of this tree, e.g. the nearest
  /// point to a nearby query: ICP's previous correspondence); a guess with index size() is none.
  Hit nearest(const Eigen::Vector3f& p, const Hit& guess, float max_distance) const;
  /// Whether any point lies within `radius` [m] of p (stops at the first one found).
  bool any_within(const Eigen::Vector3f& p, float radius) const;
  /// Whether `accept` holds for any point inside `box`, given in the frame whose pose
  /// T_box_world maps world points into (bounds may be infinite: a column, a half space). Only
  /// the kd-tree's nodes that overlap the box are visited, so a query for a small region of a
  /// large set is fast. Points up to 10 um outside the box may be offered too (float rounding):
  /// `accept` makes the exact decision. Stops at the first accepted point.
  bool any_in_box(const Eigen::Affine3f& T_box_world, const Eigen::AlignedBox3f& box,
                  const std::function<bool(const Eigen::Vector3f&)>& accept) const;
  /// The bounding box of the points.
  Eigen::AlignedBox3f bounds() const { return {nodes_[0].low, nodes_[0].high}; }
  /// The k nearest points (fewer if there are fewer), nearest first, ties by index.
  std::vector<Hit> k_nearest(const Eigen::Vector3f& p, std::size_t k) const;
  /// The points within `radius` [m] of p: nearest first, ties by index, if `sorted`; else in
  /// the tree's order (the same for the same points).
  std::vector<Hit> within(const Eigen::Vector3f& p, float radius, bool sorted = true) const;

  std::size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    Eigen::Vector3f p;
    std::uint32_t index;
  };
  struct Node {
    Eigen::Vector3f low, high;         ///< bounding box of the node's entries [begin, end)
    std::uint32_t begin = 0, end = 0;
    std::uint32_t right = 0;           ///< the right child (the left one follows the node); 0: a leaf
  };
  void build_tree(int num_threads);  ///< checks entries_ and builds the tree over them
  void build(std::uint32_t node, std::uint32_t begin, std::uint32_t end, int parallel_depth);
  static float box_squared_distance(const Node& node, const Eigen::Vector3f& p) {
    return (node.low - p).cwiseMax(p - node.high).cwiseMax(0.0f).squaredNorm();
  }
  void search(std::uint32_t node, const Eigen::Vector3f& p, Hit& best) const;
  void search(std::uint32_t node, const Eigen::Vector3f& p, std::size_t k, std::vector<Hit>& best) const;
  void search(std::uint32_t node, const Eigen::Vector3f& p, float radius2, std::vector<Hit>& found) const;
  bool any(std::uint32_t node, const Eigen::Vector3f& p, float radius2) const;
  bool any_in_box(std::uint32_t node, const Eigen::Affine3f& T_box_world, const Eigen::Matrix3f& abs_rotation,
                  const Eigen::AlignedBox3f& box, const std::function<bool(const Eigen::Vector3f&)>& accept) const;

  std::vector<Entry> entries_;  ///< the points in tree order
  std::vector<Node> nodes_;     ///< pre-order; [0]: the root
  std::vector<float> coordinates_;  ///< entries_' x, then y, then z (size() + 3 each): nearest()'s leaf scans
};

template <class Points, EnableIfPoints<Points>>
NearestNeighbors::NearestNeighbors(const Points& points, int num_threads) {
  if (points.size() > std::numeric_limits<std::uint32_t>::max() / 2)
    throw InputError("parameter", "points", "too many points for a nearest-neighbour index");
  entries_.reserve(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) entries_.push_back({position_of(points[i]), static_cast<std::uint32_t>(i)});
  build_tree(num_threads);
}

extern template NearestNeighbors::NearestNeighbors(const std::vector<Eigen::Vector3f>&, int);

}  // namespace binpick::perception
