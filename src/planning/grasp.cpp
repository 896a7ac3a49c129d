#include "binpick/planning/grasp.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include <Eigen/Geometry>

#include "binpick/error.hpp"
#include "binpick/render/ray_caster.hpp"
#include "internal/random.hpp"

namespace binpick::planning {

Pose tool_pose(const Vec3& position, const Vec3& approach, const Vec3& closing, const std::string& where) {
  if (!position.allFinite() || !approach.allFinite() || !closing.allFinite())
    throw InputError(where, "grasp", "position, approach and closing must be finite");
  if (approach.norm() < 1e-9 || closing.norm() < 1e-9) throw InputError(where, "grasp", "approach and closing must not be zero");
  const Vec3 z = approach.normalized(), x = closing.normalized();
  if (std::abs(z.dot(x)) > std::sin(0.5 * M_PI / 180))
    throw InputError(where, "grasp", "approach and closing must be perpendicular");
  Pose T = Pose::Identity();
  const Vec3 x_perp = (x - x.dot(z) * z).normalized();
  T.linear().col(0) = x_perp;
  T.linear().col(1) = z.cross(x_perp);
  T.linear().col(2) = z;
  T.translation() = position;
  return T;
}

void validate_grasps(const std::vector<Grasp>& grasps, const geometry::GripperGeometry& gripper, const std::string& where) {
  for (std::size_t i = 0; i < grasps.size(); ++i) {
    const auto& g = grasps[i];
    const std::string field = "grasps[" + std::to_string(i) + "]";
    if (!(g.opening > 0) || g.opening > gripper.max_opening + 1e-12)
      throw InputError(where, field + ".opening",
                       "must be in (0, " + std::to_string(gripper.max_opening) + "] m, got " + std::to_string(g.opening));
    const Mat3 R = g.T_object_tool.linear();
    if (!g.T_object_tool.matrix().allFinite() || !(R.transpose() * R).isIdentity(1e-6) || R.determinant() < 0)
      throw InputError(where, field, "tool orientation is not a rotation");
  }
}

bool blocks_gripper(const Vec3& p, const geometry::GripperGeometry& gripper, double opening, double margin) {
  if (std::abs(p.y()) > gripper.finger_width / 2 + margin) return false;
  const double x = std::abs(p.x()), inner = opening / 2 - margin, outer = opening / 2 + gripper.finger_thickness + margin;
  if (x >= inner && x <= outer && p.z() <= margin) return true;  // a finger, or the path it came along
  return x <= outer && p.z() <= -gripper.finger_length + margin;  // the palm and behind it
}

bool gripper_clear(const Pose& T_frame_tool, const geometry::GripperGeometry& gripper, double opening,
                   const perception::NearestNeighbors& points, double margin) {
  const Pose T_tool_frame = T_frame_tool.inverse();
  const auto blocks = [&](const Eigen::Vector3f& q) { return blocks_gripper(T_tool_frame * q.cast<double>(), gripper, opening, margin); };
  // blocks_gripper's regions (tool frame): the two fingers with the columns they came down,
  // and the palm with what lies behind it.
  const auto inner = static_cast<float>(opening / 2 - margin), outer = static_cast<float>(opening / 2 + gripper.finger_thickness + margin),
             side = static_cast<float>(gripper.finger_width / 2 + margin), tips = static_cast<float>(margin),
             palm = static_cast<float>(-gripper.finger_length + margin), below = -std::numeric_limits<float>::infinity();
  const Eigen::AlignedBox3f regions[] = {{Eigen::Vector3f(inner, -side, below), Eigen::Vector3f(outer, side, tips)},
                                         {Eigen::Vector3f(-outer, -side, below), Eigen::Vector3f(-inner, side, tips)},
                                         {Eigen::Vector3f(-outer, -side, below), Eigen::Vector3f(outer, side, palm)}};
  const Eigen::Affine3f T(T_tool_frame.matrix().cast<float>());
  return std::none_of(std::begin(regions), std::end(regions), [&](const Eigen::AlignedBox3f& box) { return points.any_in_box(T, box, blocks); });
}

namespace {

struct SurfacePoint {
  Vec3 p, n;
};

// Area-weighted random points of the mesh with their face normals.
std::vector<SurfacePoint> sample_surface(const geometry::TriangleMesh& mesh, int count, internal::Rng& rng) {
  std::vector<double> cumulative;
  double total = 0;
  for (const auto& t : mesh.triangles) {
    const Vec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative.push_back(total);
  }
  std::vector<SurfacePoint> out;
  for (int k = 0; k < count; ++k) {
    const auto it = std::upper_bound(cumulative.begin(), cumulative.end(), rng.uniform() * total);
    const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(it - cumulative.begin()), mesh.triangles.size() - 1);
    const auto& t = mesh.triangles[i];
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Vec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    const Vec3 n = mesh.face_normal(i);
    if (n.squaredNorm() > 0.5) out.push_back({a + u * (b - a) + v * (c - a), n});
  }
  return out;
}

// A closing line through the object: from the sampled point along `axis` to a far contact.
struct ContactPair {
  Vec3 near, axis;     // the sampled contact and the closing direction into the object
  double width;        // [m] to the far contact
  double margin;       // [m] opening - width
  double quality;      // Grasp::contact_quality
};

// Where the line from `p` along `axis` crosses the mesh: distance, and whether it leaves the
// object there (the face normal along the line).
struct Crossing {
  double distance;
  bool leaving;
  Vec3 normal;
};

std::vector<Crossing> crossings(const render::RayCaster& caster, const Vec3& p, const Vec3& axis, double extent) {
  constexpr double kStart = 1e-6;  // [m] past each surface, so that the ray leaves it
  std::vector<Crossing> out;
  double travelled = kStart;
  for (int k = 0; k < 16; ++k) {
    const auto hit = caster.intersect(p + travelled * axis, axis, extent + 0.01);
    if (!hit) break;
    travelled += hit->distance;
    out.push_back({travelled, hit->normal.dot(axis) > 0, hit->normal});
    travelled += kStart;
  }
  return out;
}

// A direction drawn uniformly within `max_angle` of `d` (unit).
Vec3 tilted(const Vec3& d, double max_angle, internal::Rng& rng) {
  const double cos_t = 1.0 - rng.uniform() * (1.0 - std::cos(max_angle)), phi = 2 * M_PI * rng.uniform();
  const double sin_t = std::sqrt(std::max(0.0, 1.0 - cos_t * cos_t));
  const Vec3 u = d.unitOrthogonal(), v = d.cross(u);
  return (cos_t * d + sin_t * (std::cos(phi) * u + std::sin(phi) * v)).normalized();
}

// The surface every 2 mm, for the clearance of the open gripper.
std::vector<Eigen::Vector3f> clearance_points(const geometry::TriangleMesh& mesh) {
  if (mesh.empty()) throw InputError("parameter", "mesh", "has no triangles");
  std::vector<Eigen::Vector3f> points;
  for (const auto& q : mesh.surface_points(0.002)) points.push_back(q.cast<float>());
  return points;
}

void check_antipodal_params(const AntipodalParams& p) {
  if (p.samples < 1 || p.approaches < 1 || p.approaches_kept < 1 || p.max_grasps < 1 || !(p.friction_cone_deg > 0) ||
      !(p.depth >= 0) || !(p.opening_margin >= 0) || !(p.min_margin >= 0) || !(p.min_width > 0))
    throw InputError("parameter", "antipodal", "samples, approaches, max_grasps, friction cone and min_width must be > 0");
  if (!(p.max_tilt_deg >= 0) || !(p.max_tilt_deg < p.friction_cone_deg))
    throw InputError("parameter", "antipodal.max_tilt_deg", "must be in [0, friction_cone_deg)");
  if (!p.wall_normal.allFinite() || (p.wall_normal.squaredNorm() > 0 && std::abs(p.wall_normal.norm() - 1) > 1e-6) || !(p.max_wall_angle_deg >= 0))
    throw InputError("parameter", "antipodal.wall_normal", "must be zero or a unit vector, max_wall_angle_deg >= 0");
}

// The contact pairs of lines through the surface samples: along the inward normal, or (every
// other line) tilted within max_tilt_deg; across the walls only within max_wall_angle_deg of
// a wall's plane when a wall is given; inside the friction cone, and leaving the fingers room.
std::vector<ContactPair> contact_pairs(const render::RayCaster& caster, const std::vector<SurfacePoint>& surface, double extent,
                                       const geometry::GripperGeometry& gripper, const AntipodalParams& p, internal::Rng& rng) {
  const bool along_wall = p.wall_normal.squaredNorm() > 0;
  const double max_across_wall = std::sin(p.max_wall_angle_deg * M_PI / 180);
  const double cone = p.friction_cone_deg * M_PI / 180;
  std::vector<ContactPair> pairs;
  for (std::size_t i = 0; i < surface.size(); ++i) {
    const auto& s = surface[i];
    // Every other line along the inward normal itself: levelled across the faces of a part
    // lying flat (a slant of a few degrees puts one fingertip millimetres below the other).
    const Vec3 axis = i % 2 ? tilted(-s.n, p.max_tilt_deg * M_PI / 180, rng) : Vec3(-s.n);
    if (along_wall && std::abs(axis.dot(p.wall_normal)) > max_across_wall) continue;
    const double near_angle = std::acos(std::clamp(axis.dot(-s.n), -1.0, 1.0));
    const auto line = crossings(caster, s.p, axis, extent);
    // The far contacts: the first exit (a pinch across one wall, when the object goes on
    // behind a cavity) and the last (across the whole part).
    std::vector<std::size_t> exits;
    for (std::size_t k = 0; k < line.size(); ++k)
      if (line[k].leaving) exits.push_back(k);
    if (exits.size() > 2) exits = {exits.front(), exits.back()};
    for (std::size_t k : exits) {
      const double width = line[k].distance;
      const double far_angle = std::acos(std::clamp(line[k].normal.dot(axis), -1.0, 1.0));
      // The closed fingers must still squeeze: a width near the gripper's smallest gap is not grasped.
      if (std::max(near_angle, far_angle) > cone || width < std::max(p.min_width, gripper.min_opening + p.min_width)) continue;
      // The margin: the usual one, less where the gripper's opening or (a pinch) the cavity
      // behind the wall leaves less room for the inner finger.
      double margin = std::min(p.opening_margin, gripper.max_opening - width);
      if (k + 1 < line.size()) margin = std::min(margin, 2 * (line[k + 1].distance - width - gripper.finger_thickness - 0.001));
      if (margin < p.min_margin) continue;
      pairs.push_back({s.p, axis, width, margin, 1.0 - std::max(near_angle, far_angle) / cone});
    }
  }
  return pairs;
}

// Each closing direction in turn: the pairs grouped by direction (within 20 degrees either
// way), then the best of every group, the second best of every group, and so on. Else a part
// with two large parallel faces (a plate) fills the set with pinches across its thickness,
// none of which a part lying flat can be taken by.
std::vector<ContactPair> interleaved_by_direction(const std::vector<ContactPair>& pairs) {
  const double same = std::cos(20 * M_PI / 180);
  std::vector<Vec3> directions;
  std::vector<int> taken_of;  // per direction
  std::vector<std::pair<int, std::size_t>> order;  // (rank within its direction, quality order)
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    std::size_t d = 0;
    while (d < directions.size() && std::abs(directions[d].dot(pairs[i].axis)) < same) ++d;
    if (d == directions.size()) directions.push_back(pairs[i].axis), taken_of.push_back(0);
    order.emplace_back(taken_of[d]++, i);
  }
  std::sort(order.begin(), order.end());
  std::vector<ContactPair> interleaved;
  for (const auto& o : order) interleaved.push_back(pairs[o.second]);
  return interleaved;
}

// Of the clear approaches (at least one), the first and those furthest from the ones taken.
std::vector<Grasp> spread_approaches(const std::vector<Grasp>& clear, int count) {
  std::vector<Grasp> taken{clear.front()};
  while (static_cast<int>(taken.size()) < std::min<int>(count, static_cast<int>(clear.size()))) {
    const auto closeness = [&](const Grasp& g) {  // cos of the angle to the nearest taken approach
      double cos_nearest = -1;
      for (const auto& t : taken) cos_nearest = std::max(cos_nearest, t.T_object_tool.linear().col(2).dot(g.T_object_tool.linear().col(2)));
      return cos_nearest;
    };
    taken.push_back(*std::min_element(clear.begin(), clear.end(),
                                      [&](const Grasp& a, const Grasp& b) { return closeness(a) < closeness(b); }));
  }
  return taken;
}

}  // namespace

GraspSampler::GraspSampler(geometry::TriangleMesh mesh) : mesh_(std::move(mesh)), surface_(clearance_points(mesh_)) {}

std::vector<Grasp> antipodal_grasps(const geometry::TriangleMesh& mesh, const geometry::GripperGeometry& gripper,
                                    const AntipodalParams& params) {
  return GraspSampler(mesh).antipodal(gripper, params);
}

std::vector<Grasp> GraspSampler::antipodal(const geometry::GripperGeometry& gripper, const AntipodalParams& p) const {
  const geometry::TriangleMesh& mesh = mesh_;
  check_antipodal_params(p);
  render::RayCaster caster;
  caster.add(mesh, Pose::Identity(), 0);
  caster.commit();
  internal::Rng rng(p.seed);
  const auto surface = sample_surface(mesh, p.samples, rng);
  auto pairs = contact_pairs(caster, surface, mesh.bounds().diagonal().norm(), gripper, p, rng);
  std::stable_sort(pairs.begin(), pairs.end(), [](const ContactPair& a, const ContactPair& b) { return a.quality > b.quality; });
  pairs = interleaved_by_direction(pairs);

  std::vector<Grasp> out;
  std::vector<std::pair<Vec3, Vec3>> kept;  // centre and axis of the contact pairs taken
  for (const auto& c : pairs) {
    const Vec3 centre = c.near + c.axis * (c.width / 2);
    const bool similar = std::any_of(kept.begin(), kept.end(), [&](const std::pair<Vec3, Vec3>& k) {
      return (k.first - centre).norm() < p.min_separation && std::abs(k.second.dot(c.axis)) > std::cos(20 * M_PI / 180);
    });
    if (similar) continue;
    // The clear approaches around the line.
    const double opening = c.width + c.margin;
    const Vec3 u = c.axis.unitOrthogonal(), v = c.axis.cross(u);
    const double phase = rng.uniform() * 2 * M_PI / p.approaches;
    std::vector<Grasp> clear;
    for (int k = 0; k < p.approaches; ++k) {
      const double theta = phase + 2 * M_PI * k / p.approaches;
      const Vec3 approach = std::cos(theta) * u + std::sin(theta) * v;
      Grasp g{tool_pose(centre + p.depth * approach, approach, c.axis, "antipodal"), opening, p.depth, c.quality};
      if (gripper_clear(g.T_object_tool, gripper, opening, surface_, 0.001)) clear.push_back(g);
    }
    if (clear.empty()) continue;
    kept.emplace_back(centre, c.axis);
    for (const auto& g : spread_approaches(clear, p.approaches_kept)) {
      if (static_cast<int>(out.size()) == p.max_grasps) return out;
      out.push_back(g);
    }
  }
  return out;
}

std::vector<Grasp> wall_grasps(const geometry::TriangleMesh& mesh, const geometry::GripperGeometry& gripper, const geometry::Bin& bin,
                               const Pose& T_world_object, const WallGraspParams& params) {
  return GraspSampler(mesh).wall_grasps(gripper, bin, T_world_object, params);
}

std::vector<Grasp> GraspSampler::wall_grasps(const geometry::GripperGeometry& gripper, const geometry::Bin& bin, const Pose& T_world_object,
                                             const WallGraspParams& params) const {
  const geometry::TriangleMesh& mesh = mesh_;
  if (!(params.near_distance >= 0) || params.grasps_per_wall < 1)
    throw InputError("parameter", "wall_grasps", "near_distance must be >= 0 and grasps_per_wall >= 1");
  const double near = params.near_distance > 0 ? params.near_distance : gripper.max_opening / 2 + gripper.finger_thickness;
  const Pose T_bin_object = bin.T_world_bin.inverse() * T_world_object;
  // The object's gap to each wall, from its vertices.
  std::array<double, 4> gap{1e18, 1e18, 1e18, 1e18};
  for (const auto& v : mesh.vertices) {
    const auto g = bin.wall_gaps(T_bin_object * v);
    for (int w = 0; w < 4; ++w) gap[w] = std::min(gap[w], g[w]);
  }
  std::vector<Grasp> out;
  for (int w = 0; w < 4; ++w) {
    if (gap[w] > near) continue;
    AntipodalParams p = params.antipodal;
    p.wall_normal = T_bin_object.linear().transpose() * -geometry::Bin::wall_inward(w);
    p.max_grasps = params.grasps_per_wall;
    const auto along = antipodal(gripper, p);
    out.insert(out.end(), along.begin(), along.end());
  }
  return out;
}

}  // namespace binpick::planning
