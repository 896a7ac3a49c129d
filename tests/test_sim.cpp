// The simulated cell: piles at rest inside the bin, reproducible, and picks that only disturb
// the neighbourhood of the target.
#include <cmath>

#include <gtest/gtest.h>

#include "binpick/error.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/sim/bin_physics.hpp"
#include "test_paths.hpp"

namespace bg = binpick::geometry;
namespace bs = binpick::sim;

namespace {

bg::ObjectModel part_model(const std::string& name) {
  auto part = bg::make_part(name);
  bg::ObjectModel m;
  m.name = part.name;
  m.mesh = part.mesh;
  m.collision = part.primitives;
  m.density = 2700;
  return m;
}

bg::Bin default_bin() {
  bg::Bin bin;
  bin.T_world_bin.translation().z() = bin.wall_thickness;
  return bin;
}

double rotation_angle(const binpick::Pose& a, const binpick::Pose& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

}  // namespace

class DropTest : public ::testing::TestWithParam<std::string> {};

TEST_P(DropTest, PileComesToRestInsideTheBin) {
  bs::BinPhysics sim(default_bin(), bg::Table{}, part_model(GetParam()));
  const auto drop = sim.drop(12, 3);
  EXPECT_TRUE(drop.settle.at_rest);
  EXPECT_TRUE(drop.escaped.empty());
  const auto objects = sim.objects();
  EXPECT_EQ(objects.size() + drop.escaped.size(), 12u);
  const auto bin = default_bin();
  for (const auto& o : objects) {
    // Every vertex inside the bin's inner volume (a little contact penetration allowed).
    for (const auto& v : sim.object_model().mesh.vertices)
      ASSERT_TRUE(bin.contains(o.T_world_object * v, 0.003)) << "object " << o.id;
  }
}

INSTANTIATE_TEST_SUITE_P(AllParts, DropTest, ::testing::ValuesIn(bg::part_names()));

TEST(BinPhysics, SameSeedSamePoses) {
  bs::BinPhysics a(default_bin(), bg::Table{}, part_model("hex_bolt"));
  bs::BinPhysics b(default_bin(), bg::Table{}, part_model("hex_bolt"));
  a.drop(8, 11);
  b.drop(8, 11);
  const auto pa = a.objects(), pb = b.objects();
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pa[i].id, pb[i].id);
    EXPECT_TRUE(pa[i].T_world_object.isApprox(pb[i].T_world_object, 1e-12));
  }
  bs::BinPhysics c(default_bin(), bg::Table{}, part_model("hex_bolt"));
  c.drop(8, 12);
  EXPECT_GT((c.objects()[0].T_world_object.translation() - pa[0].T_world_object.translation()).norm(), 1e-3);
}

TEST(BinPhysics, PickRemovesTargetAndLeavesFarObjectsInPlace) {
  const auto model = part_model("l_bracket");
  const double diameter = model.mesh.diameter();
  bs::BinPhysics sim(default_bin(), bg::Table{}, model);
  ASSERT_TRUE(sim.drop(10, 5).settle.at_rest);
  const auto before = sim.objects();
  // The highest object, as a picking robot would choose.
  const auto target = *std::max_element(before.begin(), before.end(), [](const auto& a, const auto& b) {
    return a.T_world_object.translation().z() < b.T_world_object.translation().z();
  });
  const auto pick = sim.pick(target.id);
  EXPECT_EQ(pick.target_id, target.id);
  EXPECT_TRUE(pick.settle.at_rest);
  const auto after = sim.objects();
  ASSERT_EQ(after.size(), before.size() - 1);
  int far = 0;
  for (const auto& a : after) {
    EXPECT_NE(a.id, target.id);
    const auto b = *std::find_if(before.begin(), before.end(), [&](const auto& s) { return s.id == a.id; });
    const double distance = (b.T_world_object.translation() - target.T_world_object.translation()).norm();
    if (distance <= 2 * diameter) continue;
    ++far;
    EXPECT_LT((a.T_world_object.translation() - b.T_world_object.translation()).norm(), 0.002) << "object " << a.id;
    EXPECT_LT(rotation_angle(a.T_world_object, b.T_world_object), 0.02) << "object " << a.id;
  }
  EXPECT_GT(far, 0);
  EXPECT_THROW(sim.pick(target.id), binpick::InputError);
}

TEST(BinPhysics, RejectsBadParameters) {
  bs::PhysicsParams params;
  params.timestep = 0.0;
  EXPECT_THROW(bs::BinPhysics(default_bin(), bg::Table{}, part_model("hex_bolt"), params), binpick::InputError);
  params = {};
  params.gripper.max_opening = std::nan("");
  EXPECT_THROW(bs::BinPhysics(default_bin(), bg::Table{}, part_model("hex_bolt"), params), binpick::InputError);
  auto empty = part_model("hex_bolt");
  empty.collision.clear();
  EXPECT_THROW(bs::BinPhysics(default_bin(), bg::Table{}, empty), binpick::InputError);
}

TEST(BinPhysics, RejectsCountsThatDoNotFit) {
  bs::BinPhysics sim(default_bin(), bg::Table{}, part_model("hex_bolt"));
  EXPECT_THROW(sim.drop(0, 1), binpick::InputError);
  EXPECT_THROW(sim.drop(sim.capacity() + 1, 1), binpick::InputError);
}

TEST(BinPhysics, YcbMeshWithConvexDecompositionSettlesInTheBin) {
  BINPICK_REQUIRE_EXTERNAL_DATA("objects/ycb/YcbTomatoSoupCan/collision_vhacd.obj");
  binpick::io::ObjectConfig config;
  config.mesh = external_path.parent_path() / "textured_simple_reoriented.obj";
  config.collision_mesh = external_path;
  const auto model = binpick::io::load_object_model(config);
  bs::BinPhysics sim(default_bin(), bg::Table{}, model);
  const auto drop = sim.drop(8, 2);
  EXPECT_TRUE(drop.settle.at_rest);
  EXPECT_TRUE(drop.escaped.empty());
  for (const auto& o : sim.objects())
    for (const auto& v : model.mesh.vertices) ASSERT_TRUE(default_bin().contains(o.T_world_object * v, 0.004));
}
