#include "binpick/geometry/cell_geometry.hpp"

namespace binpick::geometry {

TriangleMesh box_mesh(const Vec3& h) {
  TriangleMesh mesh;
  for (int i = 0; i < 8; ++i)
    mesh.vertices.emplace_back((i & 1) ? h.x() : -h.x(), (i & 2) ? h.y() : -h.y(), (i & 4) ? h.z() : -h.z());
  // Two outward triangles per face; vertex index bits are (x, y, z).
  mesh.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                    {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return mesh;
}

std::vector<Primitive> Bin::boxes() const {
  const double t = wall_thickness;
  const double lx = inner_size.x() / 2, ly = inner_size.y() / 2, h = inner_size.z();
  auto at = [&](double x, double y, double z) { return T_world_bin * Pose(Eigen::Translation3d(x, y, z)); };
  return {
      Primitive::box({lx + t, ly + t, t / 2}, at(0, 0, -t / 2)),         // bottom
      Primitive::box({t / 2, ly + t, h / 2}, at(lx + t / 2, 0, h / 2)),   // +x wall
      Primitive::box({t / 2, ly + t, h / 2}, at(-lx - t / 2, 0, h / 2)),  // -x wall
      Primitive::box({lx, t / 2, h / 2}, at(0, ly + t / 2, h / 2)),       // +y wall
      Primitive::box({lx, t / 2, h / 2}, at(0, -ly - t / 2, h / 2)),      // -y wall
  };
}

TriangleMesh Bin::mesh() const {
  TriangleMesh mesh;
  for (const auto& b : boxes()) mesh.append(box_mesh(b.size).transformed(b.T_parent_primitive));
  return mesh;
}

bool Bin::contains(const Vec3& p_world, double margin) const {
  const Vec3 p = T_world_bin.inverse() * p_world;
  return std::abs(p.x()) <= inner_size.x() / 2 + margin && std::abs(p.y()) <= inner_size.y() / 2 + margin &&
         p.z() >= -margin && p.z() <= inner_size.z() + margin;
}

std::array<double, 4> Bin::wall_gaps(const Vec3& p) const {
  const double hx = inner_size.x() / 2, hy = inner_size.y() / 2;
  return {hx - p.x(), hx + p.x(), hy - p.y(), hy + p.y()};
}

Vec3 Bin::wall_inward(int w) {
  static const Vec3 inward[4] = {-Vec3::UnitX(), Vec3::UnitX(), -Vec3::UnitY(), Vec3::UnitY()};
  return inward[w];
}

Primitive Table::box() const {
  return Primitive::box(size / 2, T_world_table * Pose(Eigen::Translation3d(0, 0, -size.z() / 2)));
}

TriangleMesh Table::mesh() const {
  const Primitive b = box();
  return box_mesh(b.size).transformed(b.T_parent_primitive);
}

}  // namespace binpick::geometry
