#pragma once
/// @file
/// Picker: one picking step after another in memory, the entry point for robot software. It
/// holds the recognizer, the view planner, the grasp selector and the state between steps
/// (the merged cloud, the tracked objects, the occupancy map of every capture). `binpick step`
/// is a Picker loaded from and saved to a state folder around one step().

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "binpick/pipeline/cell.hpp"
#include "binpick/perception/view_database.hpp"
#include "binpick/pipeline/pick_step.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"

namespace binpick::pipeline {

struct PickerParams {
  int num_threads = 2;                   ///< 0: all cores; results do not depend on it
  std::optional<perception::SegmenterType> segmenter;  ///< overrides the cell's recognition.segmenter
};

class Picker {
 public:
  /// The cell's recognizer (views: the object's view database), and with a robot in the cell
  /// its view planner and grasp selector (model: the discriminator; none: the baseline choice,
  /// the highest object's first feasible grasp).
  /// @throws InputError for a view database or model that does not suit the cell, or a bad
  ///         robot block
  Picker(Cell cell, perception::ViewDatabase views, std::optional<planning::SweptVolumeDiscriminator> model = {},
         PickerParams params = {});
  ~Picker();
  Picker(Picker&&) noexcept;
  Picker& operator=(Picker&&) noexcept;

  /// One step on a capture (camera-frame points, NaN allowed) taken from T_world_camera: the
  /// recognition (in full at the first step, then incrementally, paper Sec. 4.2), added to the
  /// occupancy map; with a robot, the grasp (paper Sec. 4.3) or, when none is feasible, a drag
  /// of a part off the walls, and the sensor pose for the next capture (paper Sec. 3) from the
  /// map without the object to be picked.
  /// @param picked ids (from the last step's detections) of the objects the robot took since:
  ///        forgotten before the recognition, so that a thin part's points are not taken for unchanged
  /// The input is checked first (the same for C++, Python, `binpick step` and `serve`): a
  /// camera pose up to kOrthonormalTolerance from orthonormal is re-orthonormalized, a capture
  /// whose point count is not the cell's sensor's width x height, or with no point in the bin,
  /// is processed with a warning (PickStepResult::warnings).
  /// @throws InputError for a picked id the state does not hold, a capture in millimetres
  ///         (check_capture_units), or a camera pose that is not a rigid transform
  ///         (binpick::rigid_transform); the state is left as it was
  PickStepResult step(const std::vector<Eigen::Vector3f>& points_camera, const Pose& T_world_camera,
                      const std::vector<int>& picked = {});

  /// The phases of step(), for a caller with fallbacks of its own (harness::run_picking): each
  /// fills its part of `r` and adds its time.
  /// Recognition of a capture into the state and the occupancy map; `fresh`: in full, as at
  /// a first step (a look from another view), the state's objects replaced.
  void recognize(PickStepResult& r, const std::vector<Eigen::Vector3f>& points_camera, const Pose& T_world_camera,
                 const std::vector<int>& picked = {}, bool fresh = false);
  /// The grasp for r's detections (a robot is needed), with what report_pick() told: objects
  /// where three picks failed are left out (r.given_up), and a grasp that failed is not
  /// tried again on an object whose pose was reused since.
  /// @throws InputError for a cell without a robot
  void choose_grasp(PickStepResult& r);
  /// When r's grasp choice found none: a drag of a part off the walls (not of a part that a
  /// drag since the last pick left in place).
  void plan_drag(PickStepResult& r);
  /// True once per object, after its second failed pick: time to see it from another view.
  bool review_due(const PickStepResult& r);
  /// The sensor pose for a first capture (the bin bottom least occluded) and for a later one
  /// (the most occluded cells of the occupancy map revealed, predicted by rendering the
  /// remembered objects and the cells they do not explain), paper Sec. 3.
  planning::ViewPlan plan_first_view() const;
  planning::ViewPlan plan_later_view() const;
  /// What the robot's try of r's chosen grasp did. Held: the object is forgotten (as `picked`)
  /// and cleared from the occupancy map, and failures around it are cleared. Failed: counted
  /// where the object lies, and the grasp is not tried again on it while its pose is reused.
  /// This memory is saved with the state (StepState::picks). Held, the object's id may also be
  /// among the next step's `picked`.
  /// @throws InputError for a result whose grasp is not the last step's chosen one (a stale
  ///         result) or whose pick was reported already
  void report_pick(const PickStepResult& r, bool held);
  /// The same for the last step's chosen grasp, as the state holds it: for a caller that
  /// keeps no step result (`binpick step --last-pick`, a Picker loaded from a saved state).
  /// @throws InputError when the last step chose no grasp or its pick was reported already
  void report_last_pick(bool held);
  /// How far r's drag moved its part [m]: less than 1 cm, and it is not dragged again before
  /// the next pick.
  void report_drag(const PickStepResult& r, double moved);

  /// The state in `dir`/state.bin (StepState's versioned, checksummed format), written atomically.
  void save(const std::filesystem::path& dir) const;
  /// The state saved in `dir`; a folder without one is a fresh start, or with `must_exist` an
  /// error (a controller resuming a run it expects to find).
  /// @throws InputError for a missing state with `must_exist`, a corrupt or foreign state, one
  ///         made for another object or bin, with another view database or another occupancy
  ///         resolution (the Picker keeps its state then)
  void load(const std::filesystem::path& dir, bool must_exist = false);
  /// Forgets every step: the next one recognizes in full.
  void reset();

  /// A step's top view like the paper's Fig. 7 (save_step_picture with this cell's bin, model,
  /// gripper and the sensor's resolution).
  void save_picture(const PickStepResult& result, const std::filesystem::path& path) const;

  int steps() const;
  /// A copy of the state as save() writes it.
  StepState state() const;
  const planning::OccupancyMap& occupancy() const;
  const Cell& cell() const;
  const perception::IncrementalRecognizer& recognizer() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace binpick::pipeline
