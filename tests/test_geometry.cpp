// Geometry: polyhedra, icosphere, meshes, procedural parts, mesh files — against analytic values.
#include <algorithm>
#include <cmath>
#include <fstream>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/scene.h>
#include <gtest/gtest.h>

#include "binpick/error.hpp"
#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/geometry/polyhedron.hpp"
#include "binpick/io/mesh_io.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace bg = binpick::geometry;
using binpick::Vec3;

namespace {
constexpr double kPi = 3.14159265358979323846;

// Area of a regular n-gon with circumradius r: the lathe's exact cross-section.
double ngon_area(int n, double r) { return 0.5 * n * r * r * std::sin(2 * kPi / n); }
}  // namespace

class PolyhedronTest : public ::testing::TestWithParam<int> {};

TEST_P(PolyhedronTest, FaceNormalsAreUnitRegularAndSumToZero) {
  const int n = GetParam();
  const auto normals = bg::regular_polyhedron_face_normals(n);
  ASSERT_EQ(static_cast<int>(normals.size()), n);
  Vec3 sum = Vec3::Zero();
  for (const auto& v : normals) {
    EXPECT_NEAR(v.norm(), 1.0, 1e-12);
    sum += v;
  }
  EXPECT_LT(sum.norm(), 1e-12);
  // Regular: every face has the same angle to its nearest neighbour faces.
  double nearest_first = 0.0;
  for (std::size_t i = 0; i < normals.size(); ++i) {
    double best = -2.0;
    for (std::size_t j = 0; j < normals.size(); ++j)
      if (i != j) best = std::max(best, normals[i].dot(normals[j]));
    if (i == 0) nearest_first = best;
    EXPECT_NEAR(best, nearest_first, 1e-12);
    for (std::size_t j = 0; j < i; ++j) EXPECT_LT(normals[i].dot(normals[j]), 1.0 - 1e-6) << "duplicate normal";
  }
}

INSTANTIATE_TEST_SUITE_P(AllPlatonicSolids, PolyhedronTest, ::testing::Values(4, 6, 8, 12, 20));

TEST(Polyhedron, RejectsNonPlatonicFaceCounts) {
  for (int n : {0, 3, 5, 7, 10, 24}) EXPECT_THROW(bg::regular_polyhedron_face_normals(n), binpick::InputError);
}

TEST(Icosphere, Level1Has42UnitVertices) {
  const auto sphere = bg::icosphere(1);
  ASSERT_EQ(sphere.vertices.size(), 42u);
  EXPECT_EQ(sphere.triangles.size(), 80u);
  for (const auto& v : sphere.vertices) EXPECT_NEAR(v.norm(), 1.0, 1e-12);
  EXPECT_TRUE(sphere.is_watertight());
  EXPECT_GT(sphere.volume(), 0.0);
  EXPECT_EQ(bg::icosphere(0).vertices.size(), 12u);
  EXPECT_EQ(bg::icosphere(2).vertices.size(), 162u);
  EXPECT_THROW(bg::icosphere(-1), binpick::InputError);
}

TEST(TriangleMesh, BoxHasAnalyticVolumeAreaAndDiameter) {
  const auto box = bg::box_mesh({0.1, 0.2, 0.3});
  EXPECT_TRUE(box.is_watertight());
  EXPECT_NEAR(box.volume(), 0.2 * 0.4 * 0.6, 1e-12);
  EXPECT_NEAR(box.surface_area(), 2 * (0.2 * 0.4 + 0.2 * 0.6 + 0.4 * 0.6), 1e-12);
  EXPECT_NEAR(box.diameter(), 2 * std::sqrt(0.01 + 0.04 + 0.09), 1e-12);
  binpick::Pose T = binpick::Pose::Identity();
  T.rotate(Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()));
  T.pretranslate(Vec3(1, -2, 0.5));
  EXPECT_NEAR(box.transformed(T).volume(), box.volume(), 1e-12);
  EXPECT_FALSE(bg::TriangleMesh{}.is_watertight());
}

TEST(TriangleMesh, OpenMeshIsNotWatertight) {
  auto box = bg::box_mesh({1, 1, 1});
  box.triangles.pop_back();
  EXPECT_FALSE(box.is_watertight());
}

class PartTest : public ::testing::TestWithParam<std::string> {};

TEST_P(PartTest, IsWatertightOutwardCentredWithPrimitives) {
  const auto part = bg::make_part(GetParam());
  EXPECT_EQ(part.name, GetParam());
  EXPECT_TRUE(part.mesh.is_watertight());
  EXPECT_GT(part.mesh.volume(), 0.0);
  EXPECT_LT(part.mesh.bounds().center().norm(), 1e-12);
  EXPECT_FALSE(part.primitives.empty());
  EXPECT_GT(part.mesh.diameter(), 0.02);
  EXPECT_LT(part.mesh.diameter(), 0.15);
  // Every primitive's centre lies inside the mesh's bounding box.
  auto box = part.mesh.bounds();
  box.extend(box.min() - Vec3::Constant(1e-9));
  box.extend(box.max() + Vec3::Constant(1e-9));
  for (const auto& p : part.primitives) EXPECT_TRUE(box.contains(p.T_parent_primitive.translation()));
}

INSTANTIATE_TEST_SUITE_P(AllParts, PartTest, ::testing::ValuesIn(bg::part_names()));

TEST_P(PartTest, SeededDimensionsGiveRealisticWatertightParts) {
  const auto nominal = bg::make_part(GetParam());
  std::vector<std::vector<std::pair<std::string, double>>> seen;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    const auto part = bg::make_part(GetParam(), seed);
    EXPECT_TRUE(part.mesh.is_watertight()) << "seed " << seed;
    EXPECT_GT(part.mesh.volume(), 0.0) << "seed " << seed;
    EXPECT_GT(part.mesh.diameter(), 0.015) << "seed " << seed;
    EXPECT_LT(part.mesh.diameter(), 0.13) << "seed " << seed << ": fits the 10 cm gripper lengthwise";
    EXPECT_LT(part.mesh.bounds().center().norm(), 1e-12);
    auto box = part.mesh.bounds();
    box.extend(box.min() - Vec3::Constant(1e-9));
    box.extend(box.max() + Vec3::Constant(1e-9));
    for (const auto& p : part.primitives) EXPECT_TRUE(box.contains(p.T_parent_primitive.translation())) << "seed " << seed;
    ASSERT_EQ(part.dimensions.size(), nominal.dimensions.size());
    EXPECT_EQ(bg::make_part(GetParam(), seed).mesh.vertices, part.mesh.vertices) << "same seed, same part";
    seen.push_back(part.dimensions);
  }
  std::sort(seen.begin(), seen.end());
  EXPECT_GT(std::unique(seen.begin(), seen.end()) - seen.begin(), 8) << "seeds draw different dimensions";
}

TEST(Parts, ZooVolumesAreAnalytic) {
  const bg::UChannelParams u;
  EXPECT_NEAR(bg::make_u_channel(u).mesh.volume(), (u.width * u.thickness + 2 * (u.height - u.thickness) * u.thickness) * u.length,
              1e-12);
  const bg::IBeamParams i;
  EXPECT_NEAR(bg::make_i_beam(i).mesh.volume(),
              (2 * i.width * i.flange_thickness + (i.height - 2 * i.flange_thickness) * i.web_thickness) * i.length, 1e-12);
  const bg::WasherParams w;
  EXPECT_NEAR(bg::make_washer(w).mesh.volume(),
              (ngon_area(w.segments, w.outer_radius) - ngon_area(w.segments, w.inner_radius)) * w.thickness, 1e-12);
  const bg::HexNutParams n;
  const double hex = 2 * std::sqrt(3.0) * std::pow(n.across_flats / 2, 2);
  EXPECT_NEAR(bg::make_hex_nut(n).mesh.volume(), (hex - ngon_area(n.segments, n.bore_radius)) * n.height, 1e-12);
  const bg::PlateWithHolesParams plate;
  EXPECT_NEAR(bg::make_plate_with_holes(plate).mesh.volume(),
              (plate.length * plate.width - plate.holes * ngon_area(plate.segments, plate.hole_radius)) * plate.thickness, 1e-12);
  const bg::BoltFlangeParams f;
  EXPECT_NEAR(bg::make_bolt_flange(f).mesh.volume(),
              (ngon_area(4 * 2 * (f.segments / 4), f.outer_radius) - ngon_area(4 * (f.segments / 4), f.bore_radius) -
               f.bolt_holes * ngon_area(f.segments, f.bolt_hole_radius)) *
                  f.thickness,
              1e-12);
  const bg::CupParams c;  // outer solid less the inner cylinder
  EXPECT_NEAR(bg::make_cup(c).mesh.volume(),
              ngon_area(c.segments, c.radius) * c.height -
                  ngon_area(c.segments, c.radius - c.wall_thickness) * (c.height - c.bottom_thickness),
              1e-12);
}

TEST(Parts, LBracketVolumeIsAnalytic) {
  const bg::LBracketParams p;
  const auto part = bg::make_l_bracket(p);
  const double area = p.leg_a * p.thickness + (p.leg_b - p.thickness) * p.thickness;
  EXPECT_NEAR(part.mesh.volume(), area * p.width, 1e-12);
  double boxes = 0;
  for (const auto& b : part.primitives) boxes += 8 * b.size.prod();
  EXPECT_NEAR(boxes, area * p.width, 1e-12);
}

TEST(Parts, HexBoltVolumeIsAnalytic) {
  const bg::HexBoltParams p;
  const auto part = bg::make_hex_bolt(p);
  const double hex_area = 1.5 * std::sqrt(3.0) * std::pow(p.head_across_flats / std::sqrt(3.0), 2);
  const double expected = hex_area * p.head_height + ngon_area(p.segments, p.shank_radius) * p.shank_length;
  EXPECT_NEAR(part.mesh.volume(), expected, 1e-12);
}

TEST(Parts, FlangedCylinderVolumeIsAnalytic) {
  const bg::FlangedCylinderParams p;
  const auto part = bg::make_flanged_cylinder(p);
  const int n = p.segments;
  const double expected = ngon_area(n, p.flange_radius) * p.flange_thickness +
                          ngon_area(n, p.body_radius) * (p.body_length - p.flange_thickness) -
                          ngon_area(n, p.bore_radius) * p.body_length;
  EXPECT_NEAR(part.mesh.volume(), expected, 1e-12);
}

TEST(Parts, PipeElbowVolumeMatchesPappus) {
  // Pappus: the swept annulus times the centre line's length (polygonal arc, so a tolerance).
  const bg::PipeElbowParams p;
  const auto part = bg::make_pipe_elbow(p);
  const double annulus = ngon_area(p.segments, p.outer_radius) - ngon_area(p.segments, p.outer_radius - p.wall_thickness);
  const double length = p.bend_radius * p.bend_angle_deg * kPi / 180 + 2 * p.straight_length;
  EXPECT_NEAR(part.mesh.volume(), annulus * length, 0.01 * annulus * length);
}

TEST(Parts, RejectBadParameters) {
  EXPECT_THROW(bg::make_part("teapot"), binpick::InputError);
  bg::HexBoltParams bolt;
  bolt.segments = 20;
  EXPECT_THROW(bg::make_hex_bolt(bolt), binpick::InputError);
  bg::LBracketParams bracket;
  bracket.thickness = 0.0;
  EXPECT_THROW(bg::make_l_bracket(bracket), binpick::InputError);
  // Degenerate zoo dimensions name their field.
  auto field_of = [](auto make, auto params) {
    try {
      make(params);
    } catch (const binpick::InputError& e) {
      return e.field();
    }
    return std::string("(no error)");
  };
  bg::UChannelParams u;
  u.thickness = u.width;
  EXPECT_EQ(field_of(bg::make_u_channel, u), "thickness");
  bg::WasherParams w;
  w.inner_radius = w.outer_radius;
  EXPECT_EQ(field_of(bg::make_washer, w), "inner_radius");
  bg::PlateWithHolesParams plate;
  plate.hole_radius = plate.width;
  EXPECT_EQ(field_of(bg::make_plate_with_holes, plate), "hole_radius");
  bg::SpurGearParams gear;
  gear.teeth = 3;
  EXPECT_EQ(field_of(bg::make_spur_gear, gear), "teeth");
  bg::CupParams cup;
  cup.wall_thickness = cup.radius;
  EXPECT_EQ(field_of(bg::make_cup, cup), "wall_thickness");
}

TEST(MeshIo, StlRoundTripAndUnitScale) {
  const binpick::test::TempDir dir;
  const auto part = bg::make_part("hex_bolt");
  binpick::io::save_stl(part.mesh, dir.path() / "bolt.stl");
  const auto loaded = binpick::io::load_mesh(dir.path() / "bolt.stl");
  EXPECT_EQ(loaded.triangles.size(), part.mesh.triangles.size());
  EXPECT_TRUE(loaded.is_watertight());  // identical vertices were joined again
  EXPECT_NEAR(loaded.volume(), part.mesh.volume(), 1e-6 * part.mesh.volume());
  EXPECT_TRUE(loaded.bounds().min().isApprox(part.mesh.bounds().min(), 1e-6));
  const auto in_mm = binpick::io::load_mesh(dir.path() / "bolt.stl", 1000.0);
  EXPECT_NEAR(in_mm.bounds().sizes().x(), 1000.0 * loaded.bounds().sizes().x(), 1e-3);
}

TEST(MeshIo, ObjWithSeveralMeshesGivesParts) {
  const binpick::test::TempDir dir;
  std::ofstream obj(dir.path() / "two.obj");
  obj << "o first\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
      << "o second\nv 2 0 0\nv 3 0 0\nv 2 1 0\nv 2 0 1\nf 5 7 6\nf 5 6 8\nf 5 8 7\nf 6 7 8\n";
  obj.close();
  const auto parts = binpick::io::load_mesh_parts(dir.path() / "two.obj", 0.5);
  ASSERT_EQ(parts.size(), 2u);
  for (const auto& p : parts) EXPECT_NEAR(std::abs(p.volume()), 0.125 / 6.0, 1e-12);
  EXPECT_NEAR(binpick::io::load_mesh(dir.path() / "two.obj", 0.5).bounds().max().x(), 1.5, 1e-12);
}

TEST(MeshIo, PlyAndDaeLoad) {
  const binpick::test::TempDir dir;
  std::ofstream ply(dir.path() / "tet.ply");
  ply << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
      << "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
      << "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  ply.close();
  const auto tet = binpick::io::load_mesh(dir.path() / "tet.ply");
  EXPECT_NEAR(tet.volume(), 1.0 / 6.0, 1e-9);
  // DAE: export the tetrahedron through assimp's Collada exporter and read it back.
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile((dir.path() / "tet.ply").string(), 0);
  ASSERT_NE(scene, nullptr);
  Assimp::Exporter exporter;
  ASSERT_EQ(exporter.Export(scene, "collada", (dir.path() / "tet.dae").string()), aiReturn_SUCCESS);
  const auto dae = binpick::io::load_mesh(dir.path() / "tet.dae");
  EXPECT_NEAR(std::abs(dae.volume()), 1.0 / 6.0, 1e-6);
}

TEST(MeshIo, YcbConvexDecompositionHasSeveralParts) {
  BINPICK_REQUIRE_REAL_DATA("objects/ycb/YcbMustardBottle/collision_vhacd.obj");
  const auto parts = binpick::io::load_mesh_parts(external_path);
  EXPECT_GT(parts.size(), 1u);
  const auto visual = binpick::io::load_mesh(external_path.parent_path() / "textured_simple_reoriented.obj");
  EXPECT_GT(visual.diameter(), 0.1);  // a mustard bottle is about 0.2 m tall, in metres
  EXPECT_LT(visual.diameter(), 0.3);
}

TEST(MeshIo, BadFilesGiveInputErrors) {
  const binpick::test::TempDir dir;
  EXPECT_THROW(binpick::io::load_mesh(dir.path() / "missing.stl"), binpick::InputError);
  std::ofstream(dir.path() / "garbage.stl") << "this is not a mesh";
  EXPECT_THROW(binpick::io::load_mesh(dir.path() / "garbage.stl"), binpick::InputError);
  std::ofstream(dir.path() / "empty.obj") << "# nothing\n";
  EXPECT_THROW(binpick::io::load_mesh(dir.path() / "empty.obj"), binpick::InputError);
  EXPECT_THROW(binpick::io::load_mesh(dir.path() / "missing.stl", -1.0), binpick::InputError);
}

TEST(MeshIo, BundledPartFilesMatchTheGenerator) {
  // data/objects/*.stl are written by `binpick parts --out data/objects`.
  for (const auto& name : bg::part_names()) {
    const auto file = binpick::test::kDataDir / "objects" / (name + ".stl");
    ASSERT_TRUE(std::filesystem::exists(file)) << file;
    const auto loaded = binpick::io::load_mesh(file);
    const auto generated = bg::make_part(name).mesh;
    EXPECT_TRUE(loaded.is_watertight()) << name;
    EXPECT_NEAR(loaded.volume(), generated.volume(), 1e-5 * generated.volume()) << name;
    EXPECT_NEAR(loaded.diameter(), generated.diameter(), 1e-6) << name;
  }
}

TEST(MeshIo, RealColladaRobotMeshLoadsInMetres) {
  BINPICK_REQUIRE_REAL_DATA("robots/nextage_description/urdf/meshes/LARM_JOINT1_Link_mesh.dae");
  const auto mesh = binpick::io::load_mesh(external_path);
  EXPECT_GT(mesh.triangles.size(), 100u);
  // A Nextage upper-arm link is centimetres to decimetres long, whatever the DAE's unit tag.
  EXPECT_GT(mesh.bounds().sizes().maxCoeff(), 0.02);
  EXPECT_LT(mesh.bounds().sizes().maxCoeff(), 0.5);
}

TEST(Bin, WallGapsAndInwardNormalsOfEachInnerWall) {
  bg::Bin bin;  // 40 x 30 cm inside
  const auto gaps = bin.wall_gaps(binpick::Vec3(0.15, -0.1, 0.02));
  const std::array<double, 4> expected{0.05, 0.35, 0.25, 0.05};  // +x, -x, +y, -y
  for (int w = 0; w < 4; ++w) {
    EXPECT_NEAR(gaps[w], expected[w], 1e-12) << w;
    // A step along the inward normal widens that wall's gap by the step.
    const auto further = bin.wall_gaps(binpick::Vec3(0.15, -0.1, 0.02) + 0.01 * bg::Bin::wall_inward(w));
    EXPECT_NEAR(further[w], expected[w] + 0.01, 1e-12) << w;
  }
  EXPECT_LT(bin.wall_gaps(binpick::Vec3(0.21, 0, 0))[0], 0) << "beyond the +x wall";
}
