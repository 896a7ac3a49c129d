#pragma once
/// @file
/// How binpick's templated algorithms read a point: `PointAccess<P>::position(p)`, its
/// position [m] as an Eigen::Vector3f. The algorithms of the kd-tree (NearestNeighbors),
/// point-to-point ICP, Algorithm 1 (merge_unchanged_segments), ViewCoverage and the grip of a
/// grasp take any container of points (size(), operator[], value_type) for which it is defined:
///
/// - Eigen::Vector3f;
/// - any struct with arithmetic members x, y and z (PCL's point types, most robot software's
///   own), read as floats;
/// - anything else once you specialise it:
///
///       template <> struct binpick::PointAccess<MyPoint> {
///         static Eigen::Vector3f position(const MyPoint& p) { return {p.pos[0], p.pos[1], p.pos[2]}; }
///       };
///
/// They are instantiated for std::vector<Eigen::Vector3f> in the library; any other point type
/// is instantiated where it is used, from the headers.

#include <type_traits>
#include <utility>

#include <Eigen/Core>

namespace binpick {

template <class P, class = void>
struct PointAccess;  // undefined: not a point binpick knows how to read

template <>
struct PointAccess<Eigen::Vector3f> {
  static const Eigen::Vector3f& position(const Eigen::Vector3f& p) { return p; }
};

template <class P>
struct PointAccess<P, std::enable_if_t<std::is_arithmetic_v<decltype(std::declval<const P&>().x)> &&
                                       std::is_arithmetic_v<decltype(std::declval<const P&>().y)> &&
                                       std::is_arithmetic_v<decltype(std::declval<const P&>().z)>>> {
  static Eigen::Vector3f position(const P& p) {
    return {static_cast<float>(p.x), static_cast<float>(p.y), static_cast<float>(p.z)};
  }
};

/// The position [m] of a point of any type PointAccess knows.
template <class P>
decltype(auto) position_of(const P& p) {
  return PointAccess<P>::position(p);
}

namespace detail {
template <class P, class = void>
struct IsPoint : std::false_type {};
template <class P>
struct IsPoint<P, std::void_t<decltype(PointAccess<P>::position(std::declval<const P&>()))>> : std::true_type {};
}  // namespace detail

/// For templates over a container of points: `template <class Points, EnableIfPoints<Points> = 0>`.
template <class Points>
using EnableIfPoints = std::enable_if_t<detail::IsPoint<typename Points::value_type>::value, int>;

}  // namespace binpick
