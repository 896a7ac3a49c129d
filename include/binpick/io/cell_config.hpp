#pragma once
/// @file
/// The cell configuration (YAML): bin, table, sensor, object, robot, gripper; the blocks of the
/// layers above through sections. Documented field by field in docs/cell.md.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "binpick/geometry/camera.hpp"
#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/fixed_frame.hpp"
#include "binpick/geometry/gripper.hpp"
#include "binpick/geometry/object_model.hpp"
#include "binpick/geometry/symmetry.hpp"
#include "binpick/io/input_limits.hpp"
#include "binpick/params.hpp"

namespace binpick::io {

/// The depth sensor: its model and where it is.
struct SensorConfig {
  std::string model = "kinect";  ///< geometry::sensor_models(): the profile the camera's fields start from
  geometry::DepthCameraParams camera;
  Pose T_world_camera = Pose::Identity();  ///< default capture pose (optical frame)
};

/// One grasp of the object, in its frame (paper Sec. 4.3's grasp candidates).
struct GraspConfig {
  Vec3 position = Vec3::Zero();  ///< [m] the tool origin: between the fingertips
  Vec3 approach = Vec3::UnitZ(); ///< the tool's z (unit)
  Vec3 closing = Vec3::UnitX();  ///< the tool's x (unit, perpendicular to approach)
  double opening = 0.05;         ///< [m] finger gap on approach
};

/// The parallel gripper (all optional in the file; these are the defaults).
struct GripperConfig {
  geometry::GripperGeometry geometry;
  double grip_force = 25.0;     ///< [N] per finger (simulated trials)
  double closing_speed = 0.1;   ///< [m/s] per finger, unloaded (simulated trials)
  /// The URDF's finger joints (prismatic or revolute; their mimic joints follow); empty:
  /// every movable joint hanging from the tool link's rigid body (robot::find_urdf_gripper).
  std::vector<std::string> finger_joints;
  /// The file gave finger dimensions (any of geometry::kGripperLengths): checked against the
  /// URDF's fingers where they exist.
  bool geometry_in_file = false;

  /// The lengths, grip_force and closing_speed (> 0); finger_joints is a list of names.
  static const ParamSchema<GripperConfig>& schema();
};

/// Which object the bin holds: a procedural part by name, or a mesh file.
struct ObjectConfig {
  std::string part;                       ///< geometry::part_names(); empty when `mesh` is set
  std::optional<std::uint64_t> seed;      ///< the part's dimensions drawn from this seed; none: nominal
  std::filesystem::path mesh;             ///< visual mesh file (absolute once loaded)
  std::filesystem::path collision_mesh;   ///< optional; several meshes in it = convex parts
  double scale = 1.0;                     ///< file units to metres (0.001 for millimetres)
  /// The symmetry group, overriding the one found from the mesh (`object.symmetries`).
  std::optional<geometry::Symmetries> symmetries;
  double density = 1200.0;                ///< [kg/m^3]
  /// The grasp set; empty: generated from the mesh by antipodal sampling.
  std::vector<GraspConfig> grasps;
};

/// The robot that carries the sensor (and the gripper): needed for view planning.
struct RobotConfig {
  std::filesystem::path urdf;                                   ///< absolute once loaded
  std::vector<std::pair<std::string, std::filesystem::path>> packages;  ///< package:// name -> folder (absolute)
  Pose T_world_base = Pose::Identity();                         ///< the URDF's root link in the world
  /// Frames the URDF lacks, added as it is read (`frames`: the camera's, the tool's)
  std::vector<geometry::FixedFrame> frames;
  std::string sensor_link;                                      ///< the depth camera's optical frame
  std::string tool_link;                                        ///< the gripper's tool frame
  std::vector<double> home_deg;                                 ///< [deg or m] start configuration; empty: zero
  std::filesystem::path srdf;                                   ///< optional (absolute once loaded): disabled pairs, group states
  std::string home;                                             ///< the SRDF's group state to start from (instead of home_deg)
  std::vector<std::pair<std::string, std::string>> disabled_collisions;  ///< in addition to the SRDF's
};

/// A block of the cell file whose fields belong to the layers above io (`recognition`,
/// `view_planning`, `grasp_selection`: pipeline::Cell binds them to the algorithms' Params).
/// Its fields, bound to the structs that hold them, come from their schemas (binpick/params.hpp).
struct CellSection {
  std::string key;
  std::vector<BoundParam> fields;
};

/// The blocks io reads through sections; without their section, a block is left unread.
inline const std::vector<std::string>& section_keys() {
  static const std::vector<std::string> keys{"recognition", "view_planning", "grasp_selection"};
  return keys;
}

struct CellConfig {
  std::filesystem::path source;  ///< the file it was read from (for messages)
  geometry::Table table;
  geometry::Bin bin;
  SensorConfig sensor;
  ObjectConfig object;
  std::optional<RobotConfig> robot;
  GripperConfig gripper;
  InputLimits limits;  ///< for the cell's meshes and the captures read for it
  /// The sections' fields the file sets, as "key.field" (`recognition.voxel_size`): a field
  /// the library derives (ParamInfo::derived) is overridden only where the file sets it.
  std::set<std::string> given;
};

/// Current format_version of cell files.
constexpr int kCellFormatVersion = 1;

/// Reads and validates a cell file. Relative mesh paths are resolved against its folder.
/// `with_robot` false: the robot block is left out (a command that needs no robot: its URDF
/// need not be there). `sections`: the blocks of the layers above, read into the fields bound
/// (pipeline::load_cell gives them).
/// @throws InputError naming the file and the field for a missing file, malformed YAML,
///         an unknown or missing field, a non-finite or out-of-range value
CellConfig load_cell_config(const std::filesystem::path& path, bool with_robot = true,
                            const std::vector<CellSection>& sections = {});

/// Writes a cell file that load_cell_config() reads back to the same values (atomically),
/// with the sections' blocks (a derived field only where `cell.given` has it).
void save_cell_config(const CellConfig& cell, const std::filesystem::path& path, const std::vector<CellSection>& sections = {});

/// What save_cell_config() writes.
std::string cell_config_text(const CellConfig& cell, const std::vector<CellSection>& sections = {});

/// Builds the object model the cell names: the part, or the mesh (and its convex parts), with
/// its symmetry group: the cell's override, else found from the mesh (geometry::detect_symmetries).
/// Its `warnings`: a mesh that is not watertight, a concave single mesh that the physics takes
/// as its convex hull (no object.collision_mesh), a part outside 5 mm - 1 m across (units).
/// @throws InputError for an unreadable or empty mesh, or one over `limits`
geometry::ObjectModel load_object_model(const ObjectConfig& object, const InputLimits& limits = {});

}  // namespace binpick::io
