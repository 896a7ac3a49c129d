#include "binpick/geometry/object_model.hpp"

#include <cmath>
#include <cstdio>

namespace binpick::geometry {

namespace {

// FNV-1a over 64-bit words.
struct Hash {
  std::uint64_t h = 0xcbf29ce484222325ull;
  void add(std::int64_t word) {
    for (int byte = 0; byte < 8; ++byte) h = (h ^ ((static_cast<std::uint64_t>(word) >> (8 * byte)) & 0xff)) * 0x100000001b3ull;
  }
  void add(double value, double unit) { add(static_cast<std::int64_t>(std::llround(value / unit))); }
  void add(const Vec3& v, double unit) {
    for (int k = 0; k < 3; ++k) add(v[k], unit);
  }
};

}  // namespace

std::string ObjectIdentity::describe() const {
  char text[40];
  std::snprintf(text, sizeof text, " (surface hash %016llx)", static_cast<unsigned long long>(hash));
  return name + text;
}

ObjectIdentity identity_of(const ObjectModel& object) {
  Hash h;
  h.add(static_cast<std::int64_t>(object.mesh.vertices.size()));
  for (const auto& v : object.mesh.vertices) h.add(v, 1e-6);
  h.add(static_cast<std::int64_t>(object.mesh.triangles.size()));
  for (const auto& t : object.mesh.triangles)
    for (int k = 0; k < 3; ++k) h.add(static_cast<std::int64_t>(t[k]));
  h.add(static_cast<std::int64_t>(object.symmetries.discrete.size()));
  for (const auto& T : object.symmetries.discrete)
    for (int k = 0; k < 12; ++k) h.add(T.matrix()(k % 3, k / 3), 1e-6);
  h.add(static_cast<std::int64_t>(object.symmetries.continuous.size()));
  for (const auto& c : object.symmetries.continuous) h.add(c.axis, 1e-6), h.add(c.offset, 1e-6);
  return {object.name, h.h == 0 ? 1 : h.h};
}

}  // namespace binpick::geometry
