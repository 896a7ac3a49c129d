#pragma once
/// @file
/// The size and shape of a point set: its principal axes, oriented extents, extreme points and
/// diameter.

#include <vector>

#include <Eigen/Core>

namespace binpick::geometry {

/// The centroid of a point set and the eigenvectors of its scatter matrix (columns, by
/// increasing variance; the identity for an empty set).
struct PrincipalAxes {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
};
PrincipalAxes principal_axes(const std::vector<Eigen::Vector3f>& points);

/// Extents of the oriented (PCA) bounding box of a point set, largest first.
Eigen::Vector3d oriented_extents(const std::vector<Eigen::Vector3f>& points);

/// The points of a set that are extreme along 128 directions over the half sphere (all points
/// of a set of up to 256): the diameter of the set is nearly that of these points, and the
/// extreme points of a union are among the extreme points of its parts.
std::vector<Eigen::Vector3f> extreme_points(const std::vector<Eigen::Vector3f>& points);

/// Largest distance between two points: exact up to 256 points, above that between the extreme
/// points: a lower bound within 1 % of the diameter (the directions are at most ~8 degrees
/// from the diameter's, and the extremes along it are at least cos 8 degrees of it apart).
double point_set_diameter(const std::vector<Eigen::Vector3f>& points);

}  // namespace binpick::geometry
