#include "binpick/geometry/triangle_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace binpick::geometry {

Eigen::AlignedBox3d TriangleMesh::bounds() const {
  Eigen::AlignedBox3d box;
  for (const auto& v : vertices) box.extend(v);
  return box;
}

TriangleMesh TriangleMesh::transformed(const Pose& T_new_this) const {
  TriangleMesh out;
  out.triangles = triangles;
  out.vertices.reserve(vertices.size());
  for (const auto& v : vertices) out.vertices.push_back(T_new_this * v);
  return out;
}

void TriangleMesh::append(const TriangleMesh& other) {
  const int offset = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const auto& t : other.triangles) triangles.push_back(t.array() + offset);
}

Vec3 TriangleMesh::face_normal(std::size_t i) const {
  const auto& t = triangles[i];
  const Vec3 n = (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]);
  const double norm = n.norm();
  return norm > 0.0 ? Vec3(n / norm) : Vec3::Zero();
}

double TriangleMesh::surface_area() const {
  double area = 0.0;
  for (const auto& t : triangles)
    area += 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
  return area;
}

double TriangleMesh::volume() const {
  double volume = 0.0;
  for (const auto& t : triangles) volume += vertices[t[0]].dot(vertices[t[1]].cross(vertices[t[2]])) / 6.0;
  return volume;
}

bool TriangleMesh::is_watertight() const {
  if (triangles.empty()) return false;
  // Each directed edge must occur once, and its reverse once.
  std::map<std::pair<int, int>, int> directed;
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (a == b || ++directed[{a, b}] > 1) return false;
    }
  for (const auto& [edge, count] : directed)
    if (directed.find({edge.second, edge.first}) == directed.end()) return false;
  return true;
}

double TriangleMesh::diameter() const {
  // Brute force over vertices: exact, and fast enough for meshes of ~10^4 vertices.
  double best = 0.0;
  for (std::size_t i = 0; i < vertices.size(); ++i)
    for (std::size_t j = i + 1; j < vertices.size(); ++j) best = std::max(best, (vertices[i] - vertices[j]).squaredNorm());
  return std::sqrt(best);
}

std::vector<Vec3> TriangleMesh::surface_points(double spacing) const {
  std::vector<Vec3> points = vertices;
  for (const auto& t : triangles) {
    const Vec3 &a = vertices[t[0]], &b = vertices[t[1]], &c = vertices[t[2]];
    const double longest = std::max({(b - a).norm(), (c - a).norm(), (c - b).norm()});
    const int n = std::clamp(static_cast<int>(std::ceil(longest / spacing)), 1, 50);
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) points.push_back(a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n));
  }
  return points;
}

}  // namespace binpick::geometry
