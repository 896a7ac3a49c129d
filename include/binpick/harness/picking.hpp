#pragma once
/// @file
/// Learning and picking in the simulated cell (paper Sec. 4.3 and the whole loop of Sec. 1):
/// labelled grasp trials for the SweptVolumeDiscriminator, and the closed picking loop
/// (planned view, capture, incremental recognition, grasp choice, trial) until the bin is
/// empty or nothing in it is pickable.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "binpick/pipeline/cell.hpp"
#include "binpick/perception/view_database.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"

namespace binpick::harness {

struct GraspTrialParams {
  int trials = 100;             ///< labelled trials to collect (the first, in pile order) ...
  /// ... or, when > 0, every trial of piles 0 .. piles-1, of which this shard's: the piles p
  /// with p % shards == shard. Shards run apart (e.g. a Slurm array) concatenate into the
  /// collection of all the piles, each trial once.
  int piles = 0;
  int shard = 0, shards = 1;
  int count = 9;                ///< objects per pile
  int max_trials_per_pile = 0;  ///< 0: twice the count
  std::uint64_t seed = 1;       ///< piles and grasp draws
  bool noise = true;
  int num_threads = 2;
  std::function<void(const std::string&)> progress;
};

/// Labelled trials: piles dropped with seeds from `seed` (pile p's from seed and p alone, so
/// piles run in parallel, one per thread, and the trials are the same for any thread count); per trial a capture from the cell's
/// sensor pose, the objects at their true poses, a grasp drawn at random among those within
/// the approach limit that the arm reaches without collision, executed; its swept-volume
/// feature (default grid) labelled held or not, grouped by pile. A grasp that failed is not
/// drawn again while its object lies where the trial left it. A pile is replaced when it is
/// empty, when no grasp is feasible, or after max_trials_per_pile. Same seed, same trials.
/// @param on_trial called after each trial (e.g. to append it to a file)
/// @throws InputError for a cell without a robot, bad parameters (shards without piles)
std::vector<planning::TrainingSample> collect_grasp_trials(const pipeline::Cell& cell, const GraspTrialParams& params,
                                                           const std::function<void(const planning::TrainingSample&)>& on_trial = {});

struct PickingRunParams {
  int count = 9;               ///< objects dropped
  std::vector<Pose> placed;    ///< instead of a drop: objects placed here (and settled)
  std::uint64_t seed = 1;
  bool noise = true;
  bool planned_views = true;   ///< the ViewPlanner's pose (else the cell's fixed one)
  int max_steps = 0;           ///< per pile; 0: three per object
  /// Piles after the first: when a pile ends (bin empty, nothing pickable, step limit) the bin
  /// is emptied and `count` objects are dropped again (seed + pile), the recognizer's memory
  /// and the occupancy map starting over, as after an operator's refill.
  int refills = 0;
  std::optional<perception::SegmenterType> segmenter;  ///< default: the cell's
  int num_threads = 2;
  std::function<void(const std::string&)> progress;
};

struct PickingStep {
  int detections = 0;
  int object_id = -1;        ///< the recognizer's id of the grasped object; -1: nothing chosen
  int true_id = -1;          ///< the simulated object the fingers closed on
  int grasp = -1;
  double probability = -1;   ///< predicted (-1: baseline)
  bool held = false;
  std::vector<int> touched;  ///< neighbours the fingers touched
  std::map<std::string, int> rejected;  ///< grasp candidates per rejection reason
  std::map<std::string, int> collisions; ///< collision rejections per colliding pair ("gripper_base / bin_wall_+x")
  /// What the loop did when the plain choice did not do: "look again" (nothing pickable from
  /// the planned view: the first trial's view, recognized in full), "re-view failing object"
  /// (an object where two picks failed: recognized again from another view before its last try),
  /// "drag off the wall" (still nothing: the fingers' pads pulled a part off the walls; no pick).
  std::vector<std::string> fallbacks;
  int given_up = 0;          ///< objects not tried any more (three failed picks where they lie)
  int dragged_id = -1;       ///< the recognizer's id of the object dragged off the wall instead of a pick; -1: none
  double dragged = 0;        ///< [m] how far the drag moved it
  std::string no_drag;       ///< nothing picked and no drag planned: why (planning::DragPlan::reason)
  /// Wall time of the step's parts: view planning, recognition (with the occupancy map update;
  /// not the simulated capture's rendering, which stands for the sensor), grasp choice, the trial.
  double view_seconds = 0, recognition_seconds = 0, selection_seconds = 0, trial_seconds = 0;
  int pile = 0;                     ///< 0 for the first, then one per refill
  std::uint64_t resident_bytes = 0; ///< the process's resident memory after the step (Linux)
  /// The bytes malloc has handed out and not got back (glibc; 0 elsewhere): what the process
  /// holds, without the freed memory the allocator keeps (allocated pages never touched count
  /// here, not in resident_bytes).
  std::uint64_t heap_bytes = 0;
};

/// An object left in the cell when the last pile ended (the simulator's truth): in the bin,
/// or spilled out of it (knocked over a wall onto the table, say).
struct LeftObject {
  int id = 0;
  Pose T_world_object = Pose::Identity();
  double wall_distance = 0;  ///< [m] from its nearest model point to the nearest inner bin wall
  bool recognized = false;   ///< a detection of the last step lay within half its size
  bool in_bin = true;        ///< its origin lies in the bin's inner volume
};

struct PickingRunResult {
  std::vector<PickingStep> steps;
  std::vector<LeftObject> left;  ///< what the last pile left
  int picks = 0;      ///< trials executed
  int successes = 0;  ///< of them held
  int remaining = 0;  ///< objects left in the bin (the last pile)
  int spilled = 0;    ///< objects the last pile's picks and drags knocked out of the bin
  int objects = 0;    ///< objects that came to rest in the bin, over every pile
  int piles = 0;      ///< the first and its refills
  int bins_emptied = 0;  ///< piles that ended with the bin empty (spilled objects are not in it)
  std::string stop;   ///< "bin empty", "nothing pickable", "step limit" (the last pile)
  std::uint64_t peak_resident_bytes = 0;  ///< the process's peak resident memory at the end (Linux)
  double success_rate() const { return picks > 0 ? static_cast<double>(successes) / picks : 0.0; }
  /// View planning, recognition and grasp choice of the steps that picked, over the picks [s].
  double vision_planning_seconds_per_pick() const;
};

/// The closed loop in simulation. Without a model: the baseline (highest object, first
/// feasible grasp). A grasp that failed is not retried on an object whose pose was reused.
/// Failures are also counted where they happened (within half the object's size, so that an
/// object the failed pick moved stays the same one): after two, the object is recognized again
/// from another view before its next try; after three, it is not tried any more. Objects near
/// a wall also get their wall grasps. When nothing is pickable, one more capture from the first
/// trial's view is recognized in full; when still nothing is, a part against the walls is
/// dragged off them (GraspSelector::plan_drag) and the next step looks again. The pile stops
/// with "nothing pickable" when no drag is feasible either; an object a drag moved less than
/// 1 cm is not dragged again before the next pick.
/// @throws InputError for a cell without a robot, a model of another feature size, bad parameters
PickingRunResult run_picking(const pipeline::Cell& cell, const perception::ViewDatabase& views,
                             std::optional<planning::SweptVolumeDiscriminator> model, const PickingRunParams& params);

struct LoopCurveParams {
  std::vector<int> sizes{25, 50, 100, 200};  ///< models trained on the first n trials (and on all of them)
  std::vector<std::uint64_t> seeds{101, 102, 103};  ///< one run per seed and count, for every model and the baseline
  std::vector<int> counts{9, 20};
  planning::DiscriminatorParams classifier;
  std::optional<perception::SegmenterType> segmenter;  ///< default: the cell's
  int num_threads = 2;
  std::function<void(const std::string&)> progress;
};

struct LoopCurvePoint {
  int trials = 0;     ///< training trials of the model; 0: the baseline
  int picks = 0, successes = 0;
  double success_rate() const { return picks > 0 ? static_cast<double>(successes) / picks : 0.0; }
};

struct LoopCurve {
  std::vector<LoopCurvePoint> points;  ///< by training size
  LoopCurvePoint baseline;
};

/// The learning curve in closed loop (the success rate against the number of trials learned
/// from): for each size n, a model trained on the first n trials runs the
/// picking loop on every seed and count; the baseline runs the same piles. Sizes whose
/// trials hold one class only are left out.
/// @throws InputError for an empty training set or bad parameters
LoopCurve closed_loop_learning_curve(const pipeline::Cell& cell, const perception::ViewDatabase& views,
                                     const std::vector<planning::TrainingSample>& trials, const LoopCurveParams& params);

/// RUN.json: the totals and every step's choice, outcome and timings (atomically).
void save_picking_run(const PickingRunResult& run, const std::string& policy, const std::filesystem::path& path);

}  // namespace binpick::harness
