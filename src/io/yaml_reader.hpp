#pragma once
// Internal: strict YAML reading. Every value is checked for presence, type, finiteness and
// range, and every map for unknown keys; errors name the file and the dotted field path.
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "binpick/error.hpp"
#include "binpick/io/input_limits.hpp"
#include "binpick/types.hpp"

namespace binpick::io::detail {

class YamlMap {
 public:
  /// A map whose keys must all be in `keys` (its schema); an unknown key is an error.
  YamlMap(YAML::Node node, std::string source, std::string path, const std::set<std::string>& keys)
      : node_(std::move(node)), source_(std::move(source)), path_(std::move(path)) {
    if (!node_.IsMap()) fail("", "must be a map of fields");
    std::set<std::string> seen;
    for (const auto& kv : node_) {
      if (!kv.first.IsScalar()) fail("", "has a key that is not a name");
      const auto key = kv.first.as<std::string>();
      if (!seen.insert(key).second) fail(key, "given twice (YAML keeps one of them: which one did you mean?)");
      if (!keys.count(key)) {
        std::string known;
        for (const auto& k : keys) known += (known.empty() ? "" : ", ") + k;
        fail(key, "unknown field (known here: " + known + ")");
      }
    }
  }

  bool has(const std::string& key) const { return static_cast<bool>(node_[key]); }

  YamlMap map(const std::string& key, const std::set<std::string>& keys) const {
    return {get(key), source_, field(key), keys};
  }

  double number(const std::string& key) const { return to_number(get(key), key); }
  double number(const std::string& key, double fallback) const { return has(key) ? number(key) : fallback; }
  double positive(const std::string& key) const { return check_positive(number(key), key); }
  double positive(const std::string& key, double fallback) const {
    return has(key) ? positive(key) : fallback;
  }
  int integer(const std::string& key) const {
    const YAML::Node n = get(key);
    try {
      return n.as<int>();
    } catch (const YAML::Exception&) {
      fail(key, "expected an integer, got '" + scalar(n) + "'");
    }
  }

  /// A whole number (a schema's integer field): an integer, or a number that is one (`1e6`) up
  /// to 2^53, a double's exact integers.
  long long whole_number(const std::string& key) const {
    const YAML::Node n = get(key);
    try {
      return n.as<long long>();
    } catch (const YAML::Exception&) {
      const double v = number(key);
      if (std::floor(v) != v || std::abs(v) > 9007199254740992.0) fail(key, "expected an integer, got '" + scalar(n) + "'");
      return static_cast<long long>(v);
    }
  }

  bool boolean(const std::string& key, bool fallback) const {
    if (!has(key)) return fallback;
    try {
      return get(key).as<bool>();
    } catch (const YAML::Exception&) {
      fail(key, "expected true or false, got '" + scalar(get(key)) + "'");
    }
  }

  std::string string(const std::string& key) const {
    const YAML::Node n = get(key);
    if (!n.IsScalar()) fail(key, "expected a string");
    return n.as<std::string>();
  }
  std::string string(const std::string& key, const std::string& fallback) const {
    return has(key) ? string(key) : fallback;
  }

  Vec3 vec3(const std::string& key) const {
    const YAML::Node n = get(key);
    if (!n.IsSequence() || n.size() != 3) fail(key, "expected a list of 3 numbers");
    return {to_number(n[0], key + "[0]"), to_number(n[1], key + "[1]"), to_number(n[2], key + "[2]")};
  }
  Vec3 positive_vec3(const std::string& key) const {
    const Vec3 v = vec3(key);
    for (int i = 0; i < 3; ++i) check_positive(v[i], key + "[" + std::to_string(i) + "]");
    return v;
  }

  /// A list of numbers (any length, possibly empty).
  std::vector<double> numbers(const std::string& key) const {
    const YAML::Node n = get(key);
    if (!n.IsSequence()) fail(key, "expected a list of numbers");
    std::vector<double> v;
    for (std::size_t i = 0; i < n.size(); ++i) v.push_back(to_number(n[i], key + "[" + std::to_string(i) + "]"));
    return v;
  }

  /// A list of lists of numbers, e.g. [[1, 0, 0], [0, 1, 0]] (each named key[i]).
  std::vector<std::vector<double>> number_lists(const std::string& key) const {
    const YAML::Node n = get(key);
    if (!n.IsSequence()) fail(key, "expected a list of lists of numbers");
    std::vector<std::vector<double>> v(n.size());
    for (std::size_t i = 0; i < n.size(); ++i) {
      const std::string item = key + "[" + std::to_string(i) + "]";
      if (!n[i].IsSequence()) fail(item, "expected a list of numbers");
      for (std::size_t j = 0; j < n[i].size(); ++j) v[i].push_back(to_number(n[i][j], item + "[" + std::to_string(j) + "]"));
    }
    return v;
  }

  /// A map of names to strings, e.g. {name: folder}.
  std::vector<std::pair<std::string, std::string>> string_map(const std::string& key) const {
    const YAML::Node n = get(key);
    if (!n.IsMap()) fail(key, "expected a map of names to strings");
    std::vector<std::pair<std::string, std::string>> v;
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) fail(key, "has a key that is not a name");
      if (!kv.second.IsScalar()) fail(key + "." + kv.first.as<std::string>(), "expected a string");
      v.emplace_back(kv.first.as<std::string>(), kv.second.as<std::string>());
    }
    return v;
  }

  /// A list of strings.
  std::vector<std::string> strings(const std::string& key) const {
    const YAML::Node n = get(key);
    if (!n.IsSequence()) fail(key, "expected a list of names");
    std::vector<std::string> v;
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (!n[i].IsScalar()) fail(key + "[" + std::to_string(i) + "]", "expected a name");
      v.push_back(n[i].Scalar());
    }
    return v;
  }

  /// A list of maps, each with the schema `keys` (fields named key[i].field).
  std::vector<YamlMap> maps(const std::string& key, const std::set<std::string>& keys) const {
    const YAML::Node n = get(key);
    if (!n.IsSequence()) fail(key, "expected a list");
    std::vector<YamlMap> v;
    for (std::size_t i = 0; i < n.size(); ++i) v.emplace_back(n[i], source_, field(key) + "[" + std::to_string(i) + "]", keys);
    return v;
  }

  /// A list of pairs of strings, e.g. [[a, b], [c, d]].
  std::vector<std::pair<std::string, std::string>> string_pairs(const std::string& key) const {
    const YAML::Node n = get(key);
    if (!n.IsSequence()) fail(key, "expected a list of [name, name] pairs");
    std::vector<std::pair<std::string, std::string>> v;
    for (std::size_t i = 0; i < n.size(); ++i) {
      if (!n[i].IsSequence() || n[i].size() != 2 || !n[i][0].IsScalar() || !n[i][1].IsScalar())
        fail(key + "[" + std::to_string(i) + "]", "expected [name, name]");
      v.emplace_back(n[i][0].as<std::string>(), n[i][1].as<std::string>());
    }
    return v;
  }

  /// A pose as {xyz: [m], rpy_deg: [roll, pitch, yaw]}, R = Rz(yaw) Ry(pitch) Rx(roll).
  Pose pose(const std::string& key) const {
    const YamlMap m = map(key, {"xyz", "rpy_deg"});
    const Vec3 xyz = m.vec3("xyz");
    const Vec3 rpy = m.vec3("rpy_deg") * (M_PI / 180.0);
    Pose T = Pose::Identity();
    T.translation() = xyz;
    T.linear() = (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
                  Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
                     .toRotationMatrix();
    return T;
  }

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw InputError(source_, field(key), problem);
  }

  std::string field(const std::string& key) const {
    if (key.empty()) return path_;
    return path_.empty() ? key : path_ + "." + key;
  }

 private:
  YAML::Node get(const std::string& key) const {
    const YAML::Node n = node_[key];
    if (!n) fail(key, "missing field");
    return n;
  }

  static std::string scalar(const YAML::Node& n) { return n.IsScalar() ? n.Scalar() : std::string("(not a scalar)"); }

  double to_number(const YAML::Node& n, const std::string& key) const {
    double v = 0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      fail(key, "expected a number, got '" + scalar(n) + "'");
    }
    if (!std::isfinite(v)) fail(key, "must be a finite number, got '" + scalar(n) + "'");
    return v;
  }

  double check_positive(double v, const std::string& key) const {
    if (!(v > 0)) fail(key, "must be > 0, got " + std::to_string(v));
    return v;
  }

  YAML::Node node_;
  std::string source_;
  std::string path_;
};

/// Parses a whole YAML file into its top-level map with the given schema.
inline YamlMap load_yaml_file(const std::string& source, const std::set<std::string>& keys) {
  YAML::Node root;
  if (std::filesystem::is_regular_file(source)) check_file_size(source);
  try {
    root = YAML::LoadFile(source);
  } catch (const YAML::BadFile&) {
    if (std::filesystem::exists(source)) throw IoError(source, "cannot be read");
    throw InputError(source, "", "file not found");
  } catch (const YAML::Exception& e) {
    throw InputError(source, "", "malformed YAML at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root || root.IsNull()) throw InputError(source, "", "empty file");
  return {root, source, "", keys};
}

}  // namespace binpick::io::detail
