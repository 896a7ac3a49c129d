#pragma once
/// @file
/// One picking step's result (pipeline::Picker::step), its report (STEP.json) and its picture.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/gripper.hpp"
#include "binpick/perception/incremental_recognizer.hpp"
#include "binpick/planning/drag.hpp"
#include "binpick/planning/grasp_selection.hpp"
#include "binpick/planning/occupancy_map.hpp"
#include "binpick/planning/view_planner.hpp"
#include "binpick/pipeline/step_state.hpp"

namespace binpick::pipeline {

/// The sensor pose planned for the next step (paper Sec. 3) from the occupancy map.
struct NextView {
  planning::ViewPlan plan;
};

struct PickStepResult {
  int step = 0;              ///< 0 for the first step
  bool incremental = false;  ///< false at the first step
  Pose T_world_camera = Pose::Identity();  ///< the capture pose, corrected by registration
  perception::IncrementalResult recognition;
  /// With a robot in the cell: the grasp choice (the chosen grasp first, then the ranked
  /// alternatives with their rejections) ...
  std::optional<planning::GraspChoice> grasp;
  std::optional<planning::DragPlan> drag;  ///< ... a drag off the walls when no grasp was found ...
  std::optional<NextView> next_view;       ///< ... and the next view
  int given_up = 0;  ///< detections left out of the grasp choice: three picks failed where they lie
  /// With a robot: its joints, in the order of every configuration `q` above (the grasp
  /// candidates', the drag's, the next view's); radians, metres for prismatic joints.
  std::vector<std::string> joint_names;
  /// What the step went on with: the object's (io::load_object_model) and the estimator's
  /// warnings, then the input checks': a camera pose re-orthonormalized, a capture of another
  /// size than the cell's sensor gives, no point in the bin.
  std::vector<std::string> warnings;
  int points_in_bin = 0;  ///< of the capture, from its camera pose (1 cm margin)
  /// Wall times [s] of the step's phases (added up over repeated phases, a caller's fallbacks)
  /// and of Picker::step() as a whole (its input checks included; 0 for the phases called
  /// one by one).
  double recognition_seconds = 0.0;  ///< the recognizer (recognition.*_seconds its stages)
  double map_seconds = 0.0;          ///< the occupancy map's update with the capture
  double selection_seconds = 0.0;    ///< grasp choice
  double drag_seconds = 0.0;         ///< drag planning (no grasp found)
  double view_seconds = 0.0;         ///< next-view planning
  double total_seconds = 0.0;        ///< Picker::step() from start to end
};

/// Where a step's input came from (absolute paths): the cell file and the capture.
struct StepInputs {
  std::filesystem::path cell, cloud;
};

/// Depth sensors see a few metres: a capture whose finite coordinates reach beyond 20 is in
/// millimetres (or another unit), never metres.
/// @throws InputError naming `source` and `field` for such a capture
void check_capture_units(const std::vector<Eigen::Vector3f>& points_camera, const std::string& source, const std::string& field);

/// The occupancy map a state holds (empty when it holds none).
planning::OccupancyMap occupancy_map(const StepState& state, const geometry::Bin& bin);

/// STEP.json: the (corrected) capture pose and its correction, every detection
/// (T_world_object, score, reused, segment, id), the objects gone,
/// Algorithm 1's verdict per previous segment, timings per stage, the grasp when given (the
/// chosen one: T_world_tool, opening, joints, probability, index; the ranked alternatives
/// with their rejections), and the next view when given (T_world_camera, joints, occluded
/// cells seen), and the drag when given (no grasp found: the object, the tool's path and the
/// joints along it, the direction and distance; or why none). Written atomically.
/// `inputs`, when given, are recorded as the report's `inputs` (for `binpick show`).
void save_step_report(const PickStepResult& result, const std::filesystem::path& path, const StepInputs& inputs = {});
/// The same document on one line (binpick serve's answer).
std::string step_report(const PickStepResult& result);

struct StepPictureParams {
  int width = 640, height = 480;     ///< [px] of the view (Picker::save_picture: the capture's)
  geometry::GripperGeometry gripper;  ///< the chosen grasp's fingers are drawn with it
};

/// A top view of the bin like the paper's Fig. 7, at width x height with a legend band below:
/// the merged cloud's points (new ones red, merged previous ones green, darker lower), each
/// detection's outline with its id and score (yellow: estimated anew, white: pose reused,
/// magenta with "?": ambiguous, its alternatives' centres crossed), the chosen grasp's two
/// fingers and approach, a drag's arrow, where the next view's camera is (an arrow at the
/// border when outside the view), a scale bar and the bin frame's axes. PNG, written
/// atomically.
/// @throws InputError for a view under 64 x 48 pixels
void save_step_picture(const PickStepResult& result, const geometry::Bin& bin,
                       const std::vector<Eigen::Vector3f>& model_points, const std::filesystem::path& path,
                       const StepPictureParams& params = {});

}  // namespace binpick::pipeline
