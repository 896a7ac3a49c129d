#pragma once
/// @file
/// Caps on what the readers accept, so that a mangled or hostile file (a PCD header claiming
/// a billion points, a mesh of a hundred million triangles) is refused with a clear error
/// instead of exhausting memory. A cell sets them in its `limits` block.

#include <cstdint>
#include <filesystem>
#include <string>

#include "binpick/params.hpp"

namespace binpick::io {

struct InputLimits {
  /// [bytes] any file read; also what a compressed PCD may decode to
  std::uint64_t max_file_bytes = std::uint64_t{1} << 30;
  std::uint64_t max_points = 20'000'000;     ///< per point cloud (a 4K depth image has 8.3 million)
  std::uint64_t max_triangles = 10'000'000;  ///< per mesh file

  /// The three caps, whole numbers >= 1 (the cell file's `limits` block).
  static const ParamSchema<InputLimits>& schema();
};

/// @throws InputError naming the file when it is larger than `limits.max_file_bytes`
void check_file_size(const std::filesystem::path& path, const InputLimits& limits = {});

/// @throws InputError naming the file, `field` and the limit when `count` (of `unit`: "points",
///         "bytes", ...) exceeds `max`, the InputLimits member `limit_name`
void check_count(const std::filesystem::path& path, const std::string& field, std::uint64_t count, const char* unit,
                 std::uint64_t max, const char* limit_name);

}  // namespace binpick::io
