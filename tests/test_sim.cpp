// The simulated cell: piles at rest inside the bin, reproducible, and picks that only disturb
// the neighbourhood of the target.
#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "binpick/error.hpp"
#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/harness/picking.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/perception/view_database.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/planning/grasp_selection.hpp"
#include "binpick/sim/bin_physics.hpp"
#include "../src/pipeline/failure_sites.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace bg = binpick::geometry;
namespace bs = binpick::sim;
namespace bh = binpick::harness;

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

TEST(BinPhysics, PicksUntilEmptyTakeOneObjectOutEachAndTheRestStaysInTheBin) {
  // Objects taken out are parked in the same MuJoCo model (no rebuild per pick): they must
  // neither collide with the rest nor come back, and a new drop starts from a clean cell.
  const auto model = part_model("hex_bolt");
  const auto bin = default_bin();
  bs::BinPhysics sim(bin, bg::Table{}, model);
  ASSERT_TRUE(sim.drop(6, 3).settle.at_rest);
  for (std::size_t left = 6; left > 0; --left) {
    const auto before = sim.objects();
    ASSERT_EQ(before.size(), left);
    const auto pick = sim.pick(before.back().id);
    const auto after = sim.objects();
    ASSERT_EQ(after.size(), left - 1);
    EXPECT_TRUE(pick.settle.at_rest);
    for (const auto& o : after) {
      EXPECT_NE(o.id, pick.target_id);
      EXPECT_TRUE(bin.contains(o.T_world_object.translation(), 0.0)) << "object " << o.id;
    }
    EXPECT_THROW(sim.pick(pick.target_id), binpick::InputError);
  }
  ASSERT_TRUE(sim.drop(3, 4).settle.at_rest);
  EXPECT_EQ(sim.objects().size(), 3u);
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
  BINPICK_REQUIRE_REAL_DATA("objects/ycb/YcbTomatoSoupCan/collision_vhacd.obj");
  binpick::io::ObjectConfig config;
  config.mesh = external_path.parent_path() / "textured_simple_reoriented.obj";
  config.collision_mesh = external_path;
  const auto model = binpick::io::load_object_model(config);
  bs::BinPhysics sim(default_bin(), bg::Table{}, model);
  const auto drop = sim.drop(8, 2);
  EXPECT_TRUE(drop.settle.at_rest);
  EXPECT_TRUE(drop.escaped.empty());
  // Through no wall and not through the bottom; a can may lean on others above the rim.
  auto walls = default_bin();
  walls.inner_size.z() += 0.1;
  for (const auto& o : sim.objects())
    for (const auto& v : model.mesh.vertices)
      ASSERT_TRUE(walls.contains(o.T_world_object * v, 0.004))
          << "object " << o.id << " vertex at " << (walls.T_world_bin.inverse() * (o.T_world_object * v)).transpose();
}

namespace {

// A 3 x 6 x 2 cm block (aluminium), its own collision box.
bg::ObjectModel block_model() {
  bg::ObjectModel m;
  m.name = "block";
  const binpick::Vec3 half(0.015, 0.03, 0.01);
  m.mesh = bg::box_mesh(half);
  m.collision = {bg::Primitive::box(half)};
  m.density = 2700;
  return m;
}

// Straight down, closing along the world x axis, the fingertips 5 mm above the bottom at (x, 0).
binpick::Pose top_down_tool_at(const bg::Bin& bin, double x) {
  binpick::Pose T = binpick::Pose::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI, binpick::Vec3::UnitY()).toRotationMatrix();  // z down, x along -x
  T.translation() = bin.T_world_bin * binpick::Vec3(x, 0, 0.005);
  return T;
}

}  // namespace

TEST(BinPhysics, GraspOfAnIsolatedBlockLiftsItOut) {
  const auto bin = default_bin();
  bs::BinPhysics physics(bin, bg::Table{}, block_model());
  binpick::Pose T_world_block(Eigen::Translation3d(bin.T_world_bin * binpick::Vec3(0, 0, 0.0101)));
  ASSERT_TRUE(physics.place({T_world_block}).at_rest);
  const auto result = physics.grasp(0, top_down_tool_at(bin, 0.0), 0.05);
  EXPECT_TRUE(result.held);
  EXPECT_TRUE(result.touched.empty());
  EXPECT_TRUE(physics.objects().empty()) << "a held object leaves the cell";
}

TEST(BinPhysics, AHexNutLyingFlatIsHeldAcrossItsFlats) {
  // A small part of convex pieces: a finger used to slide through a piece sideways (MuJoCo's
  // box-mesh contact along the line between the centres of a long finger box and the piece).
  const auto bin = default_bin();
  const bg::HexNutParams nut;
  bs::BinPhysics physics(bin, bg::Table{}, part_model("hex_nut"));
  ASSERT_TRUE(physics.place({binpick::Pose(Eigen::Translation3d(bin.T_world_bin * binpick::Vec3(0, 0, nut.height / 2 + 1e-4)))}).at_rest);
  for (double turn_deg : {0.0, 30.0}) {  // across flats and across corners, whichever way the nut lies
    bs::BinPhysics again(bin, bg::Table{}, part_model("hex_nut"));
    ASSERT_TRUE(again.place({physics.objects()[0].T_world_object}).at_rest);
    binpick::Pose T = top_down_tool_at(bin, 0.0);
    T.translation() = physics.objects()[0].T_world_object.translation();
    T.translation().z() = bin.T_world_bin.translation().z() + 0.003;
    T.linear() = T.linear() * Eigen::AngleAxisd(turn_deg * M_PI / 180, binpick::Vec3::UnitZ());
    EXPECT_TRUE(again.grasp(0, T, 0.06).held) << turn_deg << " deg";
  }
}

TEST(BinPhysics, APlateLyingFlatIsHeldByTheLowestMillimetresOfThePads) {
  // A 4 mm plate, taken across its 4 cm width with the fingertips 1.5 mm above the bottom: the
  // pads close on its edges' upper 2.5 mm. With fingers closing at 1.25 m/s, a 2 ms step took a
  // finger further into the plate than the plate is thick, and it was pushed out over the top.
  const auto bin = default_bin();
  const bg::PlateWithHolesParams plate;
  const auto model = part_model("plate_with_holes");
  const auto box = model.mesh.bounds();
  ASSERT_NEAR(box.sizes().z(), plate.thickness, 1e-9);
  ASSERT_NEAR(box.sizes().y(), plate.width, 1e-9);
  bs::PhysicsParams params;
  ASSERT_NEAR(params.gripper.closing_speed, 0.1, 1e-12);
  const binpick::Pose T_world_plate(Eigen::Translation3d(bin.T_world_bin * binpick::Vec3(0, 0, -box.min().z() + 1e-4)));
  for (double speed : {0.1, 1.25}) {
    params.gripper.closing_speed = speed;
    bs::BinPhysics physics(bin, bg::Table{}, model, params);
    ASSERT_TRUE(physics.place({T_world_plate}).at_rest);
    binpick::Pose T = top_down_tool_at(bin, 0.0);
    T.linear() = T.linear() * Eigen::AngleAxisd(M_PI / 2, binpick::Vec3::UnitZ());  // closing across the width (y)
    T.translation() = bin.T_world_bin * binpick::Vec3(0, 0, 0.0015);
    EXPECT_EQ(physics.grasp(0, T, plate.width + 0.02).held, speed < 1) << speed << " m/s";
  }
}

TEST(BinPhysics, GraspWithAFingerOnTheWallFailsAndLeavesTheBlock) {
  // The block 5 mm from the +x wall: the +x finger of a 5 cm opening comes down on the wall.
  const auto bin = default_bin();
  bs::BinPhysics physics(bin, bg::Table{}, block_model());
  const double x = bin.inner_size.x() / 2 - 0.005 - 0.015;
  ASSERT_TRUE(physics.place({binpick::Pose(Eigen::Translation3d(bin.T_world_bin * binpick::Vec3(x, 0, 0.0101)))}).at_rest);
  const auto result = physics.grasp(0, top_down_tool_at(bin, x), 0.05);
  EXPECT_FALSE(result.held);
  ASSERT_EQ(physics.objects().size(), 1u) << "a failed grasp leaves the object in the cell";
  EXPECT_TRUE(bin.contains(physics.objects()[0].T_world_object.translation(), 0.0));
  EXPECT_THROW(physics.grasp(7, top_down_tool_at(bin, 0), 0.05), binpick::InputError);
  EXPECT_THROW(physics.grasp(0, top_down_tool_at(bin, 0), 0.0), binpick::InputError);
}

TEST(BinPhysics, ADragOnItsTopPullsABlockOffTheWall) {
  // The block touches the +x wall; the closed fingers press 3 mm into its top and drag it 6 cm
  // towards the centre. Friction pad / block 1.2 against block / bottom 0.7: it follows the
  // fingers (less the pads' compliance) and keeps lying flat.
  const auto bin = default_bin();
  bs::BinPhysics physics(bin, bg::Table{}, block_model());
  const double x = bin.inner_size.x() / 2 - 0.015 - 0.0005;
  ASSERT_TRUE(physics.place({binpick::Pose(Eigen::Translation3d(bin.T_world_bin * binpick::Vec3(x, 0, 0.0101)))}).at_rest);
  const binpick::Pose T_before = physics.objects()[0].T_world_object;
  binpick::Pose from = top_down_tool_at(bin, x);
  from.translation().z() = (bin.T_world_bin * binpick::Vec3(0, 0, 0.02 - 0.003)).z();
  binpick::Pose to = from;
  to.translation().x() -= 0.06;
  const auto result = physics.push(0, {from, to});
  EXPECT_FALSE(result.blocked);
  EXPECT_EQ(result.touched, std::vector<int>{0});
  ASSERT_EQ(physics.objects().size(), 1u);
  const binpick::Pose T_after = physics.objects()[0].T_world_object;
  EXPECT_NEAR(result.moved, (T_after.translation() - T_before.translation()).norm(), 1e-9);
  EXPECT_NEAR(T_after.translation().x() - T_before.translation().x(), -0.06, 0.01);
  EXPECT_NEAR(T_after.translation().y(), T_before.translation().y(), 0.005);
  EXPECT_LT(rotation_angle(T_after, T_before), 10 * M_PI / 180);
  EXPECT_THROW(physics.push(7, {from, to}), binpick::InputError);
  EXPECT_THROW(physics.push(0, {from}), binpick::InputError);
}

TEST(BinPhysics, ADragLeaningAwayFromTheWallPullsAFlatPlateOffIt) {
  // A plate 6 x 6 x 0.8 cm touches the +x wall. The tool leans 35 degrees away from the wall
  // (its approach down and towards it), as the drag planner's tilted drags do: the lowest
  // corner of the closed fingertips presses (at most 3 mm into the plate's top) and drags it
  // 6 cm towards the centre: the plate follows, less the pads' compliance, and lies flat.
  const auto bin = default_bin();
  bg::ObjectModel plate = block_model();
  const binpick::Vec3 half(0.03, 0.03, 0.004);
  plate.mesh = bg::box_mesh(half);
  plate.collision = {bg::Primitive::box(half)};
  bs::BinPhysics physics(bin, bg::Table{}, plate);
  const double x = bin.inner_size.x() / 2 - half.x() - 0.0005;
  ASSERT_TRUE(physics.place({binpick::Pose(Eigen::Translation3d(bin.T_world_bin * binpick::Vec3(x, 0, half.z() + 0.0001)))}).at_rest);
  const binpick::Pose T_before = physics.objects()[0].T_world_object;
  binpick::Pose from = top_down_tool_at(bin, 0);
  from.linear() = Eigen::AngleAxisd(-35 * M_PI / 180, binpick::Vec3::UnitY()) * from.linear();
  ASSERT_GT(from.linear().col(2).x(), 0.5) << "the approach leans towards the wall";
  binpick::Vec3 lowest = binpick::Vec3::Zero();  // of the fingertips' corners, from the tool origin
  const bs::GripperParams g;
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0}) {
      const binpick::Vec3 corner = from.linear() * binpick::Vec3(sx * g.finger_thickness, sy * g.finger_width / 2, 0);
      if (corner.z() < lowest.z()) lowest = corner;
    }
  from.translation() = bin.T_world_bin * binpick::Vec3(x - 0.01, 0, 2 * half.z() - 0.003) - lowest;
  binpick::Pose to = from;
  to.translation().x() -= 0.06;
  const auto result = physics.push(0, {from, to});
  EXPECT_FALSE(result.blocked);
  ASSERT_EQ(physics.objects().size(), 1u);
  const binpick::Pose T_after = physics.objects()[0].T_world_object;
  EXPECT_NEAR(T_after.translation().x() - T_before.translation().x(), -0.06, 0.015);
  EXPECT_NEAR(T_after.translation().y(), T_before.translation().y(), 0.01);
  EXPECT_LT(rotation_angle(T_after, T_before), 15 * M_PI / 180);
}

TEST(BinPhysics, PlannedDragsPullFlatPartsOffAWallAndOutOfACorner) {
  // Flat zoo parts lying where they settled, moved to touch the +x wall halfway along it (the
  // other walls further than a palm's half-width), or the +x and +y walls in their corner: the
  // drag planned on their true pose pulls them at least 1 cm further from those walls (the
  // simulator's truth; the picking loop counts a drag that moved its part less as stuck).
  // Before the drags were force-controlled, the washer at the wall moved 2.7 mm; before the
  // pads pressed nearest the part's centre (they pressed furthest from the walls), the gear
  // and the flange in the corner tipped up against the walls and moved 0.5 and 3 mm.
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  const auto selector = binpick::pipeline::grasp_selector(cell, std::nullopt, 1);
  const binpick::Pose T_bin_world = cell.bin.T_world_bin.inverse();
  std::vector<int> walls;  // +x, then +y
  const binpick::Vec3 axes[] = {binpick::Vec3::UnitX(), binpick::Vec3::UnitY()};
  for (const auto& along : axes)
    for (int w = 0; w < 4; ++w)
      if (binpick::geometry::Bin::wall_inward(w).dot(along) < -0.5) walls.push_back(w);
  const auto inward = [&](int w) -> binpick::Vec3 { return cell.bin.T_world_bin.linear() * binpick::geometry::Bin::wall_inward(w); };
  for (const std::string part : {"spur_gear", "washer", "plate_with_holes", "bolt_flange"}) {
    binpick::io::ObjectConfig config;
    config.part = part;
    config.seed = 7;
    config.density = 2700;
    const auto object = binpick::io::load_object_model(config);
    const auto model_points = binpick::pipeline::grasp_model_points(object);
    const auto gap = [&](const binpick::Pose& T_world_object, int w) {  // to wall w: the least over the mesh
      double g = 1e9;
      for (const auto& v : object.mesh.vertices) g = std::min(g, cell.bin.wall_gaps(T_bin_world * T_world_object * v)[w]);
      return g;
    };
    for (const bool corner : {false, true}) {
      // A washer in the corner is not freed yet: its one feasible drag, at a 70 degree lean,
      // moves it 2 mm.
      if (corner && part == "washer") continue;
      const std::string where = part + (corner ? " in the corner" : " at the wall");
      bs::BinPhysics physics(cell.bin, cell.table, object);
      physics.drop(1, 3);
      binpick::Pose T = physics.objects()[0].T_world_object;
      T.translation() -= (gap(T, walls[0]) - 0.001) * inward(walls[0]);
      if (corner) T.translation() -= (gap(T, walls[1]) - 0.001) * inward(walls[1]);
      else T.translation() -= (T.translation() - cell.bin.T_world_bin.translation()).dot(inward(walls[1])) * inward(walls[1]);
      ASSERT_TRUE(physics.place({T}).at_rest) << where;
      const binpick::Pose T_before = physics.objects()[0].T_world_object;
      std::vector<Eigen::Vector3f> scene;
      for (const auto& m : model_points) scene.push_back((T_before * m.cast<double>()).cast<float>());
      const auto plan = selector.plan_drag({{0, T_before}}, model_points, scene);
      ASSERT_TRUE(plan.found()) << where << ": " << plan.reason;
      const auto result = physics.push(0, plan.T_world_tool_path);
      ASSERT_EQ(physics.objects().size(), 1u) << where;
      for (std::size_t k = 0; k < (corner ? 2u : 1u); ++k) {
        const double before = gap(T_before, walls[k]);
        EXPECT_LT(before, 0.003) << where << " lies against wall " << walls[k];
        EXPECT_GT(gap(physics.objects()[0].T_world_object, walls[k]) - before, 0.01)
            << where << ", wall " << walls[k] << ": moved " << result.moved * 1000 << " mm";
      }
    }
  }
}

TEST(Picking, FailedPicksAreCountedPerObjectAndClearedByAHeldNeighbour) {
  // Objects of 10 cm: failures within 5 cm of each other are one object's; after its second
  // it is reviewed once; a held pick clears the failures within 10 cm of it, and no others.
  binpick::pipeline::detail::FailureSites sites(0.10);
  const binpick::Vec3 a(0, 0, 0), pushed(0.03, 0, 0), b(0.30, 0, 0);
  sites.failed(a);
  EXPECT_FALSE(sites.review(a));
  sites.failed(pushed);  // the same object, pushed 3 cm by the failed pick
  sites.failed(b);
  EXPECT_EQ(sites.picks(a + binpick::Vec3(0.06, 0, 0)), 2);  // the site follows the object
  EXPECT_EQ(sites.picks(b), 1);
  EXPECT_TRUE(sites.review(pushed));
  EXPECT_FALSE(sites.review(pushed));  // once
  sites.failed(pushed);
  EXPECT_EQ(sites.picks(pushed), 3);
  sites.held(binpick::Vec3(0.03, 0.095, 0));  // a neighbour 9.5 cm away held: a tried afresh
  EXPECT_EQ(sites.picks(pushed), 0);
  EXPECT_EQ(sites.picks(b), 1);
  sites.held(binpick::Vec3(0.30, 0.11, 0));  // 11 cm from b: b's failure stays
  EXPECT_EQ(sites.picks(b), 1);
}

TEST(Picking, TrialsAreLabelledAndTheSameForAnyThreadCount) {
  // Three piles (2 trials each, the last cut to 1): run in parallel, one per thread.
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  bh::GraspTrialParams params;
  params.trials = 5;
  params.count = 4;
  params.max_trials_per_pile = 2;
  params.seed = 3;
  params.num_threads = 2;
  int seen = 0;
  const auto trials = bh::collect_grasp_trials(cell, params, [&](const binpick::planning::TrainingSample&) { ++seen; });
  ASSERT_EQ(trials.size(), 5u);
  EXPECT_EQ(seen, 5);
  for (const auto& t : trials) {
    EXPECT_EQ(t.feature.size(), 2u * 3 * 2 * 4 + 7) << "the default grid's cells, then 7 values";
    EXPECT_NE(t.provenance.find("sim seed 3"), std::string::npos) << t.provenance;
    EXPECT_EQ(t.group.rfind("sim seed 3 pile ", 0), 0u) << t.group;
    EXPECT_EQ(t.part, cell.object.part) << "the cell's part, for a part-agnostic training set";
  }
  for (int threads : {1, 3}) {
    params.num_threads = threads;
    const auto again = bh::collect_grasp_trials(cell, params);
    ASSERT_EQ(again.size(), trials.size()) << threads << " threads";
    for (std::size_t i = 0; i < trials.size(); ++i) {
      EXPECT_EQ(again[i].provenance, trials[i].provenance) << threads << " threads";
      EXPECT_EQ(again[i].feature, trials[i].feature) << threads << " threads, trial " << i;
      EXPECT_EQ(again[i].success, trials[i].success) << threads << " threads, trial " << i;
    }
  }
}

TEST(Picking, ShardsOfTheTrialsOfSomePilesConcatenateIntoTheirCollection) {
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  bh::GraspTrialParams params;
  params.count = 4;
  params.max_trials_per_pile = 2;
  params.seed = 5;
  params.piles = 3;
  const auto whole = bh::collect_grasp_trials(cell, params);
  std::vector<std::string> merged;
  for (int shard : {0, 1}) {
    params.shard = shard;
    params.shards = 2;
    params.num_threads = 1 + shard;
    for (const auto& t : bh::collect_grasp_trials(cell, params)) {
      merged.push_back(t.provenance + (t.success ? " held" : " failed"));
      const bool own_pile = shard == 1 ? t.provenance.find(" pile 1 ") != std::string::npos
                                       : t.provenance.find(" pile 0 ") != std::string::npos || t.provenance.find(" pile 2 ") != std::string::npos;
      EXPECT_TRUE(own_pile) << "shard " << shard << ": " << t.provenance;
    }
  }
  std::vector<std::string> expected;
  for (const auto& t : whole) expected.push_back(t.provenance + (t.success ? " held" : " failed"));
  EXPECT_GE(expected.size(), 4u) << "3 piles of up to 2 trials";
  std::sort(merged.begin(), merged.end());
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(merged, expected) << "each trial once";
  params.shard = 2;
  EXPECT_THROW(bh::collect_grasp_trials(cell, params), binpick::InputError) << "shard 2 of 2";
  params.shard = 0;
  params.piles = 0;
  EXPECT_THROW(bh::collect_grasp_trials(cell, params), binpick::InputError) << "shards without piles";
}

TEST(Picking, ClosedLoopEmptiesAThreeObjectPileAndItsRefill) {
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  binpick::perception::ViewDatabaseParams views;
  views.intrinsics = cell.sensor.camera.intrinsics;
  const auto db = binpick::perception::ViewDatabase::from_mesh(binpick::io::load_object_model(cell.object).mesh, views);
  // Three L-brackets lying on the bottom, apart and away from the walls (a dropped pile may
  // leave an object against a wall where the gripper cannot reach it).
  bh::PickingRunParams params;
  for (const binpick::Vec3& p : {binpick::Vec3(0.0, 0.0, 0.02), binpick::Vec3(0.1, 0.02, 0.02), binpick::Vec3(0.02, -0.08, 0.02)}) {
    binpick::Pose T(Eigen::Translation3d(cell.bin.T_world_bin * p));
    T.rotate(Eigen::AngleAxisd(M_PI / 2, binpick::Vec3::UnitX()));  // the L's plane horizontal
    params.placed.push_back(T);
  }
  params.seed = 5;
  params.refills = 1;  // the same three placed again once the bin is empty
  const auto run = bh::run_picking(cell, db, std::nullopt, params);
  EXPECT_EQ(run.stop, "bin empty");
  EXPECT_EQ(run.remaining, 0);
  EXPECT_EQ(run.successes, 6);
  EXPECT_LE(run.picks, 18) << "at most three steps per object";
  ASSERT_FALSE(run.steps.empty());
  EXPECT_EQ(run.steps.front().pile, 0);
  EXPECT_EQ(run.steps.back().pile, 1);
  for (std::size_t i = 0; i < run.steps.size(); ++i) {
    const auto& s = run.steps[i];
    EXPECT_GE(s.detections, 1);
    if (i > 0) {
      EXPECT_GE(s.pile, run.steps[i - 1].pile);
    }
    EXPECT_GT(s.resident_bytes, std::uint64_t{20} << 20) << "measured: the process holds the cell, robot and views";
    EXPECT_LE(s.resident_bytes, run.peak_resident_bytes);
  }
  EXPECT_EQ(run.objects, 6);
  EXPECT_EQ(run.piles, 2);
  EXPECT_EQ(run.bins_emptied, 2);
  // RUN.json: the totals a cell's commissioning report needs.
  binpick::test::TempDir dir;
  bh::save_picking_run(run, "baseline", dir.path() / "RUN.json");
  std::ifstream in(dir.path() / "RUN.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["bins_emptied"], 2);
  EXPECT_EQ(j["objects"], 6);
  EXPECT_DOUBLE_EQ(j["picks_per_object"].get<double>(), run.picks / 6.0);
  double vision_planning = 0;
  for (const auto& s : run.steps) vision_planning += s.view_seconds + s.recognition_seconds + s.selection_seconds;
  EXPECT_NEAR(j["vision_planning_seconds_per_pick"].get<double>(), vision_planning / run.picks, 1e-9);
  EXPECT_TRUE(j["fallbacks"].is_object());
  ASSERT_EQ(j["steps"].size(), run.steps.size());
  for (std::size_t i = 0; i < run.steps.size(); ++i) EXPECT_EQ(j["steps"][i]["no_drag"], run.steps[i].no_drag) << i;
}

TEST(Picking, AnObjectOutsideTheBinIsKnockedOutNotLeftInIt) {
  // One L-bracket in the bin, one on the table beyond its +x wall (as a pick knocks one out):
  // the bin is emptied, and the one outside is reported as knocked out, not left in the bin.
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  binpick::perception::ViewDatabaseParams views;
  views.intrinsics = cell.sensor.camera.intrinsics;
  const auto db = binpick::perception::ViewDatabase::from_mesh(binpick::io::load_object_model(cell.object).mesh, views);
  bh::PickingRunParams params;
  const binpick::Pose inside(Eigen::Translation3d(cell.bin.T_world_bin * binpick::Vec3(0.0, 0.0, 0.02)));
  const binpick::Pose outside(Eigen::Translation3d(cell.bin.T_world_bin * binpick::Vec3(cell.bin.inner_size.x() / 2 + 0.1, 0.0, 0.01)));
  params.placed = {inside, outside};
  params.seed = 5;
  params.max_steps = 4;
  const auto run = bh::run_picking(cell, db, std::nullopt, params);
  EXPECT_EQ(run.stop, "bin empty");
  EXPECT_EQ(run.successes, 1);
  EXPECT_EQ(run.remaining, 0);
  EXPECT_EQ(run.spilled, 1);
  EXPECT_EQ(run.bins_emptied, 1);
  ASSERT_EQ(run.left.size(), 1u);
  EXPECT_FALSE(run.left[0].in_bin);
  EXPECT_LT(run.left[0].wall_distance, 0) << "beyond the +x wall";
  binpick::test::TempDir dir;
  bh::save_picking_run(run, "baseline", dir.path() / "RUN.json");
  std::ifstream in(dir.path() / "RUN.json");
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["spilled"], 1);
  EXPECT_EQ(j["remaining"], 0);
  EXPECT_EQ(j["left"][0]["in_bin"], false);
}

TEST(Picking, AnObjectThatKeepsFailingIsSeenAgainThenLeftAlone) {
  // Fingers too weak to lift anything: every pick of the one L-bracket fails where it lies.
  auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  cell.gripper.grip_force = 0.01;
  binpick::perception::ViewDatabaseParams views;
  views.intrinsics = cell.sensor.camera.intrinsics;
  const auto db = binpick::perception::ViewDatabase::from_mesh(binpick::io::load_object_model(cell.object).mesh, views);
  bh::PickingRunParams params;
  binpick::Pose T(Eigen::Translation3d(cell.bin.T_world_bin * binpick::Vec3(0.0, 0.0, 0.02)));
  T.rotate(Eigen::AngleAxisd(M_PI / 2, binpick::Vec3::UnitX()));
  params.placed = {T};
  params.seed = 5;
  params.max_steps = 8;
  const auto run = bh::run_picking(cell, db, std::nullopt, params);
  ASSERT_EQ(run.picks, 3) << "two failed picks, one more after another look, then no more";
  EXPECT_EQ(run.successes, 0);
  EXPECT_EQ(run.stop, "nothing pickable");
  EXPECT_EQ(run.remaining, 1);
  EXPECT_EQ(run.bins_emptied, 0);
  ASSERT_EQ(run.steps.size(), 4u);
  EXPECT_TRUE(run.steps[0].fallbacks.empty());
  EXPECT_TRUE(run.steps[1].fallbacks.empty());
  EXPECT_EQ(run.steps[2].fallbacks, std::vector<std::string>{"re-view failing object"});
  EXPECT_EQ(run.steps[3].given_up, 1);
  EXPECT_EQ(run.steps[3].object_id, -1);
}

TEST(Picking, ClosedLoopLearningCurveRunsEachModelOnTheBaselinesPiles) {
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  binpick::perception::ViewDatabaseParams views;
  views.intrinsics = cell.sensor.camera.intrinsics;
  const auto db = binpick::perception::ViewDatabase::from_mesh(binpick::io::load_object_model(cell.object).mesh, views);
  // Six trials: the first two both held (one class: no model from them), then mixed.
  std::vector<binpick::planning::TrainingSample> trials;
  for (int i = 0; i < 6; ++i) {
    binpick::planning::TrainingSample t;
    t.feature.assign(2 * 3 * 2 * 4 + 7, 0.0f);
    t.feature[static_cast<std::size_t>(i)] = 0.5f;
    t.success = i < 2 || i % 2 == 0;
    trials.push_back(t);
  }
  bh::LoopCurveParams params;
  params.sizes = {2, 4};
  params.seeds = {5};
  params.counts = {3};
  params.classifier.kind = binpick::planning::ClassifierKind::LinearSvm;
  const auto curve = bh::closed_loop_learning_curve(cell, db, trials, params);
  ASSERT_EQ(curve.points.size(), 2u) << "2 trials of one class are left out";
  EXPECT_EQ(curve.points[0].trials, 4);
  EXPECT_EQ(curve.points[1].trials, 6);
  // Against the runs themselves.
  bh::PickingRunParams run;
  run.count = 3;
  run.seed = 5;
  const auto baseline = bh::run_picking(cell, db, std::nullopt, run);
  EXPECT_EQ(curve.baseline.picks, baseline.picks);
  EXPECT_EQ(curve.baseline.successes, baseline.successes);
  const std::vector<binpick::planning::TrainingSample> first(trials.begin(), trials.begin() + 4);
  const auto with_model = bh::run_picking(cell, db, binpick::planning::SweptVolumeDiscriminator::train(first, params.classifier, {}), run);
  EXPECT_EQ(curve.points[0].picks, with_model.picks);
  EXPECT_EQ(curve.points[0].successes, with_model.successes);
  EXPECT_THROW(bh::closed_loop_learning_curve(cell, db, {}, params), binpick::InputError);
}

TEST(Picking, APartInACornerIsDraggedOffTheWallsThenPicked) {
  // An L-bracket 2 mm from both walls of the corner nearest the robot: no grasp reaches it
  // (the palm, the wrist and the camera meet the walls), a drag does.
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  const auto object = binpick::io::load_object_model(cell.object);
  binpick::perception::ViewDatabaseParams views;
  views.intrinsics = cell.sensor.camera.intrinsics;
  const auto db = binpick::perception::ViewDatabase::from_mesh(object.mesh, views);
  const auto box = object.mesh.bounds();
  const double r = 0.5 * std::hypot(box.sizes().x(), box.sizes().y());  // from its centre to the walls, whichever way it turns
  const binpick::Vec3 corner(-cell.bin.inner_size.x() / 2 + r + 0.002, -cell.bin.inner_size.y() / 2 + r + 0.002, -box.min().z() + 0.001);
  binpick::Pose T(Eigen::Translation3d(cell.bin.T_world_bin * corner));
  T.rotate(Eigen::AngleAxisd(M_PI / 2, binpick::Vec3::UnitZ()));
  bh::PickingRunParams params;
  params.placed = {T};
  params.seed = 5;
  params.max_steps = 6;
  const auto run = bh::run_picking(cell, db, std::nullopt, params);
  EXPECT_EQ(run.stop, "bin empty");
  EXPECT_EQ(run.successes, 1);
  ASSERT_GE(run.steps.size(), 2u);
  const auto& first = run.steps.front();
  EXPECT_EQ(first.fallbacks, (std::vector<std::string>{"look again", "drag off the wall"}));
  EXPECT_EQ(first.object_id, -1) << "a drag is not a pick";
  EXPECT_GE(first.dragged_id, 0);
  EXPECT_GT(first.dragged, 0.01);
  EXPECT_TRUE(run.steps.back().held);
}

// CI's short loops with vendors' robots as they ship (data/cells/ur5.yaml, baxter_left.yaml):
// a dropped pile of 12 L-brackets, no model (the cells rank clear fingers first), the gripper
// taken from the URDF (Baxter) or the cell (the UR5's fixed fingers): at most one object left,
// and picks held at the rate the zoo's runs give these robots or better (README's "Your robot
// and gripper": 0.71-0.96). Built with GCC (Release) the UR5 held 12 of 13, Baxter 12 of 12;
// the same seed's trajectory differs between compilers.
class VendorRobotLoop : public ::testing::TestWithParam<const char*> {};

TEST_P(VendorRobotLoop, EmptiesAPileOf12) {
  const auto cell = binpick::pipeline::load_cell(binpick::test::kDataDir / "cells" / (std::string(GetParam()) + ".yaml"));
  binpick::perception::ViewDatabaseParams views;
  views.intrinsics = cell.sensor.camera.intrinsics;
  const auto db = binpick::perception::ViewDatabase::from_mesh(binpick::io::load_object_model(cell.object).mesh, views);
  bh::PickingRunParams params;
  params.count = 12;
  params.seed = 1;
  const auto run = bh::run_picking(cell, db, std::nullopt, params);
  EXPECT_LE(run.remaining, 1) << run.stop;
  EXPECT_GE(run.success_rate(), 0.75) << run.successes << " / " << run.picks;
}

INSTANTIATE_TEST_SUITE_P(RobotCells, VendorRobotLoop, ::testing::Values("ur5", "baxter_left"));
