#pragma once
/// @file
/// A list of recorded partial views of an object (JSON), for objects that come as scans:
/// `{"format_version": 1, "views": [{"cloud": "a.pcd", "T_camera_object": [[4x4]]}, ...]}`,
/// cloud paths relative to the list's folder, each cloud holding the object alone in its
/// camera frame.

#include <filesystem>
#include <vector>

#include "binpick/io/pcd_io.hpp"

namespace binpick::io {

struct RecordedScan {
  std::filesystem::path cloud_path;
  CapturedCloud capture;
  Pose T_camera_object = Pose::Identity();
};

constexpr int kScanListFormatVersion = 1;

/// @throws InputError naming the file and field for a missing or malformed list or cloud, or a
///         cloud over `limits`
std::vector<RecordedScan> load_scan_list(const std::filesystem::path& path, const InputLimits& limits = {});

}  // namespace binpick::io
