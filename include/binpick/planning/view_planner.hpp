#pragma once
/// @file
/// ViewPlanner (paper Sec. 3): the wrist-mounted sensor's pose. Candidates lie on the face
/// normals of a regular polyhedron centred on the bin bottom's centre (and, beyond the paper,
/// a ring of directions tilted around each), at distances l1..lm, looking at the centre; they are kept if above the bin bottom, reachable (IK of the sensor
/// link) and collision-free (the arm against itself, the bin and the table). The first trial
/// maximizes the visible area of the bin bottom (walls occlude it; frustum and range limit
/// it), later trials the number of an OccupancyMap's occluded cells a capture from the view
/// would observe, predicted by rendering the scene model (RevealPredictor).

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/params.hpp"
#include "binpick/planning/reveal_prediction.hpp"
#include "binpick/geometry/camera.hpp"
#include "binpick/robot/robot_model.hpp"
#include "binpick/robot/urdf_gripper.hpp"
#include "binpick/types.hpp"

namespace binpick::planning {

class OccupancyMap;

/// Where the robot stands and which links matter.
struct RobotPlacement {
  robot::RobotModel robot;
  Pose T_world_base = Pose::Identity();  ///< the URDF's root link in the world
  std::string sensor_link;               ///< the depth camera's optical frame (z forward, x right, y down)
  Eigen::VectorXd q_current;             ///< IK starts here and prefers solutions near it
  std::string tool_link;                 ///< the gripper's tool frame (z approach, x closing); may be empty
  std::optional<robot::UrdfGripper> gripper;  ///< the URDF's fingers below tool_link; none: fixed or absent
};

/// The cell as the robot's obstacles, in its root frame: the bin's bottom and walls
/// (bin_bottom, bin_wall_+x, ...) and the table.
std::vector<robot::Obstacle> cell_obstacles(const geometry::Bin& bin, const geometry::Table& table, const Pose& T_world_base);

struct ViewPlannerParams {
  int faces = 20;                           ///< regular polyhedron: 4, 6, 8, 12 or 20 faces
  std::vector<double> distances{0.55, 0.65, 0.75};  ///< [m] l1..lm, from the bin bottom's centre
  std::vector<double> rolls_deg{0.0};       ///< [deg] extra rotations about the optical axis
  int neighbours = 0;                       ///< extra directions per face, tilted neighbour_deg from its normal
  double neighbour_deg = 12;                ///< [deg]
  /// Beyond the paper: poses given as candidates too (face -1, before the polyhedron's), under
  /// the same filters; the pipeline gives the cell's sensor pose, so that the view the cell was
  /// set up with competes, and wins the first trial's ties.
  std::vector<Pose> extra_views;            ///< T_world_camera each
  double min_height = 0.05;                 ///< [m] above the bin bottom (filter a)
  double bottom_cell = 0.01;                ///< [m] sampling of the bin bottom (first trial)
  /// Later trials: only candidates that would see at least this share of the recognized
  /// objects' surface cells the best one for it sees compete (what was recognized stays in
  /// view); 0: every kept candidate.
  double min_object_share = 0;
  /// Later trials, beyond the paper: a candidate replaces the best extra view (the cell's
  /// sensor pose) only if predicted to reveal more than (1 + switch_gain) times its occluded
  /// cells plus switch_cells: a margin for the prediction's error (about 0.2 of the count with
  /// the sensor's noise, tests/test_reveal_prediction.cpp) and a few cells not worth a move
  /// off the pose the cell was set up with. 0 and 0: the most revealing candidate always.
  double switch_gain = 0.2;
  int switch_cells = 5;
  /// Fewer random starts than a grasp's IK: of many candidates, one missed costs little (as
  /// many of the default cell's are kept with 4 to 24 starts); each candidate after a kept one
  /// on its face starts warm from its solution.
  robot::IkParams ik{8};
  int num_threads = 2;                      ///< 0: all cores; the plan does not depend on it

  /// The cell file's fields of it (`view_planning`).
  static const ParamSchema<ViewPlannerParams>& schema();
};

enum class Rejection { None, BelowBottom, Unreachable, Collision };
std::string to_string(Rejection r);

struct ViewCandidate {
  int face = 0;         ///< -1: one of ViewPlannerParams::extra_views
  int neighbour = 0;    ///< 0: the face normal; k >= 1: the k-th direction tilted around it (extra views: the index)
  double distance = 0;  ///< [m] from the bin bottom's centre
  double roll_deg = 0;
  Pose T_world_camera = Pose::Identity();
  Rejection rejection = Rejection::None;
  std::string reason;   ///< why rejected (e.g. the colliding links), empty if kept
  Eigen::VectorXd q;    ///< the arm configuration (kept candidates)
  double score = 0;     ///< first trial: visible bin-bottom area [m^2]; later: occluded cells revealed (predicted)
  double visible_bottom = 0;  ///< [m^2] visible bin-bottom area (kept candidates): breaks ties of later trials
  int object_cells = 0;       ///< later trials: map cells of the recognized objects' surface it would see (predicted)
};

struct ViewPlan {
  std::vector<ViewCandidate> candidates;  ///< every candidate, in (face, neighbour, distance, roll) order
  int best = -1;                          ///< index of the chosen one; -1: none kept
  double bottom_area = 0;                 ///< [m^2] the whole bin bottom, for scale
  int occluded_cells = 0;                 ///< later trials: the map's occluded cells
  std::vector<Vec3> revealed_cells;       ///< later trials: those the chosen view is predicted to reveal (world)
  bool found() const { return best >= 0; }
};

/// The candidates' directions in the bin frame: the face normals of the regular polyhedron with
/// `faces` faces, turned so that the one nearest to straight up points straight up (a view
/// straight down into the bin is always a candidate).
/// @throws InputError for a face count other than 4, 6, 8, 12, 20
std::vector<Vec3> view_directions(int faces);

/// The camera orientation looking along `view` (unit, world frame) at a bin: the image's y
/// axis is the world "down" projected on the image plane (the image is upright), so x is
/// horizontal; straight down, x is the bin's x axis (the default sensor pose's convention).
/// `roll_deg` then turns the camera about its optical axis.
Mat3 look_rotation(const Vec3& view, const geometry::Bin& bin, double roll_deg = 0.0);

class ViewPlanner {
 public:
  /// Runs the filters (IK and collision of every candidate).
  /// @throws InputError for bad parameters, an unknown sensor link or a configuration of the wrong size
  ViewPlanner(RobotPlacement robot, geometry::Bin bin, geometry::Table table, geometry::DepthCameraParams camera,
              ViewPlannerParams params = {});

  /// The candidates' geometry only (no filters, no score).
  std::vector<ViewCandidate> candidates() const;

  /// First trial: the kept candidate that sees the most bin-bottom area.
  ViewPlan plan_first_trial() const;

  /// Later trials: the kept candidate predicted to reveal the most occluded cells of the map
  /// (RevealPredictor over the map and `objects_world`, the recognized objects' meshes in the
  /// world frame without the one about to be picked), among those that would see at least
  /// min_object_share of the objects' surface the best one for it sees; of equal ones, the one
  /// that sees the most bin bottom; the best extra view unless that one beats it by the switch
  /// margin.
  ViewPlan plan_later_trial(const OccupancyMap& map, const std::vector<geometry::TriangleMesh>& objects_world = {},
                            const RevealPredictionParams& prediction = {}) const;

  /// Visible area [m^2] of the bin bottom from T_world_camera (walls, frustum, range).
  double visible_bottom_area(const Pose& T_world_camera) const;

  const ViewPlannerParams& params() const { return params_; }
  const RobotPlacement& robot() const { return robot_; }

 private:
  /// candidates() with the filters applied and visible_bottom set.
  std::vector<ViewCandidate> filtered() const;
  /// The filtered candidates, then `score` of each kept one.
  ViewPlan filter_and_score(const std::function<double(const ViewCandidate&)>& score) const;

  RobotPlacement robot_;
  geometry::Bin bin_;
  geometry::Table table_;
  geometry::DepthCameraParams camera_;
  ViewPlannerParams params_;
  std::vector<robot::Obstacle> obstacles_;  ///< cell_obstacles()
  std::vector<int> moving_joints_;          ///< the sensor link's chain
  /// filtered(): the filters depend on the cell and the robot's configuration alone, not on
  /// the map, so they run once, at construction, for every plan after it.
  std::vector<ViewCandidate> filtered_;
};

}  // namespace binpick::planning
