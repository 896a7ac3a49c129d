#pragma once
// Internal: the views a simulated sequence is captured from when they are planned (paper
// Sec. 3) as the robot plans them: from the occupancy map of the captures so far and the
// objects recognized in them (CvfhCrhIcpEstimator and IncrementalRecognizer, as the Picker).

#include <optional>
#include <vector>

#include "binpick/pipeline/cell.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/perception/incremental_recognizer.hpp"
#include "binpick/planning/occupancy_map.hpp"
#include "binpick/planning/view_planner.hpp"
#include "binpick/render/depth_camera.hpp"

namespace binpick::harness::detail {

class PlannedViews {
 public:
  /// Renders the cell's view database and loads its robot.
  PlannedViews(const pipeline::Cell& cell, const geometry::ObjectModel& object, int threads);
  PlannedViews(const PlannedViews&) = delete;  // the recognizer refers to the estimator
  PlannedViews& operator=(const PlannedViews&) = delete;

  /// Plans the next capture's view: the first trial's, then the later trials' (the map and the
  /// recognized objects).
  /// @throws InputError when no candidate is kept
  const Pose& next_view();

  /// What the capture from the chosen view revealed of the cells the earlier ones left
  /// occluded, against a capture from `T_fixed`; with `oracle`, the same for every kept
  /// candidate (each rendered by `capture`). Call before add().
  io::ViewStats measure(const std::function<render::DepthFrame(const Pose&)>& capture, const render::DepthFrame& taken,
                        const Pose& T_fixed, bool oracle) const;

  /// The capture taken from the chosen view: into the map and recognized.
  void add(const render::DepthFrame& capture);
  /// The robot took the object at T_world_object out: cleared from the map, its detection
  /// forgotten.
  void picked(const Pose& T_world_object);

 private:
  pipeline::Cell cell_;
  geometry::TriangleMesh mesh_;
  perception::CvfhCrhIcpEstimator estimator_;
  perception::IncrementalRecognizer recognizer_;
  perception::RecognitionMemory memory_;
  planning::ViewPlanner planner_;
  planning::OccupancyMap map_;
  planning::ViewPlan plan_;  // the last next_view()'s
  bool first_ = true;

  const Pose& chosen() const;
};

}  // namespace binpick::harness::detail
