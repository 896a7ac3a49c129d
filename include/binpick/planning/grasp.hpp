#pragma once
/// @file
/// Grasps of the object for the parallel gripper (paper Sec. 4.3: each object has a set of
/// grasp candidates): read from the cell, or generated from the mesh by antipodal sampling.

#include <cstdint>
#include <string>
#include <vector>

#include "binpick/geometry/gripper.hpp"
#include "binpick/geometry/triangle_mesh.hpp"
#include "binpick/types.hpp"

namespace binpick::planning {

/// One grasp in the object's frame. Tool frame as in geometry::GripperGeometry: the origin
/// between the fingertips, z the approach direction, x the closing direction.
struct Grasp {
  Pose T_object_tool = Pose::Identity();
  double opening = 0.0;        ///< [m] finger gap on approach
  double contact_depth = 0.0;  ///< [m] behind the fingertips, where the closing line meets the object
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
  int approaches = 8;             ///< approach directions tried around each closing axis
  double friction_cone_deg = 12;  ///< the far contact's normal within this of the closing axis
  double min_width = 0.003;       ///< [m] thinner contacts are not grasped
  double opening_margin = 0.02;   ///< [m] opening = contact width + this (capped at the gripper's)
  double depth = 0.012;           ///< [m] how far the fingertips reach past the contacts
  double min_separation = 0.01;   ///< [m] grasps closer than this with similar axes are one
  int max_grasps = 24;
  std::uint64_t seed = 1;
};

/// Antipodal grasps of a closed mesh (object frame): a sampled surface point and the point
/// where the ray into the object along its inward normal leaves it for the last time (a tube
/// is grasped across its outside), when the normal there is
/// within the friction cone of the closing axis and the width fits the gripper; approaches
/// around the axis whose open fingers and palm stay clear of the object. Best contacts
/// first, nearly equal grasps dropped, at most max_grasps. Same seed, same grasps.
/// @throws InputError for an empty mesh or bad parameters
std::vector<Grasp> antipodal_grasps(const geometry::TriangleMesh& mesh, const geometry::GripperGeometry& gripper,
                                    const AntipodalParams& params = {});

/// True when a point (tool frame) lies in an open finger, in the path of a finger's approach
/// (in front of it along z), or behind the fingertips within the palm's footprint.
bool blocks_gripper(const Vec3& p_tool, const geometry::GripperGeometry& gripper, double opening, double margin = 0.0);

}  // namespace binpick::planning
