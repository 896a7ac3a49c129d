#include "binpick/geometry/gripper.hpp"

namespace binpick::geometry {

std::array<Primitive, 2> GripperGeometry::fingers(double opening) const {
  const Vec3 half(finger_thickness / 2, finger_width / 2, finger_length / 2);
  const double x = opening / 2 + finger_thickness / 2;
  return {Primitive::box(half, Pose(Eigen::Translation3d(-x, 0, -finger_length / 2))),
          Primitive::box(half, Pose(Eigen::Translation3d(x, 0, -finger_length / 2)))};
}

Primitive GripperGeometry::palm() const {
  return Primitive::box(Vec3(max_opening / 2 + finger_thickness, finger_width / 2, 0.01),
                        Pose(Eigen::Translation3d(0, 0, -finger_length - 0.01)));
}

const ParamSchema<GripperGeometry>& GripperGeometry::schema() {
  static const auto schema = [] {
    ParamSchema<GripperGeometry> s;
    for (const auto& [name, member, doc] : kGripperLengths) {
      auto& field = s.add(name, member, doc);
      if (member == &GripperGeometry::min_opening)
        field.at_least(0);
      else
        field.above(0);
    }
    return s;
  }();
  return schema;
}

}  // namespace binpick::geometry
