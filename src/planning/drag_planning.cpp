// GraspSelector::plan_drag: the fallback for parts against the bin's walls.
#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "binpick/error.hpp"
#include "binpick/planning/grasp_selection.hpp"

namespace binpick::planning {

namespace {
constexpr double kClosed = 0.002;     // [m] the fingers' gap for the robot's collision check: closed, not touching
constexpr double kExplained = 0.005;  // [m] a scene point this close to the object's posed model is the object's

Vec3 flat(const Vec3& v) { return Vec3(v.x(), v.y(), 0); }

// Where the pads may press on an object (its surface points, z up): the points with nothing
// of the object over them within the pads' radius; of the well supported ones (the points
// under the pads within flat_band below: a flat, upward face), the nearest to the object's
// centre first, so that the pads' push holds the part down (pressed at its edge furthest
// from the walls, a flat part in a corner tipped up against them); each a pad's radius from
// those before, at most `count`.
std::vector<Vec3> press_points(const std::vector<Vec3>& points, double pad_radius, double flat_band, int count) {
  struct Scored {
    Vec3 point;
    int support;
  };
  std::vector<Scored> scored;
  const std::size_t stride = std::max<std::size_t>(1, points.size() / 400);
  for (std::size_t i = 0; i < points.size(); i += stride) {
    const Vec3& c = points[i];
    int support = 0;
    bool covered = false;
    for (const auto& q : points) {
      if (flat(q - c).norm() >= pad_radius) continue;
      if (q.z() > c.z() + 0.001) {
        covered = true;
        break;
      }
      support += q.z() >= c.z() - flat_band;
    }
    if (!covered) scored.push_back({c, support});
  }
  // Well supported (at least half the best), nearest the object's centre first.
  int best = 0;
  for (const auto& s : scored) best = std::max(best, s.support);
  Vec3 centre = Vec3::Zero();
  for (const auto& q : points) centre += q;
  centre /= static_cast<double>(points.size());
  std::stable_sort(scored.begin(), scored.end(), [&](const Scored& a, const Scored& b) {
    const bool good_a = 2 * a.support >= best, good_b = 2 * b.support >= best;
    return good_a != good_b ? good_a : flat(a.point - centre).norm() < flat(b.point - centre).norm();
  });
  std::vector<Vec3> out;
  for (const auto& s : scored) {
    if (static_cast<int>(out.size()) == count) break;
    if (std::none_of(out.begin(), out.end(), [&](const Vec3& o) { return flat(o - s.point).norm() < pad_radius; })) out.push_back(s.point);
  }
  return out;
}

// An object near a wall: its points in the bin frame and its gap to each wall.
struct WallContact {
  std::size_t object;
  std::array<double, 4> gap;
  std::vector<Vec3> points;
  double nearest() const { return *std::min_element(gap.begin(), gap.end()); }
};

// The objects closer than `near` to a wall, nearest first.
std::vector<WallContact> objects_against_walls(const std::vector<DetectedObject>& objects, const std::vector<Eigen::Vector3f>& model_points,
                                               const geometry::Bin& bin, double near) {
  const Pose T_bin_world = bin.T_world_bin.inverse();
  std::vector<WallContact> contacts;
  for (std::size_t o = 0; o < objects.size(); ++o) {
    WallContact contact{o, {1e18, 1e18, 1e18, 1e18}, {}};
    const Pose T_bin_object = T_bin_world * objects[o].T_world_object;
    for (const auto& m : model_points) {
      contact.points.push_back(T_bin_object * m.cast<double>());
      const auto g = bin.wall_gaps(contact.points.back());
      for (int w = 0; w < 4; ++w) contact.gap[w] = std::min(contact.gap[w], g[w]);
    }
    if (contact.nearest() < near) contacts.push_back(std::move(contact));
  }
  std::stable_sort(contacts.begin(), contacts.end(), [](const WallContact& a, const WallContact& b) { return a.nearest() < b.nearest(); });
  return contacts;
}

// The closed fingers press as one pad; a gripper that does not close further than a pad is
// thick (Baxter's: 16 mm apart) presses with one of its two, the tool moved aside along x.
struct PressingPad {
  double closed_gap = 0;  ///< [m] the fingers' gap while pressing
  double offset = 0;      ///< [m] the pressing pad's centre at -x of the tool
  double half_x = 0, half_y = 0, radius = 0;
};

PressingPad pressing_pad(const geometry::GripperGeometry& gripper) {
  PressingPad pad;
  pad.closed_gap = std::max(kClosed, gripper.min_opening);
  const bool one_pad = pad.closed_gap > gripper.finger_thickness;
  pad.offset = one_pad ? pad.closed_gap / 2 + gripper.finger_thickness / 2 : 0.0;
  pad.half_x = one_pad ? gripper.finger_thickness / 2 : gripper.finger_thickness;
  pad.half_y = gripper.finger_width / 2;
  pad.radius = std::hypot(pad.half_x, pad.half_y);
  return pad;
}

// The drag's direction, away from the walls that hold the object, and its length, enough to
// clear each of them; nullopt between two opposite walls.
std::optional<std::pair<Vec3, double>> drag_away(const WallContact& contact, double near, const DragParams& p) {
  Vec3 d = Vec3::Zero();
  for (int w = 0; w < 4; ++w)
    if (contact.gap[w] < near) d += geometry::Bin::wall_inward(w);
  if (d.norm() < 1e-9) return std::nullopt;
  d.normalize();
  double distance = p.min_distance;
  for (int w = 0; w < 4; ++w)
    if (contact.gap[w] < near) distance = std::max(distance, (near + p.clearance - contact.gap[w]) / d.dot(geometry::Bin::wall_inward(w)));
  return std::pair{d, std::min(distance, p.max_distance)};
}

// Covered: a scene point over the pads that the object itself does not explain.
bool covered(const Vec3& press, const std::vector<Vec3>& scene_bin, const std::vector<Vec3>& points, double pad_radius) {
  return std::any_of(scene_bin.begin(), scene_bin.end(), [&](const Vec3& q) {
    return q.z() > press.z() + kExplained && flat(q - press).norm() < pad_radius &&
           std::none_of(points.begin(), points.end(), [&](const Vec3& m) { return (m - q).norm() < kExplained; });
  });
}

// The tool pose (bin frame) that presses the pad `depth` into `press`, turned `yaw` about the
// vertical and tilted about `lean_axis`: tilted, the pad's lowest corner presses (level, its face).
Pose pressing_pose(const Vec3& press, double depth, double tilt_deg, double yaw, const Vec3& lean_axis, const PressingPad& pad) {
  Pose T_bin_tool = Pose::Identity();
  T_bin_tool.linear() = (Eigen::AngleAxisd(tilt_deg * M_PI / 180, lean_axis) * Eigen::AngleAxisd(yaw, Vec3::UnitZ()) *
                         Eigen::AngleAxisd(M_PI, Vec3::UnitX())).toRotationMatrix();
  const Vec3 centre(-pad.offset, 0, 0);
  Vec3 lowest = T_bin_tool.linear() * centre;
  if (tilt_deg != 0)
    for (double sx : {-1.0, 1.0})
      for (double sy : {-1.0, 1.0}) {
        const Vec3 corner = T_bin_tool.linear() * (centre + Vec3(sx * pad.half_x, sy * pad.half_y, 0));
        if (corner.z() < lowest.z()) lowest = corner;
      }
  T_bin_tool.translation() = press - depth * Vec3::UnitZ() - lowest;
  return T_bin_tool;
}

}  // namespace

DragPlan GraspSelector::plan_drag(const std::vector<DetectedObject>& objects, const std::vector<Eigen::Vector3f>& model_points,
                                  const std::vector<Eigen::Vector3f>& scene_world, const DragParams& p) const {
  if (!(p.near_distance >= 0) || !(p.clearance >= 0) || !(p.min_distance > 0) || !(p.max_distance >= p.min_distance) ||
      !(p.press_depth >= 0) || !(p.flat_band >= 0) || p.yaws < 1 || p.press_points < 1 || !(p.tilt_step_deg > 0))
    throw InputError("parameter", "drag",
                     "needs distances >= 0, 0 < min_distance <= max_distance, yaws and press_points >= 1, tilt_step_deg > 0");
  std::vector<double> tilts_deg;
  for (double t = 0; t < params_.max_approach_deg; t += p.tilt_step_deg) tilts_deg.push_back(t);
  tilts_deg.push_back(params_.max_approach_deg);
  const auto& gripper = volume_.gripper();
  const double near = p.near_distance > 0 ? p.near_distance : gripper.max_opening / 2 + gripper.finger_thickness;
  const auto contacts = objects_against_walls(objects, model_points, bin_, near);
  const Pose T_bin_world = bin_.T_world_bin.inverse();
  std::vector<Vec3> scene_bin;
  for (const auto& q : scene_world) scene_bin.push_back(T_bin_world * q.cast<double>());
  const PressingPad pad = pressing_pad(gripper);

  DragPlan plan;
  plan.reason = contacts.empty() ? "no object lies against a wall" : "";
  for (const auto& contact : contacts) {
    const auto away = drag_away(contact, near, p);
    if (!away) continue;  // between two opposite walls
    const auto& [d, distance] = *away;
    std::string why = "covered by another object";
    for (const Vec3& press : press_points(contact.points, pad.radius, p.flat_band, p.press_points)) {
      if (covered(press, scene_bin, contact.points, pad.radius)) continue;
      const double depth = std::min(p.press_depth, press.z() - params_.bottom_clearance);
      if (depth <= 0) continue;  // the pads would meet the bottom first
      // Tilted, the tool leans away from the walls: its z (the approach) goes down and towards them.
      const Vec3 lean_axis = Vec3::UnitZ().cross(d);  // turning about it by +t tips z towards -d
      for (double tilt_deg : tilts_deg) {
        for (int k = 0; k < p.yaws; ++k) {
          const Pose T_bin_start = pressing_pose(press, depth, tilt_deg, 2 * M_PI * k / p.yaws, lean_axis, pad);
          Pose T_bin_end = T_bin_start;
          T_bin_end.translation() += distance * d;
          const Pose start = bin_.T_world_bin * T_bin_start, end = bin_.T_world_bin * T_bin_end;
          const auto at_start = reach(start, pad.closed_gap, robot_.q_current, nullptr);
          const auto at_end = at_start.rejection == GraspRejection::None ? reach(end, pad.closed_gap, at_start.q, nullptr) : at_start;
          if (at_end.rejection != GraspRejection::None) {
            why = "every wrist turn is unreachable or collides (" + at_end.reason + ")";
            continue;
          }
          plan.object_id = objects[contact.object].id;
          plan.T_world_tool_path = {start, end};
          plan.q_path = {at_start.q, at_end.q};
          plan.direction = bin_.T_world_bin.linear() * d;
          plan.distance = distance;
          plan.reason.clear();
          return plan;
        }
      }
    }
    plan.reason += (plan.reason.empty() ? "" : "; ") + ("object " + std::to_string(objects[contact.object].id) + ": " + why);
  }
  return plan;
}

}  // namespace binpick::planning
