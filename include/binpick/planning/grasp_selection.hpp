#pragma once
/// @file
/// Grasp choice (paper Sec. 4.3): for each detected object and each of its grasps, the grasp
/// in the world, its swept-volume feature and the discriminator's success probability, IK
/// reachability of the tool link and collision of the arm and the open gripper with the bin,
/// the table and itself; among the grasps predicted to succeed, the one with the highest
/// index (a documented weighted sum). Without a discriminator, the baseline: the highest
/// object's first feasible grasp.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/params.hpp"
#include "binpick/planning/drag.hpp"
#include "binpick/planning/grasp.hpp"
#include "binpick/planning/swept_volume.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"
#include "binpick/planning/view_planner.hpp"

namespace binpick::planning {

struct DetectedObject {
  DetectedObject() = default;
  DetectedObject(int object_id, const Pose& T_world, std::vector<Grasp> own = {}, std::vector<Pose> alternative_poses = {})
      : id(object_id), T_world_object(T_world), own_grasps(std::move(own)), alternatives(std::move(alternative_poses)) {}
  int id = 0;
  Pose T_world_object = Pose::Identity();
  /// Grasps of this object alone (e.g. wall_grasps() at its pose), tried after the shared
  /// set: grasp index grasps.size() + k is own_grasps[k].
  std::vector<Grasp> own_grasps;
  /// The other poses an ambiguous detection may be in (perception::Detection::alternatives):
  /// grasps that hold the object in every one of them are preferred.
  std::vector<Pose> alternatives;
};

/// How grasps are ranked without a discriminator.
enum class ModelFreeRank {
  Highest,            ///< the paper's baseline: the highest object's grasps first
  ClearFingersFirst,  ///< grasps whose fingers sweep no point of another object first, then the highest
};

struct GraspSelectionParams {
  ModelFreeRank without_model = ModelFreeRank::Highest;
  double min_probability = 0.5;     ///< grasps predicted below this are not taken
  double max_approach_deg = 60;     ///< approaches further from straight down are not tried
  double weight_probability = 1.0;  ///< index = w_p p + w_h height + w_v cos(approach) + w_c clearance
  double weight_height = 0.5;       ///< height: the object's top over the bin depth, in [0, 1]
  double weight_verticality = 0.3;
  double weight_clearance = 0.2;    ///< clearance: 1 - the occupied fraction of the swept cells
  /// Turn each grasp about its closing line towards straight down (a parallel gripper may
  /// approach a contact pair from any side), where the fingers stay clear of the object.
  bool turn_towards_down = true;
  /// Each grasp is also tried turned by these [deg] about its closing line from the most
  /// vertical turn (away from a wall, say), where the fingers stay clear of the object.
  std::vector<double> turns_deg{0, 30, -30};
  double bottom_clearance = 0.001;  ///< [m] fingertips stay this far above the bin bottom by backing
                                    ///< the grasp off along its approach, as long as its contacts
                                    ///< stay behind the tips and ...
  double min_pad_overlap = 0.001;   ///< [m] ... the object between the fingers reaches this far behind them
  double max_backoff = 0.01;        ///< [m] the limit for grasps without a contact depth (from the cell)
  robot::IkParams ik{8, 1, 2, 100, 1e-5, 1e-5};  ///< fewer restarts than view planning: many grasps are out of reach
  int check_batch = 4;              ///< IK and collision run on this many ranked grasps at a time
  int num_threads = 2;              ///< 0: all cores; the choice does not depend on it

  /// The cell file's fields of it (`grasp_selection`).
  static const ParamSchema<GraspSelectionParams>& schema();
};

/// The index function that ranks the grasps predicted to succeed (paper Sec. 4.3: the
/// discriminator's probability p weighed against the picking order): w_p max(0, p) +
/// w_h height + w_v cos(approach angle) + w_c clearance, all terms in [0, 1].
inline double grasp_index(const GraspSelectionParams& params, double probability, double height, double approach_angle,
                          double clearance) {
  return params.weight_probability * std::max(0.0, probability) + params.weight_height * height +
         params.weight_verticality * std::cos(approach_angle) + params.weight_clearance * clearance;
}

/// The index's clearance of a grasp: 1 - the fraction of its swept-volume cells (the first
/// `cells` values of its feature, SweptVolume::cell_count()) holding any point.
inline double swept_clearance(const GraspFeature& feature, int cells) {
  const auto end = feature.values.begin() + std::min<std::ptrdiff_t>(cells, static_cast<std::ptrdiff_t>(feature.values.size()));
  return cells <= 0 ? 1.0 : 1.0 - static_cast<double>(std::count_if(feature.values.begin(), end, [](float v) { return v > 0; })) / cells;
}

enum class GraspRejection { None, Approach, PredictedFailure, FailedBefore, Unreachable, Collision, NotChecked };
std::string to_string(GraspRejection r);

struct GraspCandidate {
  int object_id = 0;
  int grasp = 0;                        ///< index into the grasp set, then the object's own grasps
  double turn_deg = 0;                  ///< the turn about the closing line (turns_deg)
  bool half_turned = false;             ///< taken half a turn about its approach (check_robot)
  Pose T_world_tool = Pose::Identity();
  double opening = 0;                   ///< [m]
  GraspFeature feature;
  double probability = -1;              ///< the discriminator's; -1 without one
  double height = 0;                    ///< [0, 1] the object's top over the bin depth
  double clearance = 0;                 ///< [0, 1]
  double backoff = 0;                   ///< [m] moved back along the approach to clear the bottom
  double index = 0;                     ///< the index function (with a discriminator)
  /// With the object at each of its alternative poses, the open gripper clears it and the pads
  /// hold it (min_pad_overlap): ranked before the grasps that do not.
  bool holds_for_alternatives = true;
  /// The robot configuration (reachable grasps): radians, metres for prismatic joints, in the
  /// robot's joint order (robot::RobotModel's joints; PickStepResult::joint_names names them).
  Eigen::VectorXd q;
  GraspRejection rejection = GraspRejection::None;
  std::string reason;                   ///< why rejected
  /// Collision rejections: the colliding pairs (link / link or link / obstacle) of the pose
  /// tried first (not of its half turn).
  std::vector<std::pair<std::string, std::string>> collision_pairs;
};

struct GraspChoice {
  std::vector<GraspCandidate> candidates;  ///< best first: the chosen one, the ranked rest, then the rejected
  bool found() const { return !candidates.empty() && candidates.front().rejection == GraspRejection::None; }
};

/// Thread-safe.
class GraspSelector {
 public:
  /// @param robot with tool_link set; its finger joints follow each grasp's opening
  /// @param discriminator nullptr: the baseline choice
  /// @throws InputError for a robot without a tool link or bad parameters
  GraspSelector(RobotPlacement robot, geometry::Bin bin, geometry::Table table, SweptVolume volume,
                GraspSelectionParams params = {}, std::optional<SweptVolumeDiscriminator> discriminator = std::nullopt);

  /// @param grasps the object's grasp set (object frame)
  /// @param model_points the object's surface points (object frame): its own points are left
  ///        out of the swept volume, and its height in the pile comes from them
  /// @param scene_world the merged cloud in the world frame (2 mm voxels; see SweptVolumeParams)
  /// @param failed (object id, grasp index) pairs that failed on this object before: not retried
  GraspChoice choose(const std::vector<DetectedObject>& objects, const std::vector<Grasp>& grasps,
                     const std::vector<Eigen::Vector3f>& model_points, const std::vector<Eigen::Vector3f>& scene_world,
                     const std::vector<std::pair<int, int>>& failed = {}) const;

  /// Every (object, grasp) with its feature, probability, index and the cheap rejections
  /// (approach, predicted failure); IK and collision are not checked yet. Object-major order.
  std::vector<GraspCandidate> candidates(const std::vector<DetectedObject>& objects, const std::vector<Grasp>& grasps,
                                         const std::vector<Eigen::Vector3f>& model_points,
                                         const std::vector<Eigen::Vector3f>& scene_world) const;

  /// IK of the tool link and collision (the fingers at the grasp's opening) of one candidate,
  /// and when it collides, of the same grasp half a turn about its approach (its feature and
  /// probability follow): sets q (and the pose taken), or the rejection and its reason.
  /// @return feasible
  bool check_robot(GraspCandidate& c) const;

  /// A drag for the objects lying against the bin's walls (nearest to a wall first; their
  /// tops clear of the other objects): the pads on the object's top, pulled along the sum of
  /// the near walls' inward normals until it is near_distance + clearance from each, the
  /// wrist turned to the first yaw at which both ends are reachable and collision-free.
  /// @param scene_world the merged cloud (world frame): a top covered by another object is not pressed
  DragPlan plan_drag(const std::vector<DetectedObject>& objects, const std::vector<Eigen::Vector3f>& model_points,
                     const std::vector<Eigen::Vector3f>& scene_world, const DragParams& params = {}) const;

  bool has_discriminator() const { return discriminator_.has_value(); }
  const SweptVolume& volume() const { return volume_; }
  const RobotPlacement& robot() const { return robot_; }

 private:
  struct Reach {
    Eigen::VectorXd q;
    GraspRejection rejection = GraspRejection::None;
    std::string reason;
    std::vector<std::pair<std::string, std::string>> collision_pairs;
  };
  /// IK of the tool link from q_start (or the configuration q_given, known to reach it) and
  /// collision, the fingers at `opening`.
  Reach reach(const Pose& T_world_tool, double opening, const Eigen::VectorXd& q_start, const Eigen::VectorXd* q_given) const;
  /// reach() of the candidate's pose: sets q, or the rejection, its reason and pairs.
  bool reach(GraspCandidate& c, const Eigen::VectorXd* q_guess = nullptr) const;
  /// q with the wrist's last joint half a turn on, when that reaches T_world_tool.
  std::optional<Eigen::VectorXd> wrist_half_turn(const Eigen::VectorXd& q, const Pose& T_world_tool) const;
  /// Turns the candidate about its closing line towards straight down (turn_towards_down).
  void turn_towards_down(GraspCandidate& c, const Grasp& grasp, const perception::NearestNeighbors& object_world) const;

  RobotPlacement robot_;
  geometry::Bin bin_;
  SweptVolume volume_;
  GraspSelectionParams params_;
  std::optional<SweptVolumeDiscriminator> discriminator_;
  std::vector<robot::Obstacle> obstacles_;  ///< bin and table in the robot's root frame
  std::vector<int> moving_joints_;          ///< the tool's chain: what a grasp moves
};

}  // namespace binpick::planning
