#pragma once
/// @file
/// A robot from its URDF (urdfdom): forward kinematics of every link, inverse kinematics of
/// any link on a KDL chain built from the urdfdom model (no kdl_parser: it pulls ROS), and
/// collision checks with FCL on the URDF's collision geometry (box, cylinder, sphere, mesh
/// through assimp), against itself and against the cell's obstacles (paper Sec. 3: sensor
/// poses the arm cannot reach or that collide are filtered out).

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "binpick/geometry/fixed_frame.hpp"
#include "binpick/geometry/primitive.hpp"
#include "binpick/io/input_limits.hpp"
#include "binpick/types.hpp"

namespace binpick::robot {

struct RobotModelParams {
  /// Where `package://NAME/...` URIs point: NAME -> folder. Other mesh paths are relative to
  /// the URDF file.
  std::map<std::string, std::filesystem::path> packages;
  /// Link pairs never checked against each other (an SRDF's disable_collisions). Links of one
  /// rigid body (joined by fixed joints) and of rigid bodies joined by one joint are never
  /// checked either.
  std::vector<std::pair<std::string, std::string>> disabled_collisions;
  io::InputLimits limits;  ///< for the URDF and its meshes
  /// Links added to the URDF as it is read, each on a fixed joint `NAME_joint`.
  std::vector<geometry::FixedFrame> extra_frames;  ///< frames the URDF lacks, fixed to its links
};

/// A movable joint (revolute, continuous or prismatic) of the configuration vector. A joint
/// with a URDF <mimic> is not in it: it follows the joint it mimics (value = multiplier x
/// that joint's + offset, through any chain of mimics), as a gripper's second finger does.
struct Joint {
  std::string name;
  double lower = 0, upper = 0;  ///< [rad] or [m]; continuous joints: [-2 pi, 2 pi]
  bool continuous = false;
  bool prismatic = false;
};

struct IkParams {
  int restarts = 24;                 ///< starts after the current configuration: random, from `seed`
  std::uint64_t seed = 1;
  int solutions = 4;                 ///< stop after this many distinct solutions; the nearest wins
  int max_iterations = 100;          ///< per start (KDL's Levenberg-Marquardt solver)
  double position_tolerance = 1e-5;  ///< [m]
  double rotation_tolerance = 1e-5;  ///< [rad]
};

struct IkResult {
  bool found = false;
  Eigen::VectorXd q;            ///< the whole configuration: joints off the chain as given
  double position_error = 0;    ///< [m] of the returned q (the best start's when not found)
  double rotation_error = 0;    ///< [rad]
  int starts = 0;               ///< starts tried
};

/// An obstacle of the cell, in the robot's root frame (Primitive: box, cylinder, sphere).
struct Obstacle {
  std::string name;
  geometry::Primitive shape;
};

struct CollisionReport {
  bool colliding = false;
  std::vector<std::pair<std::string, std::string>> pairs;  ///< link/link or link/obstacle, sorted
};

/// Immutable and thread-safe after loading; cheap to copy (shared state).
class RobotModel {
 public:
  /// @throws InputError for a URDF that does not parse, a mesh that is missing or unreadable,
  ///         a package not in the map, a disabled pair naming an unknown link, a mimic of no
  ///         movable joint, of a joint of the other kind (prismatic, revolute) or in a loop,
  ///         an extra frame whose name the URDF has or whose parent it lacks
  static RobotModel load(const std::filesystem::path& urdf, const RobotModelParams& params = {});

  const std::string& name() const;
  const std::string& root_link() const;
  const std::vector<std::string>& links() const;
  bool has_link(const std::string& link) const;
  /// The configuration's joints, in the URDF tree's depth-first order.
  const std::vector<Joint>& joints() const;
  /// The names of the mimic joints (not in the configuration).
  const std::vector<std::string>& mimic_joints() const;
  /// The link `link` hangs from; empty for the root.
  /// @throws InputError for an unknown link
  const std::string& parent_link(const std::string& link) const;
  /// Index into joints() of the joint that moves `link` against its parent: its own joint, or
  /// for a mimic joint the one it follows; -1 when it is fixed to its parent (or the root).
  int driving_joint(const std::string& link) const;
  /// The vertices of the link's collision geometry in its frame: box corners, 16 points on each
  /// rim of a cylinder, the 6 poles and 8 diagonal points of a sphere, a mesh's vertices.
  std::vector<Vec3> collision_vertices(const std::string& link) const;
  /// Zero, moved into the limits.
  Eigen::VectorXd home() const;
  /// Indices into joints() of the joints on the chain from the root to `link`.
  /// @throws InputError for an unknown link
  std::vector<int> chain_joints(const std::string& link) const;

  /// T_root_link at configuration q.
  /// @throws InputError for an unknown link or a configuration of the wrong size
  Pose forward(const std::string& link, const Eigen::VectorXd& q) const;

  /// A configuration that puts `link` at T_root_link, within the joint limits, moving only the
  /// joints on its chain: KDL's Levenberg-Marquardt solver from q_current, then from random
  /// starts; of the solutions found, the one nearest to q_current. found = false when none
  /// reaches the tolerances (unreachable, or out of the limits).
  /// @throws InputError for a chain through a mimic joint
  IkResult inverse(const std::string& link, const Pose& T_root_link, const Eigen::VectorXd& q_current,
                   const IkParams& params = {}) const;

  /// Self-collision of the links (see RobotModelParams) and collision with the obstacles; the
  /// root's rigid body (joined to the root by fixed joints) is not checked against obstacles,
  /// since it never moves (a base standing on the table touches it in every configuration).
  CollisionReport check_collision(const Eigen::VectorXd& q, const std::vector<Obstacle>& obstacles = {}) const;
  /// check_collision() of the links that move with the joints `moving` (indices into joints()):
  /// the pairs with at least one of them, and them against the obstacles. The rest of the robot
  /// stays where it is whatever these joints do (Baxter's other arm and head while one arm picks).
  CollisionReport check_collision(const Eigen::VectorXd& q, const std::vector<Obstacle>& obstacles,
                                  const std::vector<int>& moving) const;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
};

}  // namespace binpick::robot
