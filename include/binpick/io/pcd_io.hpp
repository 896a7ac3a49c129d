#pragma once
/// @file
/// Organized point clouds in PCD files. The VIEWPOINT field holds T_world_camera for a cloud
/// stored in the camera frame, as recorded sequences do.

#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "binpick/io/input_limits.hpp"
#include "binpick/types.hpp"

namespace binpick::io {

/// A cloud as captured: camera frame, metres, NaN for no return; organized (row after row of
/// `width` points) when width * height = points.size().
struct CapturedCloud {
  std::vector<Eigen::Vector3f> points;
  std::uint32_t width = 0, height = 1;
  Pose T_world_camera = Pose::Identity();  ///< from the file's VIEWPOINT

  bool organized() const { return std::uint64_t{width} * height == points.size() && height > 1; }
};

/// Writes a cloud (binary_compressed) with T_world_camera as its VIEWPOINT, atomically.
void save_capture(const CapturedCloud& capture, const std::filesystem::path& path);

/// Reads a PCD with x, y, z fields (other fields are ignored). An empty or all-NaN cloud is a
/// valid capture in which nothing was seen.
/// @throws InputError for a missing or malformed file, missing x/y/z fields, an infinite
///         coordinate, a VIEWPOINT that is not a rigid transform, a header claiming more
///         points or data than `limits` allow or than the file holds
CapturedCloud load_capture(const std::filesystem::path& path, const InputLimits& limits = {});

/// Per-pixel ground-truth ids (object id, kNoReturn or kBackground) as an organized PCD of
/// `label` (uint32, the id's two's complement), binary_compressed, written atomically.
void save_labels(const std::vector<int>& ids, int width, int height, const std::filesystem::path& path);
std::vector<int> load_labels(const std::filesystem::path& path, int* width = nullptr, int* height = nullptr,
                             const InputLimits& limits = {});

}  // namespace binpick::io
