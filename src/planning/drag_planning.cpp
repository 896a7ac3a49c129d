// GraspSelector::plan_drag: the fallback for parts against the bin's walls.
#include <algorithm>
#include <cmath>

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
  const Pose T_bin_world = bin_.T_world_bin.inverse();

  // The objects against a wall, nearest first, each with its points in the bin frame and its
  // gap to each wall.
  struct Option {
    std::size_t object;
    std::array<double, 4> gap;
    std::vector<Vec3> points;
    double nearest() const { return *std::min_element(gap.begin(), gap.end()); }
  };
  std::vector<Option> options;
  for (std::size_t o = 0; o < objects.size(); ++o) {
    Option option{o, {1e18, 1e18, 1e18, 1e18}, {}};
    const Pose T_bin_object = T_bin_world * objects[o].T_world_object;
    for (const auto& m : model_points) {
      option.points.push_back(T_bin_object * m.cast<double>());
      const auto g = bin_.wall_gaps(option.points.back());
      for (int w = 0; w < 4; ++w) option.gap[w] = std::min(option.gap[w], g[w]);
    }
    if (option.nearest() < near) options.push_back(std::move(option));
  }
  std::stable_sort(options.begin(), options.end(), [](const Option& a, const Option& b) { return a.nearest() < b.nearest(); });
  std::vector<Vec3> scene_bin;
  for (const auto& q : scene_world) scene_bin.push_back(T_bin_world * q.cast<double>());
  // The closed fingers press as one pad; a gripper that does not close further than a pad is
  // thick (Baxter's: 16 mm apart) presses with one of its two, the tool moved aside along x.
  const double closed_gap = std::max(kClosed, gripper.min_opening);
  const bool one_pad = closed_gap > gripper.finger_thickness;
  const double pad_offset = one_pad ? closed_gap / 2 + gripper.finger_thickness / 2 : 0.0;  // the pressing pad's centre at -x
  const double pad_half_x = one_pad ? gripper.finger_thickness / 2 : gripper.finger_thickness;
  const double pad_radius = std::hypot(pad_half_x, gripper.finger_width / 2);

  DragPlan plan;
  plan.reason = options.empty() ? "no object lies against a wall" : "";
  for (const auto& option : options) {
    const auto& points = option.points;
    const auto& gap = option.gap;
    // Away from the walls that hold it, far enough to clear each of them.
    Vec3 d = Vec3::Zero();
    for (int w = 0; w < 4; ++w)
      if (gap[w] < near) d += geometry::Bin::wall_inward(w);
    if (d.norm() < 1e-9) continue;  // between two opposite walls
    d.normalize();
    double distance = p.min_distance;
    for (int w = 0; w < 4; ++w)
      if (gap[w] < near) distance = std::max(distance, (near + p.clearance - gap[w]) / d.dot(geometry::Bin::wall_inward(w)));
    distance = std::min(distance, p.max_distance);
    const auto presses = press_points(points, pad_radius, p.flat_band, p.press_points);
    std::string why = "covered by another object";
    for (const Vec3& press : presses) {
      // Covered: a scene point over the pads that the object itself does not explain.
      const bool covered = std::any_of(scene_bin.begin(), scene_bin.end(), [&](const Vec3& q) {
        return q.z() > press.z() + kExplained && flat(q - press).norm() < pad_radius &&
               std::none_of(points.begin(), points.end(), [&](const Vec3& m) { return (m - q).norm() < kExplained; });
      });
      if (covered) continue;
      const double depth = std::min(p.press_depth, press.z() - params_.bottom_clearance);
      if (depth <= 0) continue;  // the pads would meet the bottom first
      // Tilted, the tool leans away from the walls: its z (the approach) goes down and towards them.
      const Vec3 lean_axis = Vec3::UnitZ().cross(d);  // turning about it by +t tips z towards -d
      for (double tilt_deg : tilts_deg) {
        for (int k = 0; k < p.yaws; ++k) {
          Pose T_bin_start = Pose::Identity();
          T_bin_start.linear() = (Eigen::AngleAxisd(tilt_deg * M_PI / 180, lean_axis) * Eigen::AngleAxisd(2 * M_PI * k / p.yaws, Vec3::UnitZ()) *
                                  Eigen::AngleAxisd(M_PI, Vec3::UnitX())).toRotationMatrix();
          // Tilted, the lowest corner of the pressing pad presses (level, its face).
          const Vec3 pad = Vec3(-pad_offset, 0, 0);
          Vec3 lowest = T_bin_start.linear() * pad;
          if (tilt_deg != 0)
            for (double sx : {-1.0, 1.0})
              for (double sy : {-1.0, 1.0}) {
                const Vec3 corner = T_bin_start.linear() * (pad + Vec3(sx * pad_half_x, sy * gripper.finger_width / 2, 0));
                if (corner.z() < lowest.z()) lowest = corner;
              }
          T_bin_start.translation() = press - depth * Vec3::UnitZ() - lowest;
          Pose T_bin_end = T_bin_start;
          T_bin_end.translation() += distance * d;
          const Pose start = bin_.T_world_bin * T_bin_start, end = bin_.T_world_bin * T_bin_end;
          const auto at_start = reach(start, closed_gap, robot_.q_current, nullptr);
          const auto at_end = at_start.rejection == GraspRejection::None ? reach(end, closed_gap, at_start.q, nullptr) : at_start;
          if (at_end.rejection != GraspRejection::None) {
            why = "every wrist turn is unreachable or collides (" + at_end.reason + ")";
            continue;
          }
          plan.object_id = objects[option.object].id;
          plan.T_world_tool_path = {start, end};
          plan.q_path = {at_start.q, at_end.q};
          plan.direction = bin_.T_world_bin.linear() * d;
          plan.distance = distance;
          plan.reason.clear();
          return plan;
        }
      }
    }
    plan.reason += (plan.reason.empty() ? "" : "; ") + ("object " + std::to_string(objects[option.object].id) + ": " + why);
  }
  return plan;
}

}  // namespace binpick::planning
