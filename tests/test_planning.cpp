// ViewPlanner: candidate geometry per polyhedron, the filters, first-trial scoring against
// analytic occlusion by the walls, a full plan with the project arm.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "binpick/error.hpp"
#include "binpick/geometry/polyhedron.hpp"
#include "binpick/planning/occupancy_map.hpp"
#include "binpick/planning/view_planner.hpp"
#include "test_paths.hpp"

namespace bpl = binpick::planning;
namespace bg = binpick::geometry;
using binpick::Mat3;
using binpick::Pose;
using binpick::Vec3;

namespace {

bpl::RobotPlacement project_arm() {
  bpl::RobotPlacement r{binpick::robot::RobotModel::load(binpick::test::kDataDir / "robots" / "binpick_arm.urdf"), Pose::Identity(),
                        "camera_link", {}, "tool_link", {}};
  r.T_world_base.translation() = Vec3(-0.55, 0, 0);
  r.q_current = r.robot.home();
  return r;
}

bg::Bin bin(double depth) {
  bg::Bin b;
  b.inner_size = Vec3(0.4, 0.3, depth);
  b.T_world_bin.translation() = Vec3(0, 0, 0.01);
  return b;
}

binpick::geometry::DepthCameraParams kinect() {
  binpick::geometry::DepthCameraParams c;
  c.min_range = 0.3;
  c.max_range = 2.0;
  return c;
}

}  // namespace

TEST(ViewPlanner, CandidatesLieOnTheFaceNormalsAndLookAtTheBinCentre) {
  for (int faces : {4, 6, 8, 12, 20}) {
    bpl::ViewPlannerParams p;
    p.faces = faces;
    p.distances = {0.5, 0.7};
    p.rolls_deg = {0, 90};
    const bpl::ViewPlanner planner(project_arm(), bin(0.15), bg::Table{}, kinect(), p);
    const auto candidates = planner.candidates();
    ASSERT_EQ(candidates.size(), static_cast<std::size_t>(faces * 2 * 2));
    // The polyhedron's face normals, turned so that one points straight up.
    const auto normals = bpl::view_directions(faces);
    const auto raw = bg::regular_polyhedron_face_normals(faces);
    ASSERT_EQ(normals.size(), raw.size());
    EXPECT_TRUE(std::any_of(normals.begin(), normals.end(), [](const Vec3& n) { return n.z() > 1 - 1e-12; }));
    for (std::size_t i = 0; i < raw.size(); ++i)
      for (std::size_t j = 0; j < raw.size(); ++j) EXPECT_NEAR(normals[i].dot(normals[j]), raw[i].dot(raw[j]), 1e-12);
    const Vec3 centre(0, 0, 0.01);
    for (const auto& c : candidates) {
      const Vec3 offset = c.T_world_camera.translation() - centre;
      EXPECT_NEAR(offset.norm(), c.distance, 1e-12);
      EXPECT_LT((offset.normalized() - normals[static_cast<std::size_t>(c.face)]).norm(), 1e-12);
      const Mat3& R = c.T_world_camera.linear();
      EXPECT_LT((R.transpose() * R - Mat3::Identity()).norm(), 1e-12);
      EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
      EXPECT_LT((R.col(2) + offset.normalized()).norm(), 1e-12) << "optical axis towards the centre";
    }
  }
  // Straight down into an axis-aligned bin: the default sensor pose's orientation (rpy 180, 0, 0).
  EXPECT_LT((bpl::look_rotation(-Vec3::UnitZ(), bin(0.15)) - Vec3(1, -1, -1).asDiagonal().toDenseMatrix()).norm(), 1e-12);
  // From the side: upright image (y has a downward component, x is horizontal).
  const Mat3 side = bpl::look_rotation(Vec3(-1, 0, -1).normalized(), bin(0.15));
  EXPECT_NEAR(side.col(0).z(), 0.0, 1e-12);
  EXPECT_LT(side.col(1).z(), -0.5);
  // A roll turns the image about the optical axis.
  const Mat3 rolled = bpl::look_rotation(Vec3(-1, 0, -1).normalized(), bin(0.15), 90);
  EXPECT_LT((rolled.col(2) - side.col(2)).norm(), 1e-12);
  EXPECT_LT((rolled.col(0) - side.col(1)).norm(), 1e-12);
}

TEST(ViewPlanner, NeighbouringDirectionsRingEachFaceNormal) {
  bpl::ViewPlannerParams p;
  p.faces = 12;
  p.distances = {0.6};
  p.neighbours = 5;
  p.neighbour_deg = 10;
  const auto candidates = bpl::ViewPlanner(project_arm(), bin(0.15), bg::Table{}, kinect(), p).candidates();
  ASSERT_EQ(candidates.size(), 12u * 6u);
  const auto normals = bpl::view_directions(12);
  const Vec3 centre(0, 0, 0.01);
  for (std::size_t f = 0; f < 12; ++f) {
    std::vector<Vec3> ring;
    for (const auto& c : candidates) {
      if (c.face != static_cast<int>(f)) continue;
      const Vec3 direction = (c.T_world_camera.translation() - centre).normalized();
      const double tilt = std::acos(std::clamp(direction.dot(normals[f]), -1.0, 1.0)) * 180 / M_PI;
      EXPECT_NEAR(tilt, c.neighbour == 0 ? 0.0 : 10.0, 1e-9) << "face " << f << " neighbour " << c.neighbour;
      EXPECT_LT((c.T_world_camera.linear().col(2) + direction).norm(), 1e-12) << "looking at the centre";
      if (c.neighbour > 0) ring.push_back(direction - direction.dot(normals[f]) * normals[f]);
    }
    ASSERT_EQ(ring.size(), 5u);
    for (std::size_t k = 0; k < ring.size(); ++k) {  // even azimuths: 72 degrees apart
      const Vec3 &a = ring[k], &b = ring[(k + 1) % ring.size()];
      EXPECT_NEAR(std::acos(a.normalized().dot(b.normalized())) * 180 / M_PI, 72.0, 1e-6);
    }
  }
}

TEST(ViewPlanner, CandidatesBelowTheBottomAreRejected) {
  bpl::ViewPlannerParams p;
  p.faces = 6;  // the cube: one face up, four sideways at the bottom's height, one down
  p.distances = {0.6};
  const auto plan = bpl::ViewPlanner(project_arm(), bin(0.15), bg::Table{}, kinect(), p).plan_first_trial();
  ASSERT_EQ(plan.candidates.size(), 6u);
  int below = 0;
  for (const auto& c : plan.candidates) {
    const bool up = c.T_world_camera.translation().z() > 0.5;
    EXPECT_EQ(c.rejection == bpl::Rejection::BelowBottom, !up) << c.face;
    below += c.rejection == bpl::Rejection::BelowBottom;
  }
  EXPECT_EQ(below, 5);
}

TEST(ViewPlanner, ExtraViewsComeFirstUnderTheSameFiltersAndWinTheFirstTrialsTies) {
  // A pose below the bottom, then one straight down at 0.69 m: both before the cube's 6 faces
  // at 0.6 m; the second, reachable, sees the whole bottom as the face up does, and wins.
  bpl::ViewPlannerParams p;
  p.faces = 6;
  p.distances = {0.6};
  Pose below = Pose::Identity(), above = Pose::Identity();
  below.translation() = Vec3(0, 0, 0.03);
  above.translation() = Vec3(0, 0, 0.70);
  above.linear() = bpl::look_rotation(-Vec3::UnitZ(), bin(0.15));
  p.extra_views = {below, above};
  const auto plan = bpl::ViewPlanner(project_arm(), bin(0.15), bg::Table{}, kinect(), p).plan_first_trial();
  ASSERT_EQ(plan.candidates.size(), 8u);
  for (int k : {0, 1}) {
    EXPECT_EQ(plan.candidates[static_cast<std::size_t>(k)].face, -1);
    EXPECT_EQ(plan.candidates[static_cast<std::size_t>(k)].neighbour, k);
  }
  EXPECT_NEAR(plan.candidates[1].distance, 0.69, 1e-12);
  EXPECT_EQ(plan.candidates[0].rejection, bpl::Rejection::BelowBottom);
  ASSERT_EQ(plan.candidates[1].rejection, bpl::Rejection::None) << plan.candidates[1].reason;
  const auto up = std::find_if(plan.candidates.begin() + 2, plan.candidates.end(),
                               [](const auto& c) { return c.T_world_camera.translation().z() > 0.5; });
  ASSERT_NE(up, plan.candidates.end());
  ASSERT_EQ(up->rejection, bpl::Rejection::None) << up->reason;
  EXPECT_NEAR(up->score, plan.candidates[1].score, 1e-12);
  EXPECT_NEAR(plan.candidates[1].score, plan.bottom_area, 1e-9);
  EXPECT_EQ(plan.best, 1);
}

TEST(ViewPlanner, FirstTrialAreaMatchesTheWallShadowAndPrefersStraightDown) {
  // A camera far away (nearly orthographic): the near wall of height h hides a strip of
  // width h tan(theta) along it.
  const double depth = 0.3;
  auto camera = kinect();
  camera.max_range = 60;
  camera.intrinsics.fx = camera.intrinsics.fy = 525.0 * 40;  // the bin fills the image at 40 m
  bpl::ViewPlannerParams p;
  p.bottom_cell = 0.005;
  const bpl::ViewPlanner planner(project_arm(), bin(depth), bg::Table{}, camera, p);
  for (double theta_deg : {0.0, 10.0, 20.0, 30.0}) {
    const double theta = theta_deg * M_PI / 180;
    const Vec3 n(std::sin(theta), 0, std::cos(theta));
    Pose T = Pose::Identity();
    T.translation() = Vec3(0, 0, 0.01) + 40.0 * n;
    T.linear() = bpl::look_rotation(-n, bin(depth));
    const double expected = std::max(0.0, 0.4 - depth * std::tan(theta)) * 0.3;
    EXPECT_NEAR(planner.visible_bottom_area(T), expected, 0.3 * 0.005 * 2) << theta_deg << " degrees";
  }
  // Among the icosahedron's candidates, the view straight down sees the most.
  const auto candidates = planner.candidates();
  std::size_t best = 0;
  for (std::size_t k = 0; k < candidates.size(); ++k)
    if (planner.visible_bottom_area(candidates[k].T_world_camera) > planner.visible_bottom_area(candidates[best].T_world_camera)) best = k;
  EXPECT_NEAR(candidates[best].T_world_camera.linear().col(2).z(), -1.0, 1e-12);
}

TEST(ViewPlanner, FirstTrialPlanWithTheProjectArm) {
  const bpl::ViewPlanner planner(project_arm(), bin(0.15), bg::Table{}, kinect());
  const auto plan = planner.plan_first_trial();
  ASSERT_TRUE(plan.found());
  const auto& best = plan.candidates[static_cast<std::size_t>(plan.best)];
  int kept = 0;
  for (const auto& c : plan.candidates) {
    if (c.rejection != bpl::Rejection::None) {
      EXPECT_FALSE(c.reason.empty());
      continue;
    }
    ++kept;
    EXPECT_LE(c.score, best.score);
  }
  EXPECT_GE(kept, 3);
  EXPECT_GT(best.score, 0.9 * plan.bottom_area);
  // The chosen joints put the camera where the plan says.
  const auto robot = project_arm();
  const Pose reached = robot.T_world_base * robot.robot.forward("camera_link", best.q);
  EXPECT_LT((reached.translation() - best.T_world_camera.translation()).norm(), 1e-4);
  EXPECT_LT(Eigen::AngleAxisd(reached.linear().transpose() * best.T_world_camera.linear()).angle(), 1e-4);
  // Same plan for any thread count.
  bpl::ViewPlannerParams one;
  one.num_threads = 1;
  const auto again = bpl::ViewPlanner(project_arm(), bin(0.15), bg::Table{}, kinect(), one).plan_first_trial();
  EXPECT_EQ(again.best, plan.best);
  for (std::size_t k = 0; k < plan.candidates.size(); ++k) EXPECT_EQ(again.candidates[k].score, plan.candidates[k].score);
}

TEST(ViewPlanner, BadParametersAreErrors) {
  bpl::ViewPlannerParams p;
  p.faces = 7;
  EXPECT_THROW(bpl::ViewPlanner(project_arm(), bin(0.15), bg::Table{}, kinect(), p), binpick::InputError);
  p = {};
  p.distances = {};
  EXPECT_THROW(bpl::ViewPlanner(project_arm(), bin(0.15), bg::Table{}, kinect(), p), binpick::InputError);
  auto arm = project_arm();
  arm.sensor_link = "no_camera";
  EXPECT_THROW(bpl::ViewPlanner(arm, bin(0.15), bg::Table{}, kinect()), binpick::InputError);
}

TEST(OccupancyMap, CapturesMarkOccupiedFreeAndOccludedCells) {
  // A flat capture of the bin bottom from above: its cells occupied, the ones above observed;
  // a slab 6 cm above the bottom instead hides the two layers of cells under it.
  const auto b = bin(0.15);
  bpl::OccupancyMap map(b, {0.02, 2.0});
  std::vector<Eigen::Vector3f> bottom;
  for (double x = -0.19; x <= 0.19; x += 0.005)
    for (double y = -0.14; y <= 0.14; y += 0.005) bottom.emplace_back(x, y, 0.012);
  map.insert(bottom, Vec3(0, 0, 0.8));
  const auto low = [](const std::vector<Vec3>& cells) {
    return std::count_if(cells.begin(), cells.end(), [](const Vec3& c) { return c.z() > 0.02 && c.z() < 0.06; });
  };
  EXPECT_GE(map.occupied_cells().size(), 250u);  // the 20 x 15 bottom cells, less the border
  EXPECT_LT(low(map.occluded_cells()), 60);
  bpl::OccupancyMap slab_map(b, {0.02, 2.0});
  std::vector<Eigen::Vector3f> slab;
  for (double x = -0.19; x <= 0.19; x += 0.005)
    for (double y = -0.14; y <= 0.14; y += 0.005) slab.emplace_back(x, y, 0.07);
  slab_map.insert(slab, Vec3(0, 0, 0.8));
  // Two layers of 20 x 16 cells: the rows centred on the long walls (y = +-0.15) count as in.
  EXPECT_GE(low(slab_map.occluded_cells()), 2 * 20 * 16 - 20);
  EXPECT_LE(low(slab_map.occluded_cells()), 2 * 20 * 16);
  EXPECT_THROW(bpl::OccupancyMap(b, {0.0, 2.0}), binpick::InputError);
}

TEST(OccupancyMap, PointsJustBehindTheBottomStillMarkFreeSpace) {
  // The bottom at z = 0.01 lies on a cell boundary of a 1 cm map; noise or rounding puts the
  // points of a capture just below it. They must still count, and their rays clear the cells
  // above the bottom.
  const auto b = bin(0.15);
  bpl::OccupancyMap map(b, {0.01, 2.0});
  std::vector<Eigen::Vector3f> bottom;
  for (double x = -0.195; x <= 0.195; x += 0.0025)
    for (double y = -0.145; y <= 0.145; y += 0.0025) bottom.emplace_back(x, y, 0.0085);
  bottom.emplace_back(0, 0, -0.05);  // far behind the bottom: dropped
  map.insert(bottom, Vec3(0, 0, 0.8));
  const auto low = map.occluded_cells();
  EXPECT_EQ(std::count_if(low.begin(), low.end(), [](const Vec3& c) { return c.z() < 0.03; }), 0);  // (higher up, perspective misses the border columns)
  const auto occupied = map.occupied_cells();
  EXPECT_EQ(occupied.size(), 40u * 30u);  // the bottom layer, nothing below it
  for (const auto& c : occupied) EXPECT_NEAR(c.z(), 0.015, 1e-6);
}

TEST(OccupancyMap, ClearingARemovedObjectOpensTheViewUnderIt) {
  // A 10 x 10 x 4.5 cm block on the bottom, captured from above: its top is occupied, the cells
  // under it occluded and hidden from above. Once it is picked (cleared), a camera straight
  // above sees the cells it hid.
  const auto b = bin(0.15);
  bpl::OccupancyMap map(b, {0.01, 2.0});
  std::vector<Eigen::Vector3f> capture;
  for (double x = -0.19875; x < 0.2; x += 0.0025)  // no point on a cell boundary
    for (double y = -0.14875; y < 0.15; y += 0.0025) {
      const bool on_block = std::abs(x) < 0.05 && std::abs(y) < 0.05;
      capture.emplace_back(x, y, on_block ? 0.055 : 0.0115);
    }
  Pose T_world_camera = Pose::Identity();
  T_world_camera.translation() = Vec3(0, 0, 0.8);
  T_world_camera.linear() = bpl::look_rotation(Vec3(0, 0, -1), b);
  map.insert(capture, T_world_camera.translation());
  const auto occluded = map.occluded_cells();
  ASSERT_GE(occluded.size(), 10u * 10u * 4u);
  auto camera = kinect();
  camera.noise.enabled = false;
  const binpick::geometry::TriangleMesh block =
      bg::box_mesh(Vec3(0.05, 0.05, 0.0225)).transformed(Pose(Eigen::Translation3d(0, 0, 0.0325)));
  // With the block recognized, the view that took the capture reveals none of the cells under
  // it; its rays reach the cells hidden at the block's border past its top edge.
  EXPECT_LE(bpl::RevealPredictor(map, {block}, camera).revealed(T_world_camera), static_cast<int>(occluded.size()) - 8 * 8 * 4);
  map.clear(block);  // picked: its surface's cells are free, the ones inside it still unknown
  const bpl::RevealPredictor cleared(map, {}, camera, {0.25});
  ASSERT_GE(cleared.occluded_cells(), 8 * 8 * 3);
  EXPECT_EQ(cleared.revealed(T_world_camera), cleared.occluded_cells()) << "the view from above reveals them all";
  for (const auto& c : map.occupied_cells()) EXPECT_LT(c.z(), 0.02) << "the block's top is no longer occupied";
}

TEST(OccupancyMap, BytesRoundTripAndMalformedTreesAreErrors) {
  const auto b = bin(0.15);
  bpl::OccupancyMap map(b, {0.02, 2.0});
  std::vector<Eigen::Vector3f> bottom;
  for (double x = -0.19; x <= 0.19; x += 0.005)
    for (double y = -0.14; y <= 0.14; y += 0.005) bottom.emplace_back(x, y, 0.012);
  map.insert(bottom, Vec3(0, 0, 0.8));
  const std::string bytes = map.to_bytes();
  auto loaded = bpl::OccupancyMap::from_bytes(b, {0.02, 2.0}, bytes);
  EXPECT_EQ(loaded.occupied_cells(), map.occupied_cells());
  EXPECT_EQ(loaded.occluded_cells(), map.occluded_cells());
  // Every cell's log-odds come back: the same capture again updates both maps alike.
  map.insert(bottom, Vec3(0.05, 0, 0.8));
  loaded.insert(bottom, Vec3(0.05, 0, 0.8));
  EXPECT_EQ(loaded.to_bytes(), map.to_bytes());
  EXPECT_THROW(bpl::OccupancyMap::from_bytes(b, {0.02, 2.0}, bytes.substr(0, bytes.size() - 1)), binpick::InputError);
  EXPECT_THROW(bpl::OccupancyMap::from_bytes(b, {0.02, 2.0}, bytes + '\0'), binpick::InputError);
  // A chain of nodes (a log-odds, then child 0 only): 17 nodes fit OctoMap's 16-level tree
  // below its root, 18 do not; a NaN log-odds is no map either. (OctoMap's reader would read
  // on past the end of the data, to any depth.)
  const auto chain = [](int nodes, float log_odds = 0.5f) {
    std::string s;
    for (int i = 0; i < nodes; ++i) {
      s.append(reinterpret_cast<const char*>(&log_odds), sizeof(log_odds));
      s += i + 1 < nodes ? '\x01' : '\x00';
    }
    return s;
  };
  EXPECT_EQ(bpl::OccupancyMap::from_bytes(b, {0.02, 2.0}, chain(17)).resolution(), 0.02);
  EXPECT_THROW(bpl::OccupancyMap::from_bytes(b, {0.02, 2.0}, chain(18)), binpick::InputError);
  EXPECT_THROW(bpl::OccupancyMap::from_bytes(b, {0.02, 2.0}, chain(3, NAN)), binpick::InputError);
  EXPECT_THROW(bpl::OccupancyMap::from_bytes(b, {0.02, 2.0}, std::string(40, '\xff')), binpick::InputError);
}

TEST(ViewPlanner, LaterTrialPrefersTheViewPastAnOccupiedWall) {
  // A wall of occupied cells across the bin at x = 0 and a roof over x in [-0.06, 0] hide the
  // occluded block under the roof from a camera on the +x side and from straight above; a
  // camera on the -x side sees under the roof.
  const auto b = bin(0.15);
  bpl::OccupancyMap map(b, {0.02, 2.0});
  for (double y = -0.14; y <= 0.14; y += 0.01)
    for (double z = 0.015; z <= 0.16; z += 0.01) map.set_occupied(Vec3(0.01, y, z));
  for (double x = -0.07; x <= 0.01; x += 0.01)
    for (double y = -0.14; y <= 0.14; y += 0.01) map.set_occupied(Vec3(x, y, 0.15));
  // Everything else observed free, except a hidden block at x in [-0.06, 0].
  for (double x = -0.19; x <= 0.19; x += 0.02)
    for (double y = -0.14; y <= 0.14; y += 0.02)
      for (double z = 0.01; z <= 0.16; z += 0.02)
        if ((x < -0.07 || x > 0.0) && std::abs(x - 0.01) > 0.011) map.set_free(Vec3(x, y, z));
  const auto occluded = map.occluded_cells();
  ASSERT_GT(occluded.size(), 50u);
  auto camera = kinect();
  camera.noise.enabled = false;
  const bpl::RevealPredictor predictor(map, {}, camera);
  EXPECT_EQ(predictor.occluded_cells(), static_cast<int>(occluded.size()));
  const auto view_from = [&](double side) {
    const Vec3 n = Vec3(side * std::sin(0.7), 0, std::cos(0.7));
    Pose T = Pose::Identity();
    T.translation() = Vec3(0, 0, 0.01) + 0.7 * n;
    T.linear() = bpl::look_rotation(-n, b);
    return T;
  };
  const int from_minus = predictor.revealed(view_from(-1));
  const int from_plus = predictor.revealed(view_from(+1));
  EXPECT_GT(from_minus, 2 * from_plus) << from_minus << " vs " << from_plus;
  // The planner: of the icosahedron's kept candidates, one on the -x side wins.
  bpl::ViewPlannerParams p;
  p.distances = {0.7};
  const auto plan = bpl::ViewPlanner(project_arm(), b, bg::Table{}, camera, p).plan_later_trial(map);
  p.num_threads = 1;
  const auto alone = bpl::ViewPlanner(project_arm(), b, bg::Table{}, camera, p).plan_later_trial(map);
  EXPECT_EQ(alone.best, plan.best);
  EXPECT_EQ(alone.revealed_cells, plan.revealed_cells) << "the same plan on any number of threads";
  ASSERT_EQ(alone.candidates.size(), plan.candidates.size());
  for (std::size_t k = 0; k < plan.candidates.size(); ++k) EXPECT_EQ(alone.candidates[k].score, plan.candidates[k].score);
  EXPECT_EQ(plan.occluded_cells, static_cast<int>(occluded.size()));
  ASSERT_TRUE(plan.found());
  EXPECT_LT(plan.candidates[static_cast<std::size_t>(plan.best)].T_world_camera.translation().x(), -0.1)
      << "the view from the -x side wins";
  for (const auto& c : plan.candidates)
    if (c.rejection == bpl::Rejection::None) {
      const double side = c.T_world_camera.translation().x();
      EXPECT_EQ(c.score, predictor.revealed(c.T_world_camera));
      if (side > -0.01) {
        EXPECT_LT(c.score, from_minus / 2) << "face " << c.face;
      }
    }
}

TEST(ViewPlanner, LaterTrialLeavesTheSensorPoseOnlyForMoreThanTheSwitchMargin) {
  // The occluded block of the test above under a roof at x in [-0.06, 0], seen from the -x
  // side; the cell's sensor pose, an extra view tilted less, reveals less. The planner
  // leaves it for the best candidate only if that one's predicted cells exceed
  // (1 + switch_gain) x the pose's + switch_cells.
  const auto b = bin(0.15);
  bpl::OccupancyMap map(b, {0.02, 2.0});
  for (double x = -0.07; x <= 0.01; x += 0.01)
    for (double y = -0.14; y <= 0.14; y += 0.01) map.set_occupied(Vec3(x, y, 0.15));
  for (double x = -0.19; x <= 0.19; x += 0.02)
    for (double y = -0.14; y <= 0.14; y += 0.02)
      for (double z = 0.01; z <= 0.16; z += 0.02)
        if (x < -0.07 || x > 0.0) map.set_free(Vec3(x, y, z));
  auto camera = kinect();
  camera.noise.enabled = false;
  const Vec3 n = Vec3(-std::sin(0.25), 0, std::cos(0.25));
  Pose sensor = Pose::Identity();
  sensor.translation() = Vec3(0, 0, 0.01) + 0.7 * n;
  sensor.linear() = bpl::look_rotation(-n, b);
  bpl::ViewPlannerParams p;
  p.distances = {0.7};
  p.extra_views = {sensor};
  p.switch_gain = 0;
  p.switch_cells = 0;
  const auto plan_with = [&](double gain, int cells) {
    p.switch_gain = gain;
    p.switch_cells = cells;
    return bpl::ViewPlanner(project_arm(), b, bg::Table{}, camera, p).plan_later_trial(map);
  };
  const auto free = plan_with(0, 0);
  ASSERT_TRUE(free.found());
  ASSERT_EQ(free.candidates[0].rejection, bpl::Rejection::None) << free.candidates[0].reason;
  ASSERT_NE(free.best, 0) << "without a margin, the most revealing candidate";
  const double best = free.candidates[static_cast<std::size_t>(free.best)].score, pose = free.candidates[0].score;
  ASSERT_GT(best, 1.5 * pose + 2) << best << " vs " << pose;
  for (const auto& c : free.candidates) EXPECT_TRUE(c.rejection != bpl::Rejection::None || c.score <= best);
  // The margin in cells: just below the gain, the best; at it, the sensor pose.
  const int gap = static_cast<int>(best - pose);
  EXPECT_EQ(plan_with(0, gap - 1).best, free.best);
  EXPECT_EQ(plan_with(0, gap).best, 0);
  // The relative margin: the same boundary.
  const double ratio = best / pose - 1;
  EXPECT_EQ(plan_with(ratio - 0.01, 0).best, free.best);
  EXPECT_EQ(plan_with(ratio + 0.01, 0).best, 0);
  // The revealed cells are the chosen view's.
  const auto kept = plan_with(ratio + 0.01, 0);
  EXPECT_EQ(static_cast<double>(kept.revealed_cells.size()), pose);
  EXPECT_THROW(plan_with(-0.1, 0), binpick::InputError);
  EXPECT_THROW(plan_with(0, -1), binpick::InputError);
}
