#pragma once
/// @file
/// The cell configuration (YAML): bin, table, sensor and object. Documented field by field
/// in README.md ("Cell configuration").

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "binpick/geometry/camera.hpp"
#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/fixed_frame.hpp"
#include "binpick/geometry/gripper.hpp"
#include "binpick/geometry/object_model.hpp"
#include "binpick/geometry/symmetry.hpp"
#include "binpick/io/input_limits.hpp"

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
  /// The file gave finger dimensions (max_opening, finger_length, finger_width,
  /// finger_thickness): checked against the URDF's fingers where they exist.
  bool geometry_in_file = false;
};

/// How a grasp is chosen (paper Sec. 4.3's index function; all optional in the file).
struct GraspSelectionConfig {
  /// Without a model: "highest" (the paper's baseline) or "clear_fingers_first"
  /// (planning::ModelFreeRank)
  std::string without_model = "highest";
  double min_probability = 0.5;   ///< grasps predicted below this are not taken
  double max_approach_deg = 60;   ///< approaches further than this from straight down are not tried
  double weight_probability = 1.0;
  double weight_height = 0.5;     ///< the object's height in the pile (over the bin depth)
  double weight_verticality = 0.3;///< cos of the approach angle
  double weight_clearance = 0.2;  ///< 1 - the occupied fraction of the swept volume's cells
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

/// Recognition settings a cell may override (all optional in the file).
struct RecognitionConfig {
  std::string segmenter = "region_growing";  ///< "region_growing" (best on the parts zoo) or "euclidean" (the paper's)
  /// Pose hypotheses: "cvfh" (CVFH + CRH per segment, the paper's), "ppf" (point-pair
  /// features over the bin) or "cvfh+ppf" (both; best on the parts zoo)
  std::string hypotheses = "cvfh+ppf";
  /// [m] segmentation downsampling and Euclidean clustering distance; unset: derived from the
  /// object and the sensor (perception::scaled_to_object; 2 and 6 mm for parts of 6 cm and more)
  std::optional<double> voxel_size, cluster_tolerance;
  bool keep_flat_parts = true;          ///< perception::SegmentationParams::keep_flat_parts
  double min_inlier_ratio = 0.7;        ///< detection acceptance threshold
  double merge_min_distance = 0.006;    ///< [m] Algorithm 1's MinDistance (incremental steps)
  double merge_threshold = 0.2;         ///< Algorithm 1's Threshold on far/near
  double reuse_fraction = 0.8;          ///< segment points on a previous pose needed to reuse it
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

/// View planning settings (paper Sec. 3; all optional in the file).
struct ViewPlanningConfig {
  int faces = 20;                                   ///< 4, 6, 8, 12 or 20
  std::vector<double> distances{0.55, 0.65, 0.75};  ///< [m] from the bin bottom's centre
  std::vector<double> rolls_deg{0.0};
  int neighbours = 0;                               ///< extra directions around each face normal
  double neighbour_deg = 12;                        ///< [deg] their tilt from it
  double min_object_share = 0;                      ///< later views keep this share of the recognized objects in view
  double switch_gain = 0.2;                         ///< later views leave the sensor pose for more than (1 + this) x its reveal ...
  int switch_cells = 5;                             ///< ... plus this many cells
  double min_height = 0.05;                         ///< [m] above the bin bottom
  double occupancy_resolution = 0.01;               ///< [m] OccupancyMap cell
};

struct CellConfig {
  std::filesystem::path source;  ///< the file it was read from (for messages)
  geometry::Table table;
  geometry::Bin bin;
  SensorConfig sensor;
  ObjectConfig object;
  RecognitionConfig recognition;
  std::optional<RobotConfig> robot;
  ViewPlanningConfig view_planning;
  GripperConfig gripper;
  GraspSelectionConfig grasp_selection;
  InputLimits limits;  ///< for the cell's meshes and the captures read for it
};

/// Current format_version of cell files.
constexpr int kCellFormatVersion = 1;

/// Reads and validates a cell file. Relative mesh paths are resolved against its folder.
/// `with_robot` false: the robot block is left out (a command that needs no robot: its URDF
/// need not be there).
/// @throws InputError naming the file and the field for a missing file, malformed YAML,
///         an unknown or missing field, a non-finite or out-of-range value
CellConfig load_cell_config(const std::filesystem::path& path, bool with_robot = true);

/// Writes a cell file that load_cell_config() reads back to the same values (atomically).
void save_cell_config(const CellConfig& cell, const std::filesystem::path& path);

/// Builds the object model the cell names: the part, or the mesh (and its convex parts), with
/// its symmetry group: the cell's override, else found from the mesh (geometry::detect_symmetries).
/// Its `warnings`: a mesh that is not watertight, a concave single mesh that the physics takes
/// as its convex hull (no object.collision_mesh), a part outside 5 mm - 1 m across (units).
/// @throws InputError for an unreadable or empty mesh, or one over `limits`
geometry::ObjectModel load_object_model(const ObjectConfig& object, const InputLimits& limits = {});

}  // namespace binpick::io
