#include "binpick/geometry/primitive.hpp"

namespace binpick::geometry {

Primitive Primitive::box(const Vec3& half_extents, const Pose& T_parent_primitive) {
  return {Shape::Box, T_parent_primitive, half_extents, {}};
}
Primitive Primitive::cylinder(double radius, double half_length, const Pose& T_parent_primitive) {
  return {Shape::Cylinder, T_parent_primitive, Vec3(radius, half_length, 0.0), {}};
}
Primitive Primitive::capsule(double radius, double half_length, const Pose& T_parent_primitive) {
  return {Shape::Capsule, T_parent_primitive, Vec3(radius, half_length, 0.0), {}};
}
Primitive Primitive::sphere(double radius, const Pose& T_parent_primitive) {
  return {Shape::Sphere, T_parent_primitive, Vec3(radius, 0.0, 0.0), {}};
}
Primitive Primitive::convex_hull(std::vector<Vec3> vertices, const Pose& T_parent_primitive) {
  return {Shape::ConvexHull, T_parent_primitive, Vec3::Zero(), std::move(vertices)};
}

}  // namespace binpick::geometry
