#pragma once
// Internal: binpick's own reader and writer of PCD files (PCL's Point Cloud Data format, v0.7),
// so that reading a capture needs neither pcl_io nor the VTK it loads. The reader takes the
// three encodings PCL writes (ascii, binary, binary_compressed), checks every claim of the
// header against the file and the InputLimits before it allocates, and names the header line
// at fault. PCL's own reader stays the reference in the tests.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "binpick/io/input_limits.hpp"

namespace binpick::io::detail {

struct PcdField {
  std::string name;
  std::uint64_t size = 4;  ///< bytes of one value: 1, 2, 4 or 8
  char type = 'F';         ///< F (float), I (signed) or U (unsigned)
  std::uint64_t count = 1; ///< values per point
};

enum class PcdEncoding { kAscii, kBinary, kBinaryCompressed };

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t width = 0, height = 1;
  std::array<double, 7> viewpoint{0, 0, 0, 1, 0, 0, 0};  ///< tx ty tz qw qx qy qz
  PcdEncoding encoding = PcdEncoding::kBinary;

  std::uint64_t points() const { return width * height; }
  std::uint64_t point_step() const;  ///< bytes per point
};

/// A PCD file read: its header and each field's values, whatever the file's encoding.
class PcdFile {
 public:
  /// @throws InputError naming the file and header line for a missing, malformed or
  ///         truncated file, or one that claims more than `limits` allow
  static PcdFile read(const std::filesystem::path& path, const InputLimits& limits = {});

  const PcdHeader& header() const { return header_; }
  /// Index of the field, -1 when the file has none of that name.
  int field_index(const std::string& name) const;
  /// The first value of field `field` at every point p, converted, into out[p * stride]
  /// (doubles are exact for every type but 64-bit integers beyond 2^53).
  void column(int field, float* out, std::size_t stride = 1) const;
  void column(int field, double* out, std::size_t stride = 1) const;

 private:
  PcdHeader header_;
  std::vector<std::uint64_t> column_starts_;  ///< where each field's values begin in data_
  std::string data_;                          ///< field after field, each for all points (binary_compressed's layout)
};

/// Writes a binary_compressed PCD, atomically. `columns` holds each field's values for all
/// points in turn (the layout binary_compressed stores), width * height * size bytes a field.
/// @throws IoError when the file cannot be written
void write_pcd_compressed(const std::filesystem::path& path, const PcdHeader& header, const std::string& columns);

}  // namespace binpick::io::detail
