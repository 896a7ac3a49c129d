#pragma once
/// @file
/// PickStep: the vision side of one picking step, the entry point the CLI and the tests share.
/// The first step (empty state) recognizes the capture in full; later steps incrementally
/// (paper Sec. 4.2) from the state the previous step left in the state folder.

#include <filesystem>

#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/perception/incremental_recognizer.hpp"
#include "binpick/planning/grasp_selection.hpp"
#include "binpick/planning/occupancy_map.hpp"
#include "binpick/planning/view_planner.hpp"
#include "binpick/pipeline/step_state.hpp"

namespace binpick::pipeline {

struct PickStepResult {
  int step = 0;              ///< 0 for the first step
  bool incremental = false;  ///< false at the first step
  Pose T_world_camera = Pose::Identity();  ///< the capture pose, corrected by registration
  perception::IncrementalResult recognition;
  StepState state;           ///< as saved
};

/// Recognizes the capture (camera frame) from the state in `state_dir` and adds it to the
/// state's occupancy map. It does not save the new state (result.state): the caller does, with
/// save_step_state(), once it has written what it reports, so that a process killed in between
/// leaves the old state, and running the step again gives the same outputs.
/// @param reset ignore (and replace) the state already there
/// @param picked ids (from the last step's report) of the objects the robot took since: they
///        are forgotten before the recognition (IncrementalRecognizer::forget)
/// @throws InputError for a corrupt or foreign state, one made with another view database
///         or occupancy resolution, or a picked id that the state does not hold
PickStepResult run_pick_step(const perception::IncrementalRecognizer& recognizer,
                             const std::vector<Eigen::Vector3f>& points_camera, const Pose& T_world_camera,
                             const std::filesystem::path& state_dir, bool reset = false,
                             const planning::OccupancyMapParams& occupancy = {}, const std::vector<int>& picked = {});

/// The occupancy map a state holds (empty when it holds none).
planning::OccupancyMap occupancy_map(const StepState& state, const geometry::Bin& bin);

/// The sensor pose planned for the next step (paper Sec. 3) from the state's occupancy map.
struct NextView {
  planning::ViewPlan plan;
  std::vector<std::string> joint_names;  ///< of the configuration in the plan's candidates
};

/// STEP.json: the (corrected) capture pose and its correction, every detection
/// (T_world_object, score, reused, segment, id), the objects gone,
/// Algorithm 1's verdict per previous segment, timings per stage, the grasp when given (the
/// chosen one: T_world_tool, opening, joints, probability, index; the ranked alternatives
/// with their rejections), and the next view when given (T_world_camera, joints, occluded
/// cells seen), and the drag when given (no grasp found: the object, the tool's path and the
/// joints along it, the direction and distance; or why none). Written atomically.
void save_step_report(const PickStepResult& result, const std::filesystem::path& path, const NextView* next_view = nullptr,
                      const planning::GraspChoice* grasp = nullptr, const planning::DragPlan* drag = nullptr);

struct StepPictureParams {
  double cell_size = 0.005;  ///< [m] grid cell of the bin floor
  int pixels_per_cell = 4;
};

/// A top view of the bin's grid cells like the paper's Fig. 7: cells holding newly captured
/// points red, cells holding merged previous points green, detected objects outlined (white:
/// reused pose, yellow: estimated anew). PNG, written atomically.
void save_step_picture(const PickStepResult& result, const geometry::Bin& bin,
                       const std::vector<Eigen::Vector3f>& model_points, const std::filesystem::path& path,
                       const StepPictureParams& params = {});

}  // namespace binpick::pipeline
