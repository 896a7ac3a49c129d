#pragma once
/// @file
/// Grasps of the object for the parallel gripper (paper Sec. 4.3: each object has a set of
/// grasp candidates): read from the cell, or generated from the mesh by antipodal sampling.

#include <cstdint>
#include <string>
#include <vector>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/gripper.hpp"
#include "binpick/geometry/triangle_mesh.hpp"
#include "binpick/perception/nearest_neighbors.hpp"
#include "binpick/types.hpp"

namespace binpick::planning {

/// One grasp in the object's frame. Tool frame as in geometry::GripperGeometry: the origin
/// between the fingertips, z the approach direction, x the closing direction.
struct Grasp {
  Pose T_object_tool = Pose::Identity();
  double opening = 0.0;        ///< [m] finger gap on approach
  double contact_depth = 0.0;  ///< [m] behind the fingertips, where the closing line meets the object
  /// [0, 1] how far inside the friction cone both contact normals are: 1 - (the larger angle
  /// of a contact normal to the closing line) / (the cone's half angle). Grasps given in a cell
  /// file are taken as 1.
  double contact_quality = 1.0;
};

/// The tool pose from a position, an approach and a closing direction (object frame).
/// @throws InputError (naming `where`) for non-finite values, zero vectors, or directions more
///         than 0.5 degree from perpendicular
Pose tool_pose(const Vec3& position, const Vec3& approach, const Vec3& closing, const std::string& where);

/// @throws InputError (naming `where`) for an opening that is not in (0, gripper.max_opening]
///         or a tool pose whose rotation is not orthonormal
void validate_grasps(const std::vector<Grasp>& grasps, const geometry::GripperGeometry& gripper, const std::string& where);

struct AntipodalParams {
  int samples = 600;              ///< surface points tried (area-weighted, seeded)
  int approaches = 8;             ///< approach directions tried around each closing line ...
  int approaches_kept = 2;        ///< ... of which at most this many clear ones are kept, far apart
  double friction_cone_deg = 12;  ///< both contact normals within this of the closing line
  /// Closing lines are drawn within this of the sampled point's inward normal, so that a grasp
  /// may close at a slant (away from a wall, say); the quality tells the cost.
  double max_tilt_deg = 8;
  double min_width = 0.001;       ///< [m] thinner contacts are not grasped
  double opening_margin = 0.02;   ///< [m] opening = contact width + this (capped at the gripper's) ...
  double min_margin = 0.006;      ///< [m] ... or, for a pinch, what the cavity behind the wall allows, at least this
  double depth = 0.012;           ///< [m] how far the fingertips reach past the contacts
  double min_separation = 0.01;   ///< [m] contact lines closer than this with similar directions are one
  int max_grasps = 32;
  std::uint64_t seed = 1;
  /// Non-zero (unit, object frame): only closing lines within max_wall_angle_deg of parallel
  /// to a wall with this normal are drawn (wall_grasps()).
  Vec3 wall_normal = Vec3::Zero();
  double max_wall_angle_deg = 25;
};

/// Antipodal grasps of a closed mesh (object frame). From a sampled surface point, a closing
/// line into the object (its inward normal; every other one tilted by up to max_tilt_deg) and two far
/// contacts on it: where it first leaves the object (a pinch across one wall, rim or flange,
/// with a finger in the cavity behind it) and where it leaves it for the last time (across
/// the whole part). A contact pair is kept when both contact normals lie in the friction cone
/// and the width fits the gripper; around the line, approaches whose open fingers and palm
/// stay clear of the object. Contact pairs best quality first within each closing direction
/// (20 degrees), the directions in turn, nearly equal pairs dropped, up to approaches_kept
/// approaches each, at most max_grasps. Same seed, same grasps. (GraspSampler::antipodal for
/// many calls on one mesh.)
/// @throws InputError for an empty mesh or bad parameters
std::vector<Grasp> antipodal_grasps(const geometry::TriangleMesh& mesh, const geometry::GripperGeometry& gripper,
                                    const AntipodalParams& params = {});

struct WallGraspParams {
  /// [m] walls this close to the object's surface get grasps of their own; default: a palm
  /// half-width (the gripper's max_opening / 2 + finger_thickness), which is how far the palm
  /// reaches along the closing line from the grasp's centre.
  double near_distance = 0;
  int grasps_per_wall = 16;
  AntipodalParams antipodal;  ///< wall_normal and max_grasps are set per wall
};

/// Grasps for an object lying near the bin's walls (object frame). The palm reaches as far as
/// the opening along the closing line, so a grasp closing towards a wall the object touches
/// puts the palm into it. For each inner wall within near_distance of the object (at its pose
/// T_world_object), antipodal grasps whose closing lines run along that wall (within
/// max_wall_angle_deg); the grasp selection then tilts their approach away from the wall
/// (GraspSelectionParams::turns_deg turn about the closing line). Empty far from the walls.
/// Same pose and seed, same grasps. (GraspSampler::wall_grasps for many objects of one part.)
/// @throws InputError as antipodal_grasps()
std::vector<Grasp> wall_grasps(const geometry::TriangleMesh& mesh, const geometry::GripperGeometry& gripper, const geometry::Bin& bin,
                               const Pose& T_world_object, const WallGraspParams& params = {});

/// A closed mesh prepared for grasp sampling: its surface every 2 mm as a kd-tree, for the
/// gripper's clearance test, built once (16 ms for a 14 cm cup here) for the wall grasps of
/// every object at every step. Thread-safe.
class GraspSampler {
 public:
  /// @throws InputError for an empty mesh
  explicit GraspSampler(geometry::TriangleMesh mesh);
  /// antipodal_grasps() of the mesh.
  std::vector<Grasp> antipodal(const geometry::GripperGeometry& gripper, const AntipodalParams& params = {}) const;
  /// wall_grasps() of the mesh.
  std::vector<Grasp> wall_grasps(const geometry::GripperGeometry& gripper, const geometry::Bin& bin, const Pose& T_world_object,
                                 const WallGraspParams& params = {}) const;
  const geometry::TriangleMesh& mesh() const { return mesh_; }

 private:
  geometry::TriangleMesh mesh_;
  perception::NearestNeighbors surface_;  ///< mesh_.surface_points(0.002)
};

/// True when a point (tool frame) lies in an open finger or in the column it came down along
/// the approach (behind its tip), or behind the fingers within the palm's footprint. What lies
/// in front of the fingertips is never reached: a finger may end above a cup's bottom.
bool blocks_gripper(const Vec3& p_tool, const geometry::GripperGeometry& gripper, double opening, double margin = 0.0);

/// True when no point of `points` blocks the gripper opened to `opening` at T_frame_tool
/// (blocks_gripper with `margin`; the points and the pose in one frame). Only the kd-tree's
/// nodes near the fingers, their columns and the palm are visited.
bool gripper_clear(const Pose& T_frame_tool, const geometry::GripperGeometry& gripper, double opening,
                   const perception::NearestNeighbors& points, double margin = 0.0);

}  // namespace binpick::planning
