#include "binpick/planning/grasp.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include <Eigen/Geometry>

#include "../random.hpp"
#include "binpick/error.hpp"
#include "binpick/render/ray_caster.hpp"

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
  if (x >= inner && x <= outer && p.z() > -gripper.finger_length - margin) return true;  // a finger or its path
  return x <= outer && p.z() <= -gripper.finger_length + margin;                          // the palm and behind it
}

namespace {

struct SurfacePoint {
  Vec3 p, n;
};

// Area-weighted random points of the mesh with their face normals.
std::vector<SurfacePoint> sample_surface(const geometry::TriangleMesh& mesh, int count, detail::Rng& rng) {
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

struct Candidate {
  Grasp grasp;
  double cone_angle;  // [rad] of the far contact's normal from the closing axis
};

}  // namespace

std::vector<Grasp> antipodal_grasps(const geometry::TriangleMesh& mesh, const geometry::GripperGeometry& gripper,
                                    const AntipodalParams& p) {
  if (mesh.empty()) throw InputError("parameter", "mesh", "has no triangles");
  if (p.samples < 1 || p.approaches < 1 || p.max_grasps < 1 || !(p.friction_cone_deg > 0) || !(p.depth >= 0) ||
      !(p.opening_margin >= 0) || !(p.min_width > 0))
    throw InputError("parameter", "antipodal", "samples, approaches, max_grasps, friction cone and min_width must be > 0");
  render::RayCaster caster;
  caster.add(mesh, Pose::Identity(), 0);
  caster.commit();
  detail::Rng rng(p.seed);
  const auto surface = sample_surface(mesh, p.samples, rng);
  const auto samples = mesh.surface_points(0.002);
  const double cone = p.friction_cone_deg * M_PI / 180;
  const double extent = mesh.bounds().diagonal().norm();

  std::vector<Candidate> candidates;
  for (const auto& s : surface) {
    const Vec3 axis = -s.n;  // into the object: the closing axis
    // The far contact: where the line leaves the object for the last time (a tube is
    // grasped across its outside, not across its wall).
    constexpr double kStart = 1e-6;  // [m] past each surface, so that the ray leaves it
    std::optional<render::RayCaster::Hit> exit;
    double travelled = kStart;
    for (int crossing = 0; crossing < 16; ++crossing) {
      const auto hit = caster.intersect(s.p + travelled * axis, axis, extent + 0.01);
      if (!hit) break;
      travelled += hit->distance;
      if (hit->normal.dot(axis) > 0) exit = render::RayCaster::Hit{travelled, hit->id, hit->normal};
      travelled += kStart;
    }
    if (!exit) continue;
    const double angle = std::acos(std::clamp(exit->normal.dot(axis), -1.0, 1.0));
    const double width = exit->distance;
    if (angle > cone || width < p.min_width || width + p.opening_margin > gripper.max_opening) continue;
    const double opening = width + p.opening_margin;
    const Vec3 centre = s.p + axis * (width / 2);
    Vec3 u = axis.unitOrthogonal(), v = axis.cross(u);
    const double phase = rng.uniform() * 2 * M_PI / p.approaches;
    for (int k = 0; k < p.approaches; ++k) {
      const double theta = phase + 2 * M_PI * k / p.approaches;
      const Vec3 approach = std::cos(theta) * u + std::sin(theta) * v;
      Grasp g{tool_pose(centre + p.depth * approach, approach, axis, "antipodal"), opening, p.depth};
      const Pose T_tool_object = g.T_object_tool.inverse();
      const bool clear = std::none_of(samples.begin(), samples.end(), [&](const Vec3& q) {
        return blocks_gripper(T_tool_object * q, gripper, opening, 0.001);
      });
      if (clear) candidates.push_back({g, angle});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(), [](const Candidate& a, const Candidate& b) { return a.cone_angle < b.cone_angle; });
  std::vector<Grasp> out;
  for (const auto& c : candidates) {
    const auto similar = [&](const Grasp& g) {
      const Mat3 &A = g.T_object_tool.linear(), &B = c.grasp.T_object_tool.linear();
      return (g.T_object_tool.translation() - c.grasp.T_object_tool.translation()).norm() < p.min_separation &&
             std::abs(A.col(0).dot(B.col(0))) > std::cos(20 * M_PI / 180) && A.col(2).dot(B.col(2)) > std::cos(30 * M_PI / 180);
    };
    if (std::none_of(out.begin(), out.end(), similar)) out.push_back(c.grasp);
    if (static_cast<int>(out.size()) == p.max_grasps) break;
  }
  return out;
}

}  // namespace binpick::planning
