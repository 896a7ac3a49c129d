#pragma once
/// @file
/// A parallel gripper as its URDF describes it: the finger links below the tool link, the
/// joints that move them (prismatic fingers, revolute linkages, mimic joints), their opening
/// from forward kinematics, and the tool frame checked against them.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "binpick/geometry/gripper.hpp"
#include "binpick/robot/robot_model.hpp"

namespace binpick::robot {

struct UrdfGripperParams {
  /// The configuration's finger joints; empty: every movable joint that hangs from the tool
  /// link's rigid body and is not on the chain to it.
  std::vector<std::string> finger_joints;
  double tolerance = 0.004;  ///< [m] the tool origin's allowed offset from the fingertips' centre
  double max_axis_deg = 8;   ///< allowed angle between the tool's x and the closing line, z and the approach
};

struct UrdfGripper {
  std::vector<int> finger_joints;         ///< indices into RobotModel::joints()
  std::vector<double> q_open, q_closed;   ///< their values with the fingers fully open, fully closed
  std::vector<std::string> finger_links;  ///< every link the finger joints move (mimic ones too)
  std::vector<int> side;                  ///< per finger link: -1 on the tool's -x side, +1 on its +x side
  /// Each finger's bounding box in the tool frame, fully open (GripperGeometry's convention:
  /// the fingers span z in [-finger_length, 0]); the gap fully open and fully closed.
  geometry::GripperGeometry geometry;

  /// `q` with the finger joints set for a gap of `opening` (clamped to the geometry's
  /// [min_opening, max_opening]); the joints move together, linearly from open to closed.
  Eigen::VectorXd with_opening(const Eigen::VectorXd& q, double opening) const;
  /// The gap between the fingers' inner faces over their distal half at `q` [m], from
  /// forward kinematics.
  double opening(const RobotModel& robot, const std::string& tool_link, const Eigen::VectorXd& q) const;

  static constexpr int kGapSamples = 32;
  std::vector<double> gaps;  ///< the gap at kGapSamples + 1 even steps from open to closed
};

/// The gripper below `tool_link`; none when no movable joint hangs from the tool's rigid body
/// (fingers fixed to the hand, or no hand).
/// @throws InputError naming `source` and "robot.tool_link" when the tool frame does not match
///         the fingers (x along the closing line, z from the palm to the fingertips, the origin
///         between the fingertips), with the axes and the centre found; "gripper.finger_joints"
///         for a named joint that moves no finger below the tool
std::optional<UrdfGripper> find_urdf_gripper(const RobotModel& robot, const std::string& tool_link,
                                             const UrdfGripperParams& params, const std::string& source);

}  // namespace binpick::robot
