#pragma once
/// @file
/// Recognition results as JSON: per detected object T_world_object (4x4 row-major nested
/// arrays), score, inlier ratio, segment id; plus the capture pose and per-stage timings.

#include <filesystem>
#include <string>
#include <vector>

#include "binpick/types.hpp"

namespace binpick::io {

constexpr int kDetectionsFormatVersion = 1;

struct DetectionRecord {
  int segment = -1;
  Pose T_world_object = Pose::Identity();
  double score = 0.0;
  double inlier_ratio = 0.0;
  double rmse = 0.0;  ///< [m]
  int view = -1;      ///< database view of the winning hypothesis
  double pose_sigma = 0.0;  ///< [m] how far the fit lets the surface move (perception::Detection::pose_sigma)
  /// Poses that explain the capture as well with the part elsewhere (an ambiguous detection)
  std::vector<Pose> alternatives;
};

struct DetectionsFile {
  std::string cloud;                        ///< the capture recognized
  Pose T_world_camera = Pose::Identity();
  int segments = 0;                         ///< segments found
  std::vector<DetectionRecord> detections;
  double segmentation_seconds = 0.0;
  double descriptor_seconds = 0.0;
  double icp_seconds = 0.0;
  std::vector<std::string> warnings;
};

/// Writes atomically (temporary file, then rename).
void save_detections(const DetectionsFile& file, const std::filesystem::path& path);
/// @throws InputError naming the file and field
DetectionsFile load_detections(const std::filesystem::path& path);

}  // namespace binpick::io
