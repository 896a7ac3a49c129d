#pragma once
/// @file
/// Recorded sequences: `DIR/sequence.json`, and per frame `frame_NNN.pcd` (the capture),
/// `frame_NNN.json` (ground truth) and `frame_NNN_gt.pcd` (per-pixel ids). Poses are 4x4
/// row-major nested arrays. Frame k is captured after k picks.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "binpick/geometry/camera.hpp"

namespace binpick::io {

/// Current format_version of sequence.json and frame_NNN.json.
constexpr int kSequenceFormatVersion = 1;

struct ObjectTruth {
  int id = 0;
  Pose T_world_object = Pose::Identity();
  double visible_fraction = 0.0;  ///< pixels seen in the scene / pixels seen alone (docs/architecture.md, "Metrics")
  int visible_pixels = 0;         ///< pixels seen in the scene (noise-free)
};

/// One kept candidate of a planned frame, with the oracle: predicted against captured.
struct CandidateReveal {
  int candidate = 0;     ///< index in the plan's candidates (0: the cell's sensor pose when kept)
  int predicted = 0;     ///< occluded cells the planner predicted it reveals
  int revealed = 0;      ///< ... and a capture from it revealed
  int object_cells = 0;  ///< recognized objects' surface cells the planner predicted it sees
};

/// How much of what earlier frames left occluded a frame's view revealed (sequences simulated
/// with planned views; paper Sec. 3).
struct ViewStats {
  bool planned = false;         ///< the capture pose came from the ViewPlanner
  int occluded_cells = 0;       ///< cells of the bin never observed before this frame
  int revealed = 0;             ///< of them, observed by this frame's capture
  int revealed_by_fixed = 0;    ///< ... and by a capture from the cell's fixed sensor pose
  int predicted = 0;            ///< what the planner predicted the chosen view reveals
  /// With the oracle (simulate --view-oracle): the most any kept candidate's capture revealed,
  /// and the rank correlation of the candidates' predictions with their captures'.
  std::optional<int> oracle;
  std::optional<double> rank_correlation;
  std::vector<CandidateReveal> candidates;  ///< with the oracle: every kept candidate
};

struct FrameTruth {
  int frame = 0;
  std::string cloud;   ///< capture file name, relative to the sequence folder
  std::string labels;  ///< per-pixel id file name
  Pose T_world_camera = Pose::Identity();
  geometry::Intrinsics intrinsics;
  std::optional<int> picked_before;  ///< id removed just before this frame
  std::optional<bool> pick_held;     ///< whether the gripper held it (simulation)
  std::vector<int> pick_touched;     ///< neighbours the fingers touched in that pick
  std::vector<ObjectTruth> objects;
  std::optional<ViewStats> view;     ///< frames after the first of a planned-view sequence
};

struct SequenceInfo {
  std::string cell = "cell.yaml";      ///< the cell, for recognition (object mesh -> object.stl)
  std::string object_mesh = "object.stl";
  std::string object_name;
  bool symmetric = false;              ///< the object has symmetries (the group is in cell.yaml)
  double object_diameter = 0.0;        ///< [m]
  std::uint64_t seed = 0;
  int count = 0;                       ///< objects dropped
  int picks = 0;
  bool noise = true;
  std::vector<std::string> frames;     ///< frame_NNN.json names, in order
  std::string created_by;
};

std::string frame_stem(int frame);  ///< "frame_007"

void save_frame_truth(const FrameTruth& truth, const std::filesystem::path& path);
/// @throws InputError naming the file and field for a missing, malformed or foreign file
FrameTruth load_frame_truth(const std::filesystem::path& path);

/// T_world_camera from any JSON file that has that field (a frame_NNN.json, for one).
Pose load_camera_pose(const std::filesystem::path& path);

void save_sequence_info(const SequenceInfo& info, const std::filesystem::path& path);
SequenceInfo load_sequence_info(const std::filesystem::path& path);

}  // namespace binpick::io
