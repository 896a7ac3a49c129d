#pragma once
// Internal: JSON reading with errors that name the file and the field, and atomic writing.
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <type_traits>
#include <vector>
#include <string>

#include <nlohmann/json.hpp>

#include "binpick/error.hpp"
#include "binpick/rigid_transform.hpp"
#include "binpick/io/atomic_file.hpp"
#include "binpick/io/input_limits.hpp"
#include "binpick/types.hpp"

namespace binpick::internal {

using Json = nlohmann::json;

inline Json read_json_file(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path)) throw InputError(path.string(), "", "file not found");
  io::check_file_size(path);
  std::ifstream in(path);
  if (!in) throw IoError(path.string(), "cannot be read");
  try {
    return Json::parse(in);
  } catch (const Json::exception& e) {  // parse errors, and number overflow (out_of_range)
    throw InputError(path.string(), "", std::string("malformed JSON: ") + e.what());
  }
}

inline void write_json_file(const Json& j, const std::filesystem::path& path) {
  io::write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp);
    out << j.dump(2) << "\n";
    out.close();
    if (!out) throw IoError(path.string(), "write failed");
  });
}

/// Whether `v` converts to the integer type I without loss (nlohmann casts a double to an
/// integer unchecked: undefined behaviour beyond the type's range).
template <typename I>
bool fits_integer(const Json& v) {
  if (v.is_number_integer() || v.is_number_unsigned()) {
    if (v.is_number_unsigned()) return v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<I>::max());
    const auto x = v.get<std::int64_t>();
    return x >= static_cast<std::int64_t>(std::numeric_limits<I>::min()) &&
           (x < 0 || static_cast<std::uint64_t>(x) <= static_cast<std::uint64_t>(std::numeric_limits<I>::max()));
  }
  return !v.is_number();  // not a number: nlohmann's type error says so
}

template <typename T>
struct is_vector : std::false_type {};
template <typename U>
struct is_vector<std::vector<U>> : std::true_type {};

/// A field of an object, required, of the type T.
template <typename T>
T field(const Json& j, const std::string& key, const std::string& source, const std::string& path = "") {
  const std::string name = path.empty() ? key : path + "." + key;
  if (!j.is_object() || !j.contains(key)) throw InputError(source, name, "missing field");
  const Json& v = j.at(key);
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    if (!fits_integer<T>(v)) throw InputError(source, name, "must be an integer in range, got " + v.dump());
  } else if constexpr (is_vector<T>::value) {
    using U = typename T::value_type;
    if constexpr (std::is_integral_v<U> && !std::is_same_v<U, bool>) {
      if (v.is_array())
        for (const auto& e : v)
          if (!fits_integer<U>(e)) throw InputError(source, name, "must hold integers in range, got " + e.dump());
    }
  }
  try {
    T value = j.at(key).get<T>();
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(value)) throw InputError(source, name, "must be a finite number");
    }
    return value;
  } catch (const Json::exception&) {
    throw InputError(source, name, "has the wrong type: " + j.at(key).dump());
  }
}

/// A field of an object that may be absent (then `fallback`), of the type T when present.
template <typename T>
T optional_field(const Json& j, const std::string& key, T fallback, const std::string& source,
                 const std::string& path = "") {
  return j.is_object() && j.contains(key) ? field<T>(j, key, source, path) : fallback;
}

inline Json pose_to_json(const Pose& T) {
  Json rows = Json::array();
  const Mat4 m = T.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}

/// A 4x4 matrix from 4x4 row-major nested arrays (shape and numbers checked).
inline Mat4 matrix_from_json(const Json& j, const std::string& source, const std::string& name) {
  if (!j.is_array() || j.size() != 4) throw InputError(source, name, "expected 4 rows of 4 numbers");
  Mat4 m;
  for (int r = 0; r < 4; ++r) {
    if (!j[r].is_array() || j[r].size() != 4) throw InputError(source, name, "expected 4 rows of 4 numbers");
    for (int c = 0; c < 4; ++c) {
      if (!j[r][c].is_number()) throw InputError(source, name, "expected numbers");
      m(r, c) = j[r][c].get<double>();
    }
  }
  return m;
}

/// A rigid transform from 4x4 row-major nested arrays (binpick::rigid_transform()).
inline Pose pose_from_json(const Json& j, const std::string& source, const std::string& name) {
  return rigid_transform(matrix_from_json(j, source, name), source, name);
}

/// A required pose field of an object (see pose_from_json()).
inline Pose pose_field(const Json& j, const std::string& key, const std::string& source, const std::string& path = "") {
  const std::string name = path.empty() ? key : path + "." + key;
  if (!j.is_object() || !j.contains(key)) throw InputError(source, name, "missing field");
  return pose_from_json(j.at(key), source, name);
}

inline void check_version(const Json& j, int expected, const std::string& source) {
  const int version = field<int>(j, "format_version", source);
  if (version != expected)
    throw InputError(source, "format_version",
                     "is " + std::to_string(version) + ", this binpick reads " + std::to_string(expected));
}

}  // namespace binpick::internal
