#include "binpick/io/input_limits.hpp"

#include "binpick/error.hpp"

namespace binpick::io {

const ParamSchema<InputLimits>& InputLimits::schema() {
  static const auto schema = [] {
    using P = InputLimits;
    ParamSchema<P> s;
    s.add("max_file_bytes", &P::max_file_bytes,
          "[bytes] any mesh, URDF or capture file, and the point data a PCD header declares (checked before it is allocated)")
        .within(1, 9007199254740992.0);
    s.add("max_points", &P::max_points, "points per capture (a 4K depth image has 8.3 million)").within(1, 9007199254740992.0);
    s.add("max_triangles", &P::max_triangles, "triangles per mesh file (the object's, the URDF's)").within(1, 9007199254740992.0);
    return s;
  }();
  return schema;
}

void check_file_size(const std::filesystem::path& path, const InputLimits& limits) {
  std::error_code error;
  const auto bytes = std::filesystem::file_size(path, error);
  if (error) throw InputError(path.string(), "", "cannot be read: " + error.message());
  check_count(path, "", bytes, "bytes", limits.max_file_bytes, "max_file_bytes");
}

void check_count(const std::filesystem::path& path, const std::string& field, std::uint64_t count, const char* unit,
                 std::uint64_t max, const char* limit_name) {
  if (count > max)
    throw InputError(path.string(), field,
                     "has " + std::to_string(count) + " " + unit + ", over the limit of " + std::to_string(max) +
                         " (limits." + limit_name + ")");
}

}  // namespace binpick::io
