#pragma once
/// @file
/// What binpick takes from an SRDF (MoveIt's semantic robot description) beside its URDF: the
/// link pairs never checked for collision (`disable_collisions`) and the named joint
/// configurations (`group_state`, usable as a cell's home).

#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "binpick/io/input_limits.hpp"
#include "binpick/robot/robot_model.hpp"

namespace binpick::robot {

struct Srdf {
  std::string robot;  ///< the <robot name>
  std::vector<std::pair<std::string, std::string>> disabled_collisions;
  /// group_state name -> joint -> value [rad] or [m], in file order of the joints' names
  std::map<std::string, std::map<std::string, double>> group_states;
};

/// @throws InputError for a missing or malformed file (naming the element), a disable_collisions
///         without both links, a group_state joint without a finite value
Srdf load_srdf(const std::filesystem::path& path, const io::InputLimits& limits = {});

/// `base` with the joints of the group state `state` set. Joint names may carry the SRDF's
/// robot name as a prefix ("baxter/left_s0", as some descriptions write them); values of mimic
/// joints are skipped (they follow the joint they mimic).
/// @throws InputError naming `source` for an unknown state, an unknown joint, or a value out
///         of its joint's limits
Eigen::VectorXd group_state_configuration(const RobotModel& robot, const Srdf& srdf, const std::string& state,
                                          const Eigen::VectorXd& base, const std::string& source);

}  // namespace binpick::robot
