#pragma once
/// @file
/// Drags: what a cell does when no grasp reaches a part because it lies against the bin's
/// walls (the palm and the wrist would go into them). The closed fingers' pads press on the
/// part's top and pull it towards the bin's centre, then the bin is seen again.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "binpick/types.hpp"

namespace binpick::planning {

struct DragParams {
  /// [m] a wall this close to an object's surface holds it; default: a palm half-width (the
  /// gripper's max_opening / 2 + finger_thickness), as for wall_grasps()
  double near_distance = 0;
  double clearance = 0.015;     ///< [m] the drag ends when the part is this much further from every such wall
  double min_distance = 0.02;   ///< [m] shortest drag
  double max_distance = 0.10;   ///< [m] longest drag
  /// [m] the deepest the pads press into the part's top (force control may stop them higher),
  /// at most down to the selector's bottom clearance above the bin bottom (a washer lying
  /// flat: 1.5 mm)
  double press_depth = 0.006;
  double flat_band = 0.002;     ///< [m] the part's points under the pads this far below the pressed one support them
  int press_points = 3;         ///< best supported places tried for the pads
  int yaws = 12;                ///< wrist turns about the vertical tried (evenly over a turn) ...
  /// [deg] ... at each tilt of the tool leaning away from the walls, from 0 up to the
  /// selector's max_approach_deg in these steps, and at that limit (the least lean first)
  double tilt_step_deg = 10;
};

struct DragPlan {
  int object_id = -1;                   ///< -1: no drag is feasible
  std::vector<Pose> T_world_tool_path;  ///< the pads pressed on the top, then where the drag ends (tool z straight down)
  std::vector<Eigen::VectorXd> q_path;  ///< the robot's configuration at each pose
  Vec3 direction = Vec3::Zero();        ///< unit, horizontal, world frame
  double distance = 0;                  ///< [m]
  std::string reason;                   ///< without a drag: why
  bool found() const { return object_id >= 0; }
};

}  // namespace binpick::planning
