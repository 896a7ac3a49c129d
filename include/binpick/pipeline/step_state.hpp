#pragma once
/// @file
/// The state `binpick step` keeps between runs in a state folder: the merged cloud with its
/// segment labels (P̄ of Algorithm 1), the objects with their poses, the sensor poses, the
/// occupancy map of the captures (view planning), what the robot's picks told (PickMemory), and the view database it was made with. One versioned, checksummed file (`state.bin`), written to a
/// temporary file and renamed, so a crash leaves the old state or the new one.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "binpick/geometry/object_model.hpp"
#include "binpick/perception/incremental_recognizer.hpp"

namespace binpick::pipeline {

// 2: the last capture's ViewCoverage; 3: the occupancy map; 4: its log-odds; 5: PickMemory;
// 6: detections' alternatives and pose_sigma; 7: the object's identity and the bin
constexpr std::uint32_t kStepStateVersion = 7;
constexpr std::size_t kSensorPoseHistory = 100;  // sensor poses kept: the state stays bounded however many steps

/// What the robot's tries told a Picker (Picker::report_pick(), report_last_pick(),
/// report_drag()), kept with the state so that a Picker loaded from it, or the next `binpick
/// step`, does not try again what failed.
struct PickMemory {
  struct FailureSite {
    Vec3 position = Vec3::Zero();  ///< where the object lay at its last failed pick
    int picks = 0;                 ///< failed picks counted there (3: given up)
    bool reviewed = false;         ///< seen from another view after the second
  };
  std::vector<FailureSite> failure_sites;
  std::vector<std::pair<int, int>> failed;  ///< (object id, grasp) pairs that failed: not retried while its pose is reused
  std::vector<Vec3> stuck;                  ///< where drags since the last pick left their part in place
  /// The last step's chosen grasp, for report_last_pick(): its object (its id and its pose
  /// then) and grasp index; -1: the last step chose none (or it was reported).
  int last_object = -1;
  int last_grasp = -1;
  Pose last_T_world_object = Pose::Identity();
  /// The object a report of the last step's pick as held took (already forgotten), until the
  /// next step: the same id among that step's `picked` is no contradiction; -1: none.
  int last_taken = -1;
};

struct StepState {
  int steps = 0;                            ///< steps done
  double object_diameter = 0.0;             ///< [m] of the view database the state was made with ...
  std::uint64_t model_points = 0;           ///< ... and its model point count (a fingerprint)
  geometry::ObjectIdentity object;          ///< the cell's object the state was made for
  Pose T_world_bin = Pose::Identity();      ///< ... and its bin: the merged cloud lies in it
  Vec3 bin_size = Vec3::Zero();             ///< [m] inner length, width, height
  std::vector<Pose> sensor_poses;           ///< T_world_camera of the latest steps (at most kSensorPoseHistory)
  perception::RecognitionMemory memory;
  double occupancy_resolution = 0.0;        ///< [m] cell of `occupancy`
  std::string occupancy;                    ///< OccupancyMap::to_bytes() of every capture so far
  PickMemory picks;
};

/// `dir`/state.bin
std::filesystem::path step_state_path(const std::filesystem::path& dir);

/// Writes the state into `dir` (created if missing), atomically.
void save_step_state(const StepState& state, const std::filesystem::path& dir);

/// The state in `dir`, or nothing when `dir` holds none (a fresh start).
/// @throws InputError for a corrupt, foreign or other-version state file
std::optional<StepState> load_step_state(const std::filesystem::path& dir);

}  // namespace binpick::pipeline
