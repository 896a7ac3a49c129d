#include "binpick/planning/swept_volume.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "binpick/error.hpp"

namespace binpick::planning {

geometry::Primitive finger_swept_box(const geometry::GripperGeometry& gripper, double opening, int side) {
  const double outer = opening / 2 + gripper.finger_thickness;
  return geometry::Primitive::box(Vec3(outer / 2, gripper.finger_width / 2, gripper.finger_length / 2),
                                  Pose(Eigen::Translation3d(side * outer / 2, 0, -gripper.finger_length / 2)));
}

Grip grip_of(const perception::NearestNeighbors& target, const Vec3& centroid, const Pose& T_world_tool, double opening,
             const geometry::GripperGeometry& gripper, const Vec3& down) {
  Grip g;
  const Pose T_tool_world = T_world_tool.inverse();
  double depth_sum = 0;
  int between = 0;
  const auto half_opening = static_cast<float>(opening / 2), half_width = static_cast<float>(gripper.finger_width / 2);
  const Eigen::AlignedBox3f between_fingers(Eigen::Vector3f(-half_opening, -half_width, -std::numeric_limits<float>::infinity()),
                                            Eigen::Vector3f(half_opening, half_width, 0.0f));
  target.any_in_box(Eigen::Affine3f(T_tool_world.matrix().cast<float>()), between_fingers, [&](const Eigen::Vector3f& q) {
    const Vec3 p = T_tool_world * q.cast<double>();
    if (std::abs(p.x()) > opening / 2 || std::abs(p.y()) > gripper.finger_width / 2 || p.z() > 0) return false;
    g.pad_depth = std::max(g.pad_depth, std::min(-p.z(), gripper.finger_length));
    if (-p.z() <= gripper.finger_length) {  // not beyond the pads
      depth_sum += -p.z();
      ++between;
    }
    return false;  // every point between the fingers
  });
  // The closing line: the tool's x axis at the mean depth of the target between the fingers
  // (at the tips when nothing is between them).
  const Vec3 on_line = T_world_tool * Vec3(0, 0, between > 0 ? -depth_sum / between : 0.0);
  const Vec3 closing = T_world_tool.linear().col(0);
  g.gravity_arm = std::abs((centroid - on_line).cross(down.normalized()).dot(closing));
  return g;
}

SweptVolume::SweptVolume(geometry::GripperGeometry gripper, geometry::Bin bin, SweptVolumeParams params)
    : gripper_(gripper), bin_(std::move(bin)), params_(params) {
  constexpr int kMaxCells = 64;  // per axis (the default grid: 3 x 2 x 4)
  for (int n : {params_.cells_closing, params_.cells_width, params_.cells_length})
    if (n < 1 || n > kMaxCells) throw InputError("parameter", "swept_volume.cells", "grid sizes must be in [1, 64]");
  if (!(params_.saturation > 0) || !(params_.target_clearance >= 0) || !(params_.wall_scale > 0) || !(params_.size_scale > 0) ||
      !(params_.arm_scale > 0))
    throw InputError("parameter", "swept_volume", "saturation, wall_scale, size_scale and arm_scale must be > 0, target_clearance >= 0");
}

int SweptVolume::cell_count() const { return 2 * params_.cells_closing * params_.cells_width * params_.cells_length; }

int SweptVolume::feature_size() const { return cell_count() + 7; }

std::vector<bool> SweptVolume::target_points(const perception::NearestNeighbors& scene, const perception::NearestNeighbors& target) const {
  std::vector<bool> own(scene.size(), false);
  const Eigen::AlignedBox3f box = target.bounds();
  const auto clearance = static_cast<float>(params_.target_clearance);
  for (const auto& hit : scene.within(box.center(), box.diagonal().norm() / 2 + clearance, false))
    if (target.nearest(hit.point, clearance).squared_distance < clearance * clearance) own[hit.index] = true;
  return own;
}

GraspFeature SweptVolume::feature(const perception::NearestNeighbors& scene, const std::vector<bool>& is_target,
                                  const Pose& T_world_tool, double opening, const GraspTraits& traits) const {
  if (is_target.size() != scene.size())
    throw InputError("parameter", "is_target", "has " + std::to_string(is_target.size()) + " values for " + std::to_string(scene.size()) +
                                                   " scene points");
  const int nc = params_.cells_closing, nw = params_.cells_width, nl = params_.cells_length, cells = nc * nw * nl;
  std::vector<int> counts(static_cast<std::size_t>(2 * cells), 0);
  const Pose T_tool_world = T_world_tool.inverse();
  GraspFeature f;
  for (int s = 0; s < 2; ++s) {
    const int side = s == 0 ? -1 : 1;
    const auto box = finger_swept_box(gripper_, opening, side);
    const Vec3 centre = T_world_tool * box.T_parent_primitive.translation();
    const Vec3& half = box.size;
    for (const auto& hit : scene.within(centre.cast<float>(), static_cast<float>(half.norm()), false)) {
      const Vec3 p = T_tool_world * hit.point.cast<double>();
      // Box coordinates in [0, 1): closing from the open finger inwards, width, length from the tip.
      const double c = 1.0 - side * p.x() / (2 * half.x()), w = (p.y() + half.y()) / (2 * half.y()), l = -p.z() / (2 * half.z());
      if (c < 0 || c >= 1 || w < 0 || w >= 1 || l < 0 || l >= 1) continue;
      if (is_target[hit.index]) continue;
      const int cell = (static_cast<int>(c * nc) * nw + static_cast<int>(w * nw)) * nl + static_cast<int>(l * nl);
      ++counts[static_cast<std::size_t>(s * cells + cell)];
      ++f.points_in_volume;
    }
  }
  f.values.reserve(static_cast<std::size_t>(feature_size()));
  for (int n : counts) f.values.push_back(static_cast<float>(std::min(1.0, n / params_.saturation)));

  const Vec3 approach = T_world_tool.linear().col(2);
  const Vec3 down = -bin_.T_world_bin.linear().col(2);
  f.approach_angle = std::acos(std::clamp(approach.dot(down), -1.0, 1.0));
  const Vec3 q = bin_.T_world_bin.inverse() * T_world_tool.translation();
  f.wall_distance = std::max(0.0, std::min(bin_.inner_size.x() / 2 - std::abs(q.x()), bin_.inner_size.y() / 2 - std::abs(q.y())));
  f.values.push_back(static_cast<float>(f.approach_angle / M_PI));
  f.values.push_back(static_cast<float>(std::min(1.0, f.wall_distance / params_.wall_scale)));
  f.values.push_back(static_cast<float>(std::clamp(traits.contact_quality, 0.0, 1.0)));
  f.values.push_back(static_cast<float>(std::clamp(opening / gripper_.max_opening, 0.0, 1.0)));
  f.values.push_back(static_cast<float>(std::clamp(traits.object_size / params_.size_scale, 0.0, 1.0)));
  f.values.push_back(static_cast<float>(std::clamp(traits.grip.pad_depth / gripper_.finger_length, 0.0, 1.0)));
  f.values.push_back(static_cast<float>(std::clamp(traits.grip.gravity_arm / params_.arm_scale, 0.0, 1.0)));
  return f;
}

GraspFeature SweptVolume::half_turned(const GraspFeature& f) const {
  const int nc = params_.cells_closing, nw = params_.cells_width, nl = params_.cells_length, cells = nc * nw * nl;
  if (static_cast<int>(f.values.size()) != feature_size())
    throw InputError("parameter", "feature", "has " + std::to_string(f.values.size()) + " values, not " + std::to_string(feature_size()));
  GraspFeature out = f;
  for (int s = 0; s < 2; ++s)
    for (int c = 0; c < nc; ++c)
      for (int w = 0; w < nw; ++w)
        for (int l = 0; l < nl; ++l)
          out.values[static_cast<std::size_t>(s * cells + (c * nw + w) * nl + l)] =
              f.values[static_cast<std::size_t>((1 - s) * cells + (c * nw + (nw - 1 - w)) * nl + l)];
  return out;
}

}  // namespace binpick::planning
