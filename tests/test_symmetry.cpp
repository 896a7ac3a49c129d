// Symmetry groups found from meshes, against the groups known by hand, and the
// symmetry-aware pose errors (ADD under the group, BOP's MSSD and MSPD) of known pose errors.
#include <cmath>
#include <initializer_list>
#include <map>

#include <gtest/gtest.h>

#include "binpick/error.hpp"
#include "binpick/eval/pose_metrics.hpp"
#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/geometry/symmetry.hpp"

namespace bg = binpick::geometry;
namespace bp = binpick::eval;
using binpick::Pose;
using binpick::Vec3;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

Pose turn(const Vec3& axis, double angle) {
  Pose T = Pose::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  return T;
}

// Whether `found` holds a rotation within 0.5 degrees of R (and no translation beyond 1e-6 m).
bool contains(const std::vector<Pose>& found, const Pose& T) {
  for (const auto& F : found)
    if (Eigen::AngleAxisd(F.linear().transpose() * T.linear()).angle() < 0.5 * kDeg &&
        (F.translation() - T.translation()).norm() < 1e-6)
      return true;
  return false;
}

std::vector<Eigen::Vector3f> points_of(const bg::TriangleMesh& mesh) {
  std::vector<Eigen::Vector3f> points;
  for (const auto& v : mesh.surface_points(0.002)) points.push_back(v.cast<float>());
  return points;
}
}  // namespace

TEST(Symmetry, BoxHasTheHalfTurnsAboutItsAxes) {
  const auto s = bg::detect_symmetries(bg::box_mesh({0.03, 0.02, 0.01}));
  EXPECT_TRUE(s.continuous.empty());
  ASSERT_EQ(s.discrete.size(), 3u);
  for (const Vec3& axis : std::initializer_list<Vec3>{Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()}) EXPECT_TRUE(contains(s.discrete, turn(axis, kPi)));
}

TEST(Symmetry, CubeHasTheOctahedralGroup) {
  const auto s = bg::detect_symmetries(bg::box_mesh({0.02, 0.02, 0.02}));
  ASSERT_EQ(s.discrete.size(), 23u);  // 24 rotations
  for (const Vec3& axis : std::initializer_list<Vec3>{Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()}) EXPECT_TRUE(contains(s.discrete, turn(axis, kPi / 2)));
  EXPECT_TRUE(contains(s.discrete, turn(Vec3(1, 1, 1), 2 * kPi / 3)));
  EXPECT_TRUE(contains(s.discrete, turn(Vec3(1, 1, 0), kPi)));
}

TEST(Symmetry, CylinderTurnsFreelyAndFlips) {
  bg::WasherParams p;  // a ring: a hollow cylinder
  const auto part = bg::make_washer(p);
  const auto s = bg::detect_symmetries(part.mesh);
  ASSERT_EQ(s.continuous.size(), 1u);
  EXPECT_NEAR(std::abs(s.continuous[0].axis.z()), 1.0, 1e-9);
  EXPECT_LT(s.continuous[0].offset.head<2>().norm(), 1e-9) << "the axis passes through the centre";
  ASSERT_EQ(s.discrete.size(), 1u);  // and a half turn across it
  EXPECT_NEAR(Eigen::AngleAxisd(s.discrete[0].linear()).angle(), kPi, 1e-9);
  EXPECT_NEAR(Eigen::AngleAxisd(s.discrete[0].linear()).axis().z(), 0.0, 1e-9);
  // A stepped shaft turns freely but does not flip (its ends differ).
  const auto shaft = bg::detect_symmetries(bg::make_stepped_shaft().mesh);
  EXPECT_EQ(shaft.continuous.size(), 1u);
  EXPECT_TRUE(shaft.discrete.empty());
}

TEST(Symmetry, HexNutHasTheDihedralGroupOfTwelve) {
  const auto s = bg::detect_symmetries(bg::make_hex_nut().mesh);
  EXPECT_TRUE(s.continuous.empty());
  ASSERT_EQ(s.discrete.size(), 11u);
  for (int k = 1; k < 6; ++k) EXPECT_TRUE(contains(s.discrete, turn(Vec3::UnitZ(), k * kPi / 3))) << k;
  for (int k = 0; k < 6; ++k)
    EXPECT_TRUE(contains(s.discrete, turn(Vec3(std::cos(k * kPi / 6), std::sin(k * kPi / 6), 0), kPi))) << k;
  EXPECT_FALSE(contains(s.discrete, turn(Vec3::UnitZ(), kPi / 6))) << "30 degrees is not a symmetry of a hexagon";
}

TEST(Symmetry, AngleProfileFlipsOnlyWithEqualLegs) {
  EXPECT_TRUE(bg::detect_symmetries(bg::make_l_bracket().mesh).empty()) << "legs of 6 and 4 cm";
  bg::LBracketParams equal;
  equal.leg_b = equal.leg_a;
  const auto part = bg::make_l_bracket(equal);
  const auto s = bg::detect_symmetries(part.mesh);
  ASSERT_EQ(s.discrete.size(), 1u);  // the half turn about the diagonal of the profile
  const Eigen::AngleAxisd flip(s.discrete[0].linear());
  EXPECT_NEAR(flip.angle(), kPi, 1e-6);
  EXPECT_NEAR(std::abs(flip.axis().dot(Vec3(1, 1, 0).normalized())), 1.0, 1e-4);
}

TEST(Symmetry, TriangleSoupStillGivesTheGroupOfItsSurface) {
  // The box as unconnected triangles (as an STL without shared vertices may come): not
  // watertight, the same surface.
  const auto box = bg::box_mesh({0.03, 0.02, 0.01});
  bg::TriangleMesh soup;
  for (const auto& t : box.triangles) {
    const int base = static_cast<int>(soup.vertices.size());
    for (int k = 0; k < 3; ++k) soup.vertices.push_back(box.vertices[static_cast<std::size_t>(t[k])]);
    soup.triangles.emplace_back(base, base + 1, base + 2);
  }
  ASSERT_FALSE(soup.is_watertight());
  EXPECT_EQ(bg::detect_symmetries(soup).discrete.size(), 3u);
  auto open = box;
  open.triangles.pop_back();  // half a face missing: that surface has lost its symmetry
  EXPECT_TRUE(bg::detect_symmetries(open).discrete.empty());
  EXPECT_THROW(bg::detect_symmetries(bg::TriangleMesh{}), binpick::InputError);
}

TEST(Symmetry, TransformationsAreDiscretizedAsBopDoes) {
  const auto part = bg::make_washer();
  const auto s = bg::detect_symmetries(part.mesh);
  const auto all = s.transformations(0.01);
  ASSERT_EQ(all.size(), 2u * 315u);  // {identity, flip} x ceil(pi / 0.01) angles
  EXPECT_TRUE(all.front().isApprox(Pose::Identity()));
  const double tolerance = 0.01 * part.mesh.diameter();
  for (std::size_t i = 0; i < all.size(); i += 37) EXPECT_LT(bg::symmetry_deviation(part.mesh, all[i]), tolerance) << i;
  EXPECT_EQ(bg::Symmetries{}.transformations().size(), 1u);
}

// The group of every zoo family, nominal and with drawn dimensions: (discrete elements, continuous axes).
TEST(Symmetry, ZooPartsHaveTheirFamilysGroup) {
  const std::map<std::string, std::pair<int, int>> expected{
      {"pipe_elbow", {1, 0}},  {"l_bracket", {0, 0}},   {"hex_bolt", {5, 0}},      {"flanged_cylinder", {0, 1}},
      {"u_channel", {1, 0}},   {"t_profile", {1, 0}},   {"i_beam", {3, 0}},        {"z_bracket", {1, 0}},
      {"plate_with_holes", {3, 0}}, {"washer", {1, 1}}, {"hex_nut", {11, 0}},      {"stepped_shaft", {0, 1}},
      {"cup", {0, 1}}};
  for (const auto& [name, group] : expected)
    for (std::uint64_t seed : {0, 1, 2, 3}) {
      const auto part = seed ? bg::make_part(name, seed) : bg::make_part(name);
      const auto s = bg::detect_symmetries(part.mesh);
      EXPECT_EQ(static_cast<int>(s.discrete.size()), group.first) << name << " seed " << seed;
      EXPECT_EQ(static_cast<int>(s.continuous.size()), group.second) << name << " seed " << seed;
    }
  // Dihedral groups of the teeth and bolt holes.
  for (std::uint64_t seed : {1, 2, 3}) {
    const auto gear = bg::make_part("spur_gear", seed);
    EXPECT_EQ(static_cast<double>(bg::detect_symmetries(gear.mesh).discrete.size()), 2 * gear.dimensions[0].second - 1);
    const auto flange = bg::make_part("bolt_flange", seed);
    EXPECT_EQ(static_cast<double>(bg::detect_symmetries(flange.mesh).discrete.size()), 2 * flange.dimensions[3].second - 1);
  }
}

TEST(PoseMetrics, KnownErrorsUnderTheSymmetryGroup) {
  // A box turned half a turn about z is the same box: ADD sees 2 x its corners' radius, the
  // group sees nothing.
  const auto box = bg::box_mesh({0.03, 0.02, 0.01});
  const auto points = points_of(box);
  const auto group = bg::detect_symmetries(box).transformations();
  Pose truth = turn(Vec3(0.2, 1, 0.3), 0.7);
  truth.translation() = Vec3(0.1, -0.05, 0.6);
  const Pose flipped = truth * turn(Vec3::UnitZ(), kPi);
  EXPECT_GT(bp::add_error(points, flipped, truth), 0.02);
  EXPECT_LT(bp::add_symmetric_error(points, flipped, truth, group).error, 1e-9);
  EXPECT_LT(bp::mssd_error(box.vertices, flipped, truth, group), 1e-9);
  // A 5 mm shift: ADD and MSSD are 5 mm; seen head-on from a camera 0.6 m away, MSPD is
  // fx x 5 mm / the depth of the nearest vertex.
  Pose shifted = Pose::Identity(), level = Pose::Identity();
  level.translation() = Vec3(0, 0, 0.6);
  shifted.translation() = Vec3(0.005, 0, 0.6);
  EXPECT_NEAR(bp::add_symmetric_error(points, shifted, level, group).error, 0.005, 1e-9);
  EXPECT_NEAR(bp::mssd_error(box.vertices, shifted, level, group), 0.005, 1e-9);
  const binpick::geometry::Intrinsics k;
  EXPECT_NEAR(bp::mspd_error(box.vertices, k, shifted, level, group), k.fx * 0.005 / (0.6 - 0.01), 1e-6);
}

TEST(PoseMetrics, HexNutTurned30DegreesIsWrongUnderItsGroupButNotByAddS) {
  const auto nut = bg::make_hex_nut();
  const auto points = points_of(nut.mesh);
  const auto group = bg::detect_symmetries(nut.mesh).transformations();
  Pose truth = Pose::Identity();
  truth.translation() = Vec3(0, 0, 0.6);
  const Pose turned = truth * turn(Vec3::UnitZ(), 30 * kDeg);
  // The corners (circumradius R) move 2 R sin(15 deg) to the nearest symmetric copy.
  const double R = nut.dimensions[0].second / 2 / std::cos(kPi / 6);
  EXPECT_NEAR(bp::mssd_error(nut.mesh.vertices, turned, truth, group), 2 * R * std::sin(15 * kDeg), 1e-9);
  const double diameter = nut.mesh.diameter();
  EXPECT_GT(bp::add_symmetric_error(points, turned, truth, group).error, 0.1 * diameter) << "not recognized";
  EXPECT_LT(bp::adds_error(points, turned, truth), 0.1 * diameter) << "ADD-S would call it right";
  // Turned 60 degrees it is the same nut.
  const Pose sixty = truth * turn(Vec3::UnitZ(), 60 * kDeg);
  EXPECT_LT(bp::mssd_error(nut.mesh.vertices, sixty, truth, group), 1e-9);
  const auto best = bp::add_symmetric_error(points, sixty, truth, group);
  EXPECT_LT(best.error, 1e-9);
  EXPECT_LT(bp::rotation_error(sixty, best.T_truth), 1e-6) << "the nearest copy is the one turned by 60 degrees";
}

TEST(PoseMetrics, CylinderTurnedAboutItsAxisIsRightWithinTheDiscretization) {
  const auto washer = bg::make_washer();
  const auto group = bg::detect_symmetries(washer.mesh).transformations(0.01);
  Pose truth = Pose::Identity();
  truth.translation() = Vec3(0, 0, 0.6);
  const Pose turned = truth * turn(Vec3::UnitZ(), 1.234);
  // The nearest of the 315 discretized turns is within half a step, 0.005 x the diameter of the circle.
  EXPECT_LT(bp::mssd_error(washer.mesh.vertices, turned, truth, group), 0.005 * washer.mesh.diameter());
  // Tilted 10 degrees it is not.
  const Pose tilted = truth * turn(Vec3::UnitX(), 10 * kDeg);
  EXPECT_GT(bp::mssd_error(washer.mesh.vertices, tilted, truth, group), 0.1 * washer.dimensions[0].second);
}
