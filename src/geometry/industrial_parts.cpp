#include "binpick/geometry/industrial_parts.hpp"

#include <cmath>

#include "binpick/error.hpp"

namespace binpick::geometry {
namespace {

constexpr double kPi = 3.14159265358979323846;

void orient_outward(TriangleMesh& mesh) {
  if (mesh.volume() < 0.0)
    for (auto& t : mesh.triangles) std::swap(t[1], t[2]);
}

// Moves the part frame to the centre of the mesh's bounding box.
Part recentred(Part part) {
  const Vec3 c = part.mesh.bounds().center();
  const Pose T_new_old(Eigen::Translation3d(-c));
  part.mesh = part.mesh.transformed(T_new_old);
  for (auto& p : part.primitives) p.T_parent_primitive = T_new_old * p.T_parent_primitive;
  return part;
}

// One profile vertex of a solid of revolution about z: ring radius, height, ring shape.
struct ProfilePoint {
  double radius;    // circle radius, or hexagon circumradius; 0 = a single point on the axis
  double z;
  bool hexagon = false;
};

// Solid of revolution of a profile polyline. When `closed`, the last point joins the first
// (a profile loop off the axis gives a tube); otherwise both ends must lie on the axis.
TriangleMesh revolve(const std::vector<ProfilePoint>& profile, int segments, bool closed) {
  TriangleMesh mesh;
  std::vector<int> first;  // index of each ring's first vertex
  for (const auto& p : profile) {
    first.push_back(static_cast<int>(mesh.vertices.size()));
    if (p.radius == 0.0) {
      mesh.vertices.emplace_back(0.0, 0.0, p.z);
      continue;
    }
    for (int j = 0; j < segments; ++j) {
      const double theta = 2.0 * kPi * j / segments;
      double r = p.radius;
      if (p.hexagon) {  // distance to a hexagon with corners at multiples of 60 degrees
        const double sector = std::fmod(theta, kPi / 3.0) - kPi / 6.0;
        r = p.radius * std::cos(kPi / 6.0) / std::cos(sector);
      }
      mesh.vertices.emplace_back(r * std::cos(theta), r * std::sin(theta), p.z);
    }
  }
  auto at = [&](std::size_t i, int j) { return profile[i].radius == 0.0 ? first[i] : first[i] + j % segments; };
  const std::size_t n = profile.size();
  for (std::size_t i = 0; i + (closed ? 0 : 1) < n; ++i) {
    const std::size_t k = (i + 1) % n;
    const bool apex_i = profile[i].radius == 0.0, apex_k = profile[k].radius == 0.0;
    if (apex_i && apex_k) continue;
    for (int j = 0; j < segments; ++j) {
      const int a = at(i, j), b = at(i, j + 1), c = at(k, j + 1), d = at(k, j);
      if (!apex_i) mesh.triangles.emplace_back(a, b, c);  // degenerate when a == b
      if (!apex_k) mesh.triangles.emplace_back(a, c, d);  // degenerate when c == d
    }
  }
  orient_outward(mesh);
  return mesh;
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Ear clipping of a simple counter-clockwise polygon.
std::vector<Eigen::Vector3i> triangulate(const std::vector<Eigen::Vector2d>& poly) {
  std::vector<int> idx(poly.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  std::vector<Eigen::Vector3i> tris;
  while (idx.size() > 3) {
    bool clipped = false;
    for (std::size_t i = 0; i < idx.size() && !clipped; ++i) {
      const int a = idx[(i + idx.size() - 1) % idx.size()], b = idx[i], c = idx[(i + 1) % idx.size()];
      if (cross2(poly[b] - poly[a], poly[c] - poly[b]) <= 0.0) continue;  // reflex corner
      bool empty = true;
      for (int q : idx) {
        if (q == a || q == b || q == c) continue;
        const auto& p = poly[q];
        if (cross2(poly[b] - poly[a], p - poly[a]) >= 0 && cross2(poly[c] - poly[b], p - poly[b]) >= 0 &&
            cross2(poly[a] - poly[c], p - poly[c]) >= 0)
          empty = false;
      }
      if (!empty) continue;
      tris.emplace_back(a, b, c);
      idx.erase(idx.begin() + static_cast<long>(i));
      clipped = true;
    }
    if (!clipped) throw Error("triangulate: polygon is not simple");
  }
  tris.emplace_back(idx[0], idx[1], idx[2]);
  return tris;
}

// Prism over a simple counter-clockwise polygon in the xy-plane, z in [-depth/2, depth/2].
TriangleMesh extrude(const std::vector<Eigen::Vector2d>& poly, double depth) {
  TriangleMesh mesh;
  const int n = static_cast<int>(poly.size());
  for (double z : {-depth / 2, depth / 2})
    for (const auto& p : poly) mesh.vertices.emplace_back(p.x(), p.y(), z);
  for (const auto& t : triangulate(poly)) {
    mesh.triangles.emplace_back(t[0] + n, t[1] + n, t[2] + n);  // top, +z
    mesh.triangles.emplace_back(t[0], t[2], t[1]);              // bottom, -z
  }
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    mesh.triangles.emplace_back(i, j, j + n);
    mesh.triangles.emplace_back(i, j + n, i + n);
  }
  orient_outward(mesh);
  return mesh;
}

// A point of a tube's centre line with its frame (n, b, t right-handed, t the tangent).
struct PathFrame {
  Vec3 c, n, b, t;
};

// Hollow tube swept along a path: outer and inner walls and an annular cap at each end.
TriangleMesh sweep_tube(const std::vector<PathFrame>& path, double r_outer, double r_inner, int segments) {
  TriangleMesh mesh;
  const int s = segments;
  for (const auto& f : path)
    for (double r : {r_outer, r_inner})
      for (int j = 0; j < s; ++j) {
        const double theta = 2.0 * kPi * j / s;
        mesh.vertices.push_back(f.c + r * (std::cos(theta) * f.n + std::sin(theta) * f.b));
      }
  auto outer = [&](std::size_t k, int j) { return static_cast<int>(k) * 2 * s + j % s; };
  auto inner = [&](std::size_t k, int j) { return static_cast<int>(k) * 2 * s + s + j % s; };
  for (std::size_t k = 0; k + 1 < path.size(); ++k)
    for (int j = 0; j < s; ++j) {
      mesh.triangles.emplace_back(outer(k, j), outer(k, j + 1), outer(k + 1, j + 1));
      mesh.triangles.emplace_back(outer(k, j), outer(k + 1, j + 1), outer(k + 1, j));
      mesh.triangles.emplace_back(inner(k, j), inner(k + 1, j + 1), inner(k, j + 1));
      mesh.triangles.emplace_back(inner(k, j), inner(k + 1, j), inner(k + 1, j + 1));
    }
  const std::size_t last = path.size() - 1;
  for (int j = 0; j < s; ++j) {
    mesh.triangles.emplace_back(outer(last, j), outer(last, j + 1), inner(last, j + 1));
    mesh.triangles.emplace_back(outer(last, j), inner(last, j + 1), inner(last, j));
    mesh.triangles.emplace_back(outer(0, j), inner(0, j + 1), outer(0, j + 1));
    mesh.triangles.emplace_back(outer(0, j), inner(0, j), inner(0, j + 1));
  }
  orient_outward(mesh);
  return mesh;
}

// Pose of a cylinder whose local z runs from a to b.
Pose segment_pose(const Vec3& a, const Vec3& b) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), (b - a).normalized()).toRotationMatrix();
  T.translation() = (a + b) / 2;
  return T;
}

void require_positive(double value, const char* field) {
  if (!(value > 0.0)) throw InputError("parameter", field, "must be > 0, got " + std::to_string(value));
}

}  // namespace

Part make_pipe_elbow(const PipeElbowParams& p) {
  require_positive(p.outer_radius, "outer_radius");
  require_positive(p.wall_thickness, "wall_thickness");
  require_positive(p.bend_angle_deg, "bend_angle_deg");
  if (p.wall_thickness >= p.outer_radius || p.bend_radius <= p.outer_radius || p.straight_length < 0.0)
    throw InputError("parameter", "pipe_elbow", "needs wall_thickness < outer_radius < bend_radius");
  const double alpha = p.bend_angle_deg * kPi / 180.0;
  const Vec3 b = Vec3::UnitY();
  auto arc = [&](double phi) {
    const Vec3 t(-std::sin(phi), 0.0, std::cos(phi));
    return PathFrame{p.bend_radius * Vec3(std::cos(phi), 0.0, std::sin(phi)), b.cross(t), b, t};
  };
  std::vector<PathFrame> path;
  PathFrame start = arc(0.0);
  start.c -= p.straight_length * start.t;
  path.push_back(start);
  const int arc_steps = std::max(4, static_cast<int>(std::ceil(p.bend_angle_deg / 7.5)));
  for (int k = 0; k <= arc_steps; ++k) path.push_back(arc(alpha * k / arc_steps));
  PathFrame end = arc(alpha);
  end.c += p.straight_length * end.t;
  path.push_back(end);

  Part part{"pipe_elbow", sweep_tube(path, p.outer_radius, p.outer_radius - p.wall_thickness, p.segments), {}, true};
  // Physics: a chain of solid cylinders along the centre line (the bore is not modelled).
  const int chain = std::max(3, arc_steps / 3);
  std::vector<Vec3> joints{start.c};
  for (int k = 0; k <= chain; ++k) joints.push_back(arc(alpha * k / chain).c);
  joints.push_back(end.c);
  for (std::size_t k = 0; k + 1 < joints.size(); ++k) {
    const double half = (joints[k + 1] - joints[k]).norm() / 2;
    if (half > 1e-9) part.primitives.push_back(Primitive::cylinder(p.outer_radius, half, segment_pose(joints[k], joints[k + 1])));
  }
  return recentred(std::move(part));
}

Part make_l_bracket(const LBracketParams& p) {
  require_positive(p.leg_a, "leg_a");
  require_positive(p.leg_b, "leg_b");
  require_positive(p.width, "width");
  if (!(p.thickness > 0.0 && p.thickness < std::min(p.leg_a, p.leg_b)))
    throw InputError("parameter", "thickness", "must be > 0 and below both leg lengths");
  const double a = p.leg_a, b = p.leg_b, t = p.thickness;
  const std::vector<Eigen::Vector2d> profile{{0, 0}, {a, 0}, {a, t}, {t, t}, {t, b}, {0, b}};
  Part part{"l_bracket", extrude(profile, p.width), {}};
  part.primitives.push_back(Primitive::box({a / 2, t / 2, p.width / 2}, Pose(Eigen::Translation3d(a / 2, t / 2, 0))));
  part.primitives.push_back(
      Primitive::box({t / 2, (b - t) / 2, p.width / 2}, Pose(Eigen::Translation3d(t / 2, t + (b - t) / 2, 0))));
  return recentred(std::move(part));
}

Part make_hex_bolt(const HexBoltParams& p) {
  require_positive(p.head_height, "head_height");
  require_positive(p.shank_length, "shank_length");
  require_positive(p.shank_radius, "shank_radius");
  const double circumradius = p.head_across_flats / 2 / std::cos(kPi / 6);
  if (!(p.head_across_flats / 2 > p.shank_radius))
    throw InputError("parameter", "head_across_flats", "the head must be wider than the shank");
  if (p.segments < 6 || p.segments % 6 != 0)
    throw InputError("parameter", "segments", "must be a positive multiple of 6");
  const double L = p.shank_length, H = p.head_height;
  const std::vector<ProfilePoint> profile{{0, 0}, {p.shank_radius, 0}, {p.shank_radius, L},
                                          {circumradius, L, true}, {circumradius, L + H, true}, {0, L + H}};
  Part part{"hex_bolt", revolve(profile, p.segments, false), {}, true};
  part.primitives.push_back(Primitive::cylinder(p.shank_radius, L / 2, Pose(Eigen::Translation3d(0, 0, L / 2))));
  std::vector<Vec3> hex;
  for (double z : {-H / 2, H / 2})
    for (int k = 0; k < 6; ++k)
      hex.emplace_back(circumradius * std::cos(k * kPi / 3), circumradius * std::sin(k * kPi / 3), z);
  part.primitives.push_back(Primitive::convex_hull(hex, Pose(Eigen::Translation3d(0, 0, L + H / 2))));
  return recentred(std::move(part));
}

Part make_flanged_cylinder(const FlangedCylinderParams& p) {
  require_positive(p.body_radius, "body_radius");
  require_positive(p.flange_thickness, "flange_thickness");
  if (!(p.flange_radius > p.body_radius))
    throw InputError("parameter", "flange_radius", "must exceed body_radius");
  if (!(p.body_length > p.flange_thickness))
    throw InputError("parameter", "body_length", "must exceed flange_thickness");
  if (p.bore_radius < 0.0 || p.bore_radius >= p.body_radius)
    throw InputError("parameter", "bore_radius", "must be in [0, body_radius)");
  const double r0 = p.bore_radius, L = p.body_length, T = p.flange_thickness;
  const std::vector<ProfilePoint> profile{{r0, 0}, {p.flange_radius, 0}, {p.flange_radius, T},
                                          {p.body_radius, T}, {p.body_radius, L}, {r0, L}};
  Part part{"flanged_cylinder", revolve(profile, p.segments, r0 > 0.0), {}, true};
  part.primitives.push_back(Primitive::cylinder(p.flange_radius, T / 2, Pose(Eigen::Translation3d(0, 0, T / 2))));
  part.primitives.push_back(
      Primitive::cylinder(p.body_radius, (L - T) / 2, Pose(Eigen::Translation3d(0, 0, T + (L - T) / 2))));
  return recentred(std::move(part));
}

const std::vector<std::string>& part_names() {
  static const std::vector<std::string> names{"pipe_elbow", "l_bracket", "hex_bolt", "flanged_cylinder"};
  return names;
}

Part make_part(const std::string& name) {
  if (name == "pipe_elbow") return make_pipe_elbow();
  if (name == "l_bracket") return make_l_bracket();
  if (name == "hex_bolt") return make_hex_bolt();
  if (name == "flanged_cylinder") return make_flanged_cylinder();
  std::string known;
  for (const auto& n : part_names()) known += (known.empty() ? "" : ", ") + n;
  throw InputError("parameter", "part", "unknown part '" + name + "' (known: " + known + ")");
}

}  // namespace binpick::geometry
