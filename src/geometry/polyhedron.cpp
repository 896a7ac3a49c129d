#include "binpick/geometry/polyhedron.hpp"

#include <cmath>
#include <map>
#include <string>

#include "binpick/error.hpp"

namespace binpick::geometry {
namespace {

const double kPhi = (1.0 + std::sqrt(5.0)) / 2.0;

std::vector<Vec3> normalized(std::vector<Vec3> v) {
  for (auto& x : v) x.normalize();
  return v;
}

// Vertices of the icosahedron (0, ±1, ±φ) and its cyclic permutations.
std::vector<Vec3> icosahedron_vertices() {
  std::vector<Vec3> v;
  for (double s1 : {-1.0, 1.0})
    for (double s2 : {-1.0, 1.0}) {
      v.emplace_back(0.0, s1, s2 * kPhi);
      v.emplace_back(s1, s2 * kPhi, 0.0);
      v.emplace_back(s2 * kPhi, 0.0, s1);
    }
  return normalized(v);
}

// The dodecahedron's vertices: (±1, ±1, ±1) and cyclic permutations of (0, ±1/φ, ±φ).
std::vector<Vec3> dodecahedron_vertices() {
  std::vector<Vec3> v;
  for (double a : {-1.0, 1.0})
    for (double b : {-1.0, 1.0})
      for (double c : {-1.0, 1.0}) v.emplace_back(a, b, c);
  for (double s1 : {-1.0, 1.0})
    for (double s2 : {-1.0, 1.0}) {
      v.emplace_back(0.0, s1 / kPhi, s2 * kPhi);
      v.emplace_back(s1 / kPhi, s2 * kPhi, 0.0);
      v.emplace_back(s2 * kPhi, 0.0, s1 / kPhi);
    }
  return normalized(v);
}

// Triangles of the icosahedron: every triple of mutually adjacent vertices, oriented outward.
std::vector<Eigen::Vector3i> icosahedron_triangles(const std::vector<Vec3>& v) {
  double shortest = 1e9;
  for (std::size_t j = 1; j < v.size(); ++j) shortest = std::min(shortest, (v[0] - v[j]).squaredNorm());
  auto adjacent = [&](int a, int b) { return (v[a] - v[b]).squaredNorm() < shortest * 1.01; };
  std::vector<Eigen::Vector3i> tris;
  const int n = static_cast<int>(v.size());
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c)
        if (adjacent(a, b) && adjacent(b, c) && adjacent(a, c)) {
          const bool outward = (v[b] - v[a]).cross(v[c] - v[a]).dot(v[a]) > 0.0;
          tris.emplace_back(a, outward ? b : c, outward ? c : b);
        }
  return tris;
}

}  // namespace

std::vector<Vec3> regular_polyhedron_face_normals(int num_faces) {
  switch (num_faces) {
    case 4:  // tetrahedron: its face normals point at the vertices of the dual tetrahedron
      return normalized({{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}});
    case 6:
      return {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    case 8: {
      std::vector<Vec3> n;
      for (double a : {-1.0, 1.0})
        for (double b : {-1.0, 1.0})
          for (double c : {-1.0, 1.0}) n.emplace_back(a, b, c);
      return normalized(n);
    }
    case 12:  // dodecahedron faces <-> icosahedron vertices
      return icosahedron_vertices();
    case 20:  // icosahedron faces <-> dodecahedron vertices
      return dodecahedron_vertices();
    default:
      throw InputError("parameter", "num_faces",
                       "a regular polyhedron has 4, 6, 8, 12 or 20 faces, not " + std::to_string(num_faces));
  }
}

TriangleMesh icosphere(int level) {
  if (level < 0 || level > 6)
    throw InputError("parameter", "level", "icosphere level must be in [0, 6], got " + std::to_string(level));
  TriangleMesh mesh;
  mesh.vertices = icosahedron_vertices();
  mesh.triangles = icosahedron_triangles(mesh.vertices);
  for (int l = 0; l < level; ++l) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      mesh.vertices.push_back((mesh.vertices[a] + mesh.vertices[b]).normalized());
      const int index = static_cast<int>(mesh.vertices.size()) - 1;
      midpoint.emplace(key, index);
      return index;
    };
    std::vector<Eigen::Vector3i> finer;
    finer.reserve(mesh.triangles.size() * 4);
    for (const auto& t : mesh.triangles) {
      const int ab = mid(t[0], t[1]), bc = mid(t[1], t[2]), ca = mid(t[2], t[0]);
      finer.emplace_back(t[0], ab, ca);
      finer.emplace_back(t[1], bc, ab);
      finer.emplace_back(t[2], ca, bc);
      finer.emplace_back(ab, bc, ca);
    }
    mesh.triangles = std::move(finer);
  }
  return mesh;
}

}  // namespace binpick::geometry
