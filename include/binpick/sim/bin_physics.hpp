#pragma once
/// @file
/// MuJoCo physics of the bin cell: dropping a pile, and picks by a two-finger gripper that
/// disturb the neighbours they touch (docs/architecture.md, "The simulated cell"). MuJoCo types stay in src/.

#include <cstdint>
#include <memory>
#include <vector>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/gripper.hpp"
#include "binpick/geometry/object_model.hpp"

namespace binpick::sim {

/// One object instance in the cell. Ids are stable: a removed object's id is never reused.
struct ObjectState {
  int id = 0;
  Pose T_world_object = Pose::Identity();
};

/// The simulated parallel gripper: its geometry (tool frame at the fingertips, z approach, x
/// closing) and how it moves.
struct GripperParams : geometry::GripperGeometry {
  double grip_force = 25.0;       ///< [N] force limit of each finger
  double speed = 0.15;            ///< [m/s] approach and lift
  /// [m/s] how fast each finger's position target closes (a gripper's speed control). Real
  /// parallel grippers close at 0.02-0.15 m/s; a finger driven by its force limit alone reached
  /// 1.25 m/s and tunnelled over a thin edge (one 2 ms step took it further into a 4 mm plate
  /// than the plate is thick, and MuJoCo's box-box contact pushed it out over the top).
  double closing_speed = 0.1;
  double lift_height = 0.10;      ///< [m] lifted above the grasp
  double pad_friction = 1.2;      ///< sliding friction of the fingertips' rubber pads (drags)
};

struct PhysicsParams {
  double timestep = 0.002;            ///< [s]
  double friction = 0.7;              ///< sliding friction coefficient
  double rolling_friction = 0.001;    ///< [m] rolling resistance (torque / normal force)
  double rest_linear_speed = 0.002;   ///< [m/s] at rest: mean speed over a window below this ...
  double rest_angular_speed = 0.05;   ///< [rad/s] ... and mean rotation rate below this
  double rest_hold_time = 0.2;        ///< [s] the window; every object at rest over it = settled
  double max_settle_time = 6.0;       ///< [s] simulated time limit of one settling
  GripperParams gripper;
};

struct SettleResult {
  double sim_time = 0.0;  ///< [s] simulated
  bool at_rest = false;   ///< false: max_settle_time ran out first
};

struct DropResult {
  SettleResult settle;
  std::vector<int> escaped;  ///< ids that came to rest outside the bin and were removed
};

struct PickResult {
  int target_id = -1;
  bool held = false;              ///< the target was lifted, both fingers on it
  std::vector<int> touched;       ///< other objects the fingers touched
  Pose T_world_tool = Pose::Identity();  ///< the grasp: tool frame at the closing pose
  double opening = 0.0;           ///< [m] finger gap on approach
  SettleResult settle;            ///< the rest of the pile settling after the pick
};

struct PushResult {
  int target_id = -1;
  double moved = 0;          ///< [m] how far the target's origin moved (0 when it left the cell)
  bool blocked = false;      ///< a finger met more than the block force and the push stopped there
  std::vector<int> touched;  ///< objects the fingers touched, the target among them
  SettleResult settle;       ///< the pile settling after the gripper left
};

/// Simulated cell. Not thread-safe; one instance per thread.
class BinPhysics {
 public:
  /// @throws InputError when the object has no collision geometry
  BinPhysics(geometry::Bin bin, geometry::Table table, geometry::ObjectModel object, PhysicsParams params = {});
  ~BinPhysics();
  BinPhysics(const BinPhysics&) = delete;
  BinPhysics& operator=(const BinPhysics&) = delete;

  /// Loose capacity of the bin for this object (35 % of the bin volume by bounding boxes).
  int capacity() const;

  /// Replaces the contents by `count` objects (ids 0..count-1) released from seeded random
  /// poses above the bin, then steps until at rest. Same seed, same poses.
  /// @throws InputError when count is not in [1, capacity()]
  DropResult drop(int count, std::uint64_t seed);

  /// Replaces the contents by objects at the given poses (ids 0..n-1, e.g. a scene for a
  /// test) and steps until at rest.
  /// @throws InputError for a non-finite pose
  SettleResult place(const std::vector<Pose>& T_world_objects);

  /// Picks object `id` top-down: the gripper descends around its footprint (closing across
  /// its narrowest horizontal extent), closes with a force limit, lifts, and the object is
  /// taken out of the cell (also when it slipped: `held` tells). The rest then settles.
  /// @throws InputError for an id that is not in the cell
  PickResult pick(int id);

  /// A grasp trial (paper Sec. 4.3's learning labels): the gripper, opened to `opening`,
  /// comes along the tool's z axis from where its fingertips clear the bin's rim to
  /// T_world_tool, closes with the force limit, lifts lift_height straight up and holds.
  /// `held` (the label): the target rose by more than half the lift with both fingers on it.
  /// A held target leaves the cell; one that was not stays where the trial left it. The rest
  /// then settles. `touched`: the neighbours the fingers touched.
  /// @throws InputError for an id that is not in the cell or an opening out of (0, max_opening]
  PickResult grasp(int id, const Pose& T_world_tool, double opening);

  /// A push or drag (a fallback for a part no grasp reaches, e.g. against a wall): the gripper,
  /// fingers closed, comes along the first pose's z axis from above the rim to it, follows the
  /// path in straight lines at the gripper speed (stopping where a finger meets more than
  /// 100 N) and rises straight up out of the bin. A drag presses the fingertips' pads into the
  /// part's top under force control, as a cell does: stiff but along the vertical, the pads
  /// press down with 15 N, and the path is the deepest they go (a few millimetres into the
  /// part). The pile then settles; `moved` tells how far object `id` went.
  /// @throws InputError for an id that is not in the cell, a path of fewer than two poses or
  ///         a non-finite pose
  PushResult push(int id, const std::vector<Pose>& T_world_tool_path);

  /// The objects now in the cell, in id order.
  std::vector<ObjectState> objects() const;

  const geometry::ObjectModel& object_model() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::sim
