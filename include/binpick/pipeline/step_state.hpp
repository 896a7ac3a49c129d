#pragma once
/// @file
/// The state `binpick step` keeps between runs in a state folder: the merged cloud with its
/// segment labels (P̄ of Algorithm 1), the objects with their poses, the sensor poses, the
/// occupancy map of the captures (view planning), and the view database it was made with. One versioned, checksummed file (`state.bin`), written to a
/// temporary file and renamed, so a crash leaves the old state or the new one.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "binpick/perception/incremental_recognizer.hpp"

namespace binpick::pipeline {

constexpr std::uint32_t kStepStateVersion = 4;  // 2: the last capture's ViewCoverage; 3: the occupancy map; 4: its log-odds
constexpr std::size_t kSensorPoseHistory = 100;  // sensor poses kept: the state stays bounded however many steps

struct StepState {
  int steps = 0;                            ///< steps done
  double object_diameter = 0.0;             ///< [m] of the view database the state was made with ...
  std::uint64_t model_points = 0;           ///< ... and its model point count (a fingerprint)
  std::vector<Pose> sensor_poses;           ///< T_world_camera of the latest steps (at most kSensorPoseHistory)
  perception::RecognitionMemory memory;
  double occupancy_resolution = 0.0;        ///< [m] cell of `occupancy`
  std::string occupancy;                    ///< OccupancyMap::to_bytes() of every capture so far
};

/// `dir`/state.bin
std::filesystem::path step_state_path(const std::filesystem::path& dir);

/// Writes the state into `dir` (created if missing), atomically.
void save_step_state(const StepState& state, const std::filesystem::path& dir);

/// The state in `dir`, or nothing when `dir` holds none (a fresh start).
/// @throws InputError for a corrupt, foreign or other-version state file
std::optional<StepState> load_step_state(const std::filesystem::path& dir);

}  // namespace binpick::pipeline
