// Grasps (antipodal sampling on a box, against its geometry), the swept-volume feature
// (against an analytic finger box), and the SweptVolumeDiscriminator (separable synthetic
// trials; save/load round trip; bad training sets and model files).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/ml.hpp>

#include "binpick/error.hpp"
#include "binpick/eval/discriminator_evaluation.hpp"
#include "binpick/geometry/cell_geometry.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/pipeline/cell.hpp"
#include "binpick/pipeline/view_planning.hpp"
#include "binpick/planning/grasp.hpp"
#include "binpick/planning/grasp_selection.hpp"
#include "binpick/planning/swept_volume.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace bpl = binpick::planning;
namespace bg = binpick::geometry;
using binpick::Pose;
using binpick::Vec3;

namespace {

const Vec3 kBoxHalf(0.02, 0.01, 0.03);

// The box's extent along a unit direction (its support width).
double box_extent(const Vec3& d) { return 2 * (kBoxHalf.array() * d.array().abs()).sum(); }

// How far the line from c (inside the box) along the unit d runs before it leaves the box.
double box_exit(const Vec3& c, const Vec3& d) {
  double t = 1e9;
  for (int i = 0; i < 3; ++i)
    if (std::abs(d[i]) > 1e-12) t = std::min(t, (kBoxHalf[i] - std::copysign(1.0, d[i]) * c[i]) / std::abs(d[i]));
  return t;
}

}  // namespace

TEST(Grasp, AntipodalGraspsOfABoxCloseAcrossParallelFacesAndClearIt) {
  const auto mesh = bg::box_mesh(kBoxHalf);
  const bg::GripperGeometry gripper;
  bpl::AntipodalParams params;
  params.seed = 3;
  const double cone = params.friction_cone_deg * M_PI / 180;
  for (double tilt : {0.0, 8.0}) {
    params.max_tilt_deg = tilt;
    const auto grasps = bpl::antipodal_grasps(mesh, gripper, params);
    ASSERT_EQ(static_cast<int>(grasps.size()), params.max_grasps) << "tilt " << tilt;
    for (const auto& g : grasps) {
      const Vec3 x = g.T_object_tool.linear().col(0), z = g.T_object_tool.linear().col(2);
      // Closing across two opposite faces, within the tilt of their normal (a box axis); the
      // quality is what the angle leaves of the friction cone, at both contacts alike.
      const double angle = std::acos(std::min(1.0, x.cwiseAbs().maxCoeff()));
      EXPECT_LE(angle, tilt * M_PI / 180 + 1e-9) << x.transpose();
      EXPECT_NEAR(g.contact_quality, 1 - angle / cone, 1e-6);
      EXPECT_NEAR(x.dot(z), 0.0, 1e-9);
      // The contact line passes `depth` behind the fingertips, its contacts symmetric about
      // the tool's centre on the box's surface; the opening is their distance plus the margin.
      const Vec3 centre = g.T_object_tool.translation() - params.depth * z;
      ASSERT_TRUE((centre.cwiseAbs().array() <= kBoxHalf.array() + 1e-9).all());
      const double half_width = box_exit(centre, x);
      EXPECT_NEAR(box_exit(centre, -x), half_width, 1e-6) << "the contacts are symmetric about the tool's centre";
      EXPECT_NEAR(g.opening, std::min(2 * half_width + params.opening_margin, gripper.max_opening), 1e-6);
      if (tilt == 0) {
        EXPECT_NEAR(2 * half_width, box_extent(x), 1e-6);
      }
      // No corner of the box in a finger, its path or behind the palm.
      const Pose T_tool_object = g.T_object_tool.inverse();
      for (int c = 0; c < 8; ++c) {
        const Vec3 corner(c & 1 ? kBoxHalf.x() : -kBoxHalf.x(), c & 2 ? kBoxHalf.y() : -kBoxHalf.y(), c & 4 ? kBoxHalf.z() : -kBoxHalf.z());
        EXPECT_FALSE(bpl::blocks_gripper(T_tool_object * corner, gripper, g.opening));
      }
    }
    // Same seed, same grasps; another seed, other grasps.
    const auto again = bpl::antipodal_grasps(mesh, gripper, params);
    for (std::size_t i = 0; i < grasps.size(); ++i) EXPECT_TRUE(again[i].T_object_tool.isApprox(grasps[i].T_object_tool, 0.0));
    auto other = params;
    other.seed = 4;
    EXPECT_FALSE(bpl::antipodal_grasps(mesh, gripper, other)[0].T_object_tool.isApprox(grasps[0].T_object_tool, 1e-6));
  }
  // A gripper too small for every width of the box: none.
  bg::GripperGeometry tiny = gripper;
  tiny.max_opening = 0.02;
  EXPECT_TRUE(bpl::antipodal_grasps(mesh, tiny, params).empty());
}

TEST(Grasp, AThinPlateIsGraspedAcrossItsWidthAndLevelNotOnlyPinchedAcrossItsThickness) {
  // A 9 x 3.3 cm plate 2 mm thick: its two large faces draw 94 % of the samples. Each closing
  // direction takes its turn, so the set also closes across the 3.3 cm width, and some of
  // those exactly along the faces' normal: level when the plate lies flat.
  const Vec3 half(0.045, 0.0165, 0.001);
  const auto grasps = bpl::antipodal_grasps(bg::box_mesh(half), bg::GripperGeometry{}, {});
  int thickness = 0, width = 0, level = 0;
  for (const auto& g : grasps) {
    const Vec3 x = g.T_object_tool.linear().col(0);
    thickness += std::abs(x.z()) > std::cos(10 * M_PI / 180);
    if (std::abs(x.y()) > std::cos(10 * M_PI / 180)) {
      ++width;
      level += std::abs(x.z()) < 1e-9;
      EXPECT_NEAR(g.opening, 2 * half.y() + 0.02, 1e-6) << "across the whole width, with the margin";
    }
  }
  EXPECT_GE(thickness, 4);
  EXPECT_GE(width, 8);
  EXPECT_GE(level, 4);
}

TEST(Grasp, TheOpenGripperIsBlockedByWhatLiesInAFingerItsPathOrBehindThePalm) {
  const bg::GripperGeometry gripper;  // 7 cm fingers, 8 mm thick, 2 cm wide
  const double opening = 0.04;        // the fingers' inner faces at x = +-2 cm
  EXPECT_TRUE(bpl::blocks_gripper(Vec3(0.024, 0, -0.01), gripper, opening)) << "in a finger";
  EXPECT_TRUE(bpl::blocks_gripper(Vec3(-0.024, 0.009, -0.2), gripper, opening)) << "in the column the finger came down";
  EXPECT_TRUE(bpl::blocks_gripper(Vec3(0.0, 0, -0.08), gripper, opening)) << "behind the palm";
  EXPECT_FALSE(bpl::blocks_gripper(Vec3(0.024, 0, 0.01), gripper, opening)) << "in front of a fingertip: never reached";
  EXPECT_FALSE(bpl::blocks_gripper(Vec3(0.0, 0, -0.05), gripper, opening)) << "between the fingers";
  EXPECT_FALSE(bpl::blocks_gripper(Vec3(0.024, 0.011, -0.01), gripper, opening)) << "beside the finger";
  EXPECT_FALSE(bpl::blocks_gripper(Vec3(0.029, 0, -0.01), gripper, opening)) << "outside the finger";
  EXPECT_TRUE(bpl::blocks_gripper(Vec3(0.0285, 0, -0.01), gripper, opening, 0.001)) << "within the margin";
}

TEST(Grasp, ToolPoseAndValidation) {
  const Pose T = bpl::tool_pose(Vec3(0.01, 0, 0), Vec3(0, 0, -2), Vec3(0, 3, 0), "cell.yaml");
  EXPECT_TRUE(T.linear().col(2).isApprox(Vec3(0, 0, -1)));
  EXPECT_TRUE(T.linear().col(0).isApprox(Vec3(0, 1, 0)));
  EXPECT_NEAR(T.linear().determinant(), 1.0, 1e-12);
  EXPECT_THROW(bpl::tool_pose(Vec3::Zero(), Vec3(0, 0, 1), Vec3(0, 0.1, 1), "cell.yaml"), binpick::InputError);
  EXPECT_THROW(bpl::tool_pose(Vec3::Zero(), Vec3::Zero(), Vec3(1, 0, 0), "cell.yaml"), binpick::InputError);
  const bg::GripperGeometry gripper;
  EXPECT_NO_THROW(bpl::validate_grasps({{T, 0.05}}, gripper, "cell.yaml"));
  try {
    bpl::validate_grasps({{T, 0.05}, {T, 0.0}}, gripper, "cell.yaml");
    FAIL() << "a zero opening is accepted";
  } catch (const binpick::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grasps[1].opening"), std::string::npos) << e.what();
  }
  EXPECT_THROW(bpl::validate_grasps({{T, 0.2}}, gripper, "cell.yaml"), binpick::InputError);
}

TEST(Grasp, TheGripperIsClearWhereNoPointBlocksIt) {
  // gripper_clear() against blocks_gripper() on every point, for tool poses all around a
  // bumpy 12 x 8 cm patch (fingers across it, beside it, tilted, far off).
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 3000; ++i) {
    const double x = 0.06 * u(rng), y = 0.04 * u(rng);
    points.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(0.01 * std::sin(40 * x) * std::cos(30 * y)));
  }
  const binpick::perception::NearestNeighbors tree(points);
  const bg::GripperGeometry gripper;
  int clear = 0, blocked = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Pose T_world_tool(Eigen::AngleAxisd(M_PI * u(rng), Vec3(u(rng), u(rng), u(rng)).normalized()));
    T_world_tool.translation() = Vec3(0.08 * u(rng), 0.06 * u(rng), 0.05 * u(rng));
    const double opening = 0.01 + 0.045 * (u(rng) + 1), margin = trial % 2 ? 0.001 : 0.0;
    const Pose T_tool_world = T_world_tool.inverse();
    const bool expected = std::none_of(points.begin(), points.end(), [&](const Eigen::Vector3f& q) {
      return bpl::blocks_gripper(T_tool_world * q.cast<double>(), gripper, opening, margin);
    });
    ASSERT_EQ(bpl::gripper_clear(T_world_tool, gripper, opening, tree, margin), expected) << "trial " << trial;
    (expected ? clear : blocked) += 1;
  }
  EXPECT_GT(clear, 30);
  EXPECT_GT(blocked, 30);
}

TEST(SweptVolume, PointsInsideTheFingerBoxesLandInTheirCells) {
  bg::Bin bin;  // 40 x 30 cm, its bottom centre at the origin
  const bg::GripperGeometry gripper;
  const bpl::SweptVolume volume(gripper, bin);
  const auto& p = volume.params();
  ASSERT_EQ(volume.cell_count(), 2 * 3 * 2 * 4);
  ASSERT_EQ(volume.feature_size(), volume.cell_count() + 7);
  // The tool straight down at the bin's centre, 5 cm up, opened to 6 cm: the +x finger sweeps
  // x in [0, 0.038], y in [-0.01, 0.01], z in [-0.07, 0] of the tool frame.
  Pose T_world_tool = Pose::Identity();
  T_world_tool.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();  // z down
  T_world_tool.translation() = Vec3(0, 0, 0.05);
  const double opening = 0.06;
  std::vector<Eigen::Vector3f> points;
  const auto add = [&](const Vec3& p_tool, int n) {
    for (int i = 0; i < n; ++i) points.push_back((T_world_tool * p_tool).cast<float>());
  };
  add(Vec3(0.020, 0.005, -0.030), 5);   // +x finger: closing cell 1 (of 3), width 1, length 1
  add(Vec3(-0.035, -0.005, -0.065), 30);// -x finger: outermost cell 0, width 0, length 3 (saturates)
  add(Vec3(0.045, 0, -0.03), 7);        // beyond the open finger
  add(Vec3(0.02, 0.015, -0.03), 7);     // beside the finger
  add(Vec3(0.02, 0, 0.005), 7);         // in front of the tips
  add(Vec3(0.02, 0, -0.075), 7);        // behind the palm side of the box
  add(Vec3(-0.01, 0.0, -0.01), 3);      // -x finger, but the target's own points
  const binpick::perception::NearestNeighbors scene(points);
  const auto target = volume.target_points(scene, binpick::perception::NearestNeighbors({(T_world_tool * Vec3(-0.01, 0.001, -0.01)).cast<float>()}));
  EXPECT_EQ(std::count(target.begin(), target.end(), true), 3) << "the 3 points 1 mm from the target's one, within its 4 mm";
  for (std::size_t i = 0; i < points.size(); ++i) EXPECT_EQ(target[i], i >= points.size() - 3) << "point " << i;
  const auto f = volume.feature(scene, target, T_world_tool, opening, {0.7, 0.05, {}});
  ASSERT_EQ(static_cast<int>(f.values.size()), volume.feature_size());
  EXPECT_EQ(f.points_in_volume, 35);
  const int cells = p.cells_closing * p.cells_width * p.cells_length;
  const auto index = [&](int finger, int c, int w, int l) { return finger * cells + (c * p.cells_width + w) * p.cells_length + l; };
  for (int i = 0; i < 2 * cells; ++i) {
    const float expected = i == index(1, 1, 1, 1) ? 5.0f / 20 : i == index(0, 0, 0, 3) ? 1.0f : 0.0f;
    EXPECT_FLOAT_EQ(f.values[static_cast<std::size_t>(i)], expected) << "cell " << i;
  }
  EXPECT_NEAR(f.approach_angle, 0.0, 1e-9);
  EXPECT_NEAR(f.wall_distance, 0.15, 1e-9);
  EXPECT_FLOAT_EQ(f.values[static_cast<std::size_t>(2 * cells)], 0.0f);
  EXPECT_FLOAT_EQ(f.values[static_cast<std::size_t>(2 * cells + 1)], 1.0f);
  EXPECT_FLOAT_EQ(f.values[static_cast<std::size_t>(2 * cells + 2)], 0.7f) << "contact quality";
  EXPECT_FLOAT_EQ(f.values[static_cast<std::size_t>(2 * cells + 3)], 0.6f) << "opening over the gripper's 10 cm";
  EXPECT_FLOAT_EQ(f.values[static_cast<std::size_t>(2 * cells + 4)], 0.25f) << "a 5 cm object over the 20 cm scale";
  EXPECT_FLOAT_EQ(f.values[static_cast<std::size_t>(2 * cells + 5)], 0.0f) << "no grip given";
  EXPECT_FLOAT_EQ(f.values[static_cast<std::size_t>(2 * cells + 6)], 0.0f);
  EXPECT_FLOAT_EQ(volume.feature(scene, target, T_world_tool, opening, {1.5, 0.5, {}}).values[static_cast<std::size_t>(2 * cells + 4)], 1.0f)
      << "clamped";
  EXPECT_THROW(volume.feature(scene, std::vector<bool>(points.size() - 1), T_world_tool, opening, {}), binpick::InputError)
      << "one target flag per scene point";
  // The box itself.
  const auto box = bpl::finger_swept_box(gripper, opening, +1);
  EXPECT_TRUE(box.size.isApprox(Vec3(0.019, 0.01, 0.035)));
  EXPECT_TRUE(box.T_parent_primitive.translation().isApprox(Vec3(0.019, 0, -0.035)));
}

TEST(SweptVolume, TheGripIsThePadDepthAndGravitysLeverAboutTheClosingLine) {
  // A 60 x 40 x 4 mm plate lying flat (points every 1 mm through its volume, centroid at
  // z = 2 mm), taken across its width 2 cm from its centre, the tips 1 mm above its underside.
  std::vector<Eigen::Vector3f> plate;
  for (int i = -30; i <= 30; ++i)
    for (int j = -20; j <= 20; ++j)
      for (int k = 0; k <= 4; ++k) plate.emplace_back(0.001f * static_cast<float>(i), 0.001f * static_cast<float>(j), 0.001f * static_cast<float>(k));
  const bg::GripperGeometry gripper;
  const Vec3 down = -Vec3::UnitZ();
  const auto tool = [](const Vec3& position, const Vec3& closing) {
    Pose T = Pose::Identity();
    T.linear().col(0) = closing;
    T.linear().col(2) = -Vec3::UnitZ();
    T.linear().col(1) = T.linear().col(2).cross(closing);
    T.translation() = position;
    return T;
  };
  const Pose across = tool(Vec3(0.02, 0, 0.001), Vec3::UnitY());
  const auto grip = bpl::grip_of(plate, across, 0.06, gripper, down);
  EXPECT_NEAR(grip.pad_depth, 0.003, 1e-6) << "the plate's top, 3 mm behind the tips";
  EXPECT_NEAR(grip.gravity_arm, 0.02, 1e-6) << "the closing line 2 cm from the centroid";
  // Along the plate's length, 1 cm off its centre line; and through the centroid.
  EXPECT_NEAR(bpl::grip_of(plate, tool(Vec3(0, 0.01, 0.001), Vec3::UnitX()), 0.08, gripper, down).gravity_arm, 0.01, 1e-6);
  EXPECT_NEAR(bpl::grip_of(plate, tool(Vec3(0, 0, 0.001), Vec3::UnitX()), 0.08, gripper, down).gravity_arm, 0.0, 1e-6);
  // Tips below the plate's underside: the pads hold its whole thickness.
  EXPECT_NEAR(bpl::grip_of(plate, tool(Vec3(0.02, 0, -0.002), Vec3::UnitY()), 0.06, gripper, down).pad_depth, 0.006, 1e-6);
  // Nothing between the fingers (closed too narrow for the plate's 4 cm width, yet offset so no
  // point is inside): no pad depth.
  EXPECT_EQ(bpl::grip_of(plate, tool(Vec3(0.2, 0, 0.001), Vec3::UnitY()), 0.06, gripper, down).pad_depth, 0.0);
  // In the feature: pad depth over the finger length, the arm over arm_scale (5 cm).
  const bg::Bin bin;
  const bpl::SweptVolume volume(gripper, bin);
  const binpick::perception::NearestNeighbors scene(plate);
  const auto f = volume.feature(scene, volume.target_points(scene, scene), across, 0.06, {1.0, 0.07, grip});
  EXPECT_EQ(f.points_in_volume, 0) << "the plate's own points";
  ASSERT_EQ(static_cast<int>(f.values.size()), volume.feature_size());
  EXPECT_NEAR(f.values[f.values.size() - 2], 0.003 / gripper.finger_length, 1e-6);
  EXPECT_NEAR(f.values.back(), 0.02 / 0.05, 1e-6);
}

namespace {

// The values of a feature after the fingers' cells (approach, wall, contact quality, opening,
// size, pad depth, gravity arm).
constexpr int kGraspValues = 7;

// Synthetic trials: success when the fingers' cells hold little (mean below 0.3), with 5 %
// of the labels flipped.
std::vector<bpl::TrainingSample> synthetic(int n, std::uint64_t seed, int size) {
  std::vector<bpl::TrainingSample> out;
  std::uint64_t s = seed;
  const auto uniform = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  for (int i = 0; i < n; ++i) {
    bpl::TrainingSample t;
    const double clutter = uniform() * 0.6;
    double mean = 0;
    for (int k = 0; k < size - kGraspValues; ++k) {
      t.feature.push_back(static_cast<float>(std::clamp(clutter + 0.3 * (uniform() - 0.5), 0.0, 1.0)));
      mean += t.feature.back();
    }
    for (int k = 0; k < kGraspValues; ++k) t.feature.push_back(static_cast<float>(uniform()));
    t.success = (mean / (size - kGraspValues) < 0.3) != (uniform() < 0.05);
    t.provenance = "synthetic " + std::to_string(i);
    out.push_back(t);
  }
  return out;
}

}  // namespace

TEST(Discriminator, BothClassifiersLearnASeparableRuleAndSurviveSaveAndLoad) {
  const bpl::SweptVolumeParams grid;
  const int size = 2 * 3 * 2 * 4 + kGraspValues;
  const auto train = synthetic(300, 1, size), test = synthetic(200, 2, size);
  binpick::test::TempDir dir;
  for (auto kind : {bpl::ClassifierKind::LinearSvm, bpl::ClassifierKind::RandomForest}) {
    bpl::DiscriminatorParams params;
    params.kind = kind;
    bg::GripperGeometry gripper;
    gripper.min_opening = 0.016;
    const auto model = bpl::SweptVolumeDiscriminator::train(train, params, grid, gripper);
    int correct = 0;
    std::vector<double> scores;
    std::vector<bool> labels;
    for (const auto& t : test) {
      const double p = model.probability(t.feature);
      ASSERT_GE(p, 0.0);
      ASSERT_LE(p, 1.0);
      correct += (p >= 0.5) == t.success;
      scores.push_back(p);
      labels.push_back(t.success);
    }
    int bayes = 0;  // the rule itself, scored against the flipped labels
    for (const auto& t : test) bayes += (std::accumulate(t.feature.begin(), t.feature.end() - kGraspValues, 0.0) / (size - kGraspValues) < 0.3) == t.success;
    EXPECT_GE(correct, bayes - 10) << bpl::to_string(kind) << ": held-out accuracy " << correct << " / 200, the rule's " << bayes;
    EXPECT_GE(binpick::eval::roc_auc(scores, labels), 0.9) << bpl::to_string(kind);
    const auto path = dir.path() / (bpl::to_string(kind) + ".json");
    model.save(path);
    const auto loaded = bpl::SweptVolumeDiscriminator::load(path);
    EXPECT_EQ(loaded.kind(), kind);
    EXPECT_EQ(loaded.feature_size(), size);
    EXPECT_EQ(loaded.training_samples(), 300);
    ASSERT_TRUE(loaded.gripper().has_value()) << "the model records the gripper of its trials";
    EXPECT_EQ(bpl::gripper_difference(*loaded.gripper(), gripper, 0), "");
    EXPECT_FALSE(bpl::SweptVolumeDiscriminator::train(train, params, grid).gripper().has_value());
    for (const auto& t : test) ASSERT_EQ(loaded.probability(t.feature), model.probability(t.feature)) << bpl::to_string(kind);
    // Same seed, same model.
    const auto again = bpl::SweptVolumeDiscriminator::train(train, params, grid);
    for (const auto& t : test) ASSERT_EQ(again.probability(t.feature), model.probability(t.feature));
  }
  const auto cv = binpick::eval::cross_validate(train, {}, grid, 5, 1);
  EXPECT_EQ(cv.folds, 5);
  EXPECT_GE(cv.accuracy, 0.85);
  EXPECT_GE(cv.roc_auc, 0.9);
}

// Model selection picks, of the candidates, the one whose own cross-validation scores best,
// with the folds the smaller class allows, and keeps the given kind with too few of a class.
TEST(Discriminator, ModelSelectionTakesTheCandidateWithTheBestCrossValidatedAuc) {
  const bpl::SweptVolumeParams grid;
  const int size = 2 * 3 * 2 * 4 + kGraspValues;
  auto trials = synthetic(120, 3, size);
  bpl::DiscriminatorParams params;
  params.kind = bpl::ClassifierKind::LinearSvm;
  const std::vector<bpl::ClassifierKind> both{bpl::ClassifierKind::LinearSvm, bpl::ClassifierKind::RandomForest};
  const auto selection = binpick::eval::select_classifier(trials, params, both, grid, 5, 7);
  ASSERT_EQ(selection.folds, 5);
  ASSERT_EQ(selection.scores.size(), 2u);
  for (const auto& [kind, cv] : selection.scores) {
    auto candidate = params;
    candidate.kind = kind;
    EXPECT_EQ(cv.roc_auc, binpick::eval::cross_validate(trials, candidate, grid, 5, 7).roc_auc) << bpl::to_string(kind);
  }
  const auto& [svm, forest] = std::pair{selection.scores[0].cross_validation, selection.scores[1].cross_validation};
  EXPECT_EQ(selection.params.kind, forest.roc_auc > svm.roc_auc ? bpl::ClassifierKind::RandomForest : bpl::ClassifierKind::LinearSvm);
  // Three failures: three folds; one: none, and the given kind.
  int failures = 0;
  std::vector<bpl::TrainingSample> few;
  for (const auto& s : trials)
    if (s.success || failures++ < 3) few.push_back(s);
  EXPECT_EQ(binpick::eval::select_classifier(few, params, both, grid, 5, 7).folds, 3);
  std::vector<bpl::TrainingSample> one;
  for (const auto& s : few)
    if (s.success || std::none_of(one.begin(), one.end(), [](const bpl::TrainingSample& o) { return !o.success; })) one.push_back(s);
  const auto none = binpick::eval::select_classifier(one, params, both, grid, 5, 7);
  EXPECT_EQ(none.folds, 0);
  EXPECT_TRUE(none.scores.empty());
  EXPECT_EQ(none.params.kind, bpl::ClassifierKind::LinearSvm);
  EXPECT_THROW(binpick::eval::select_classifier(trials, params, {}, grid, 5, 7), binpick::InputError);
}

TEST(Discriminator, RocAucMatchesPairCounting) {
  const std::vector<double> s{0.1, 0.4, 0.35, 0.8, 0.4, 0.9, 0.2};
  const std::vector<bool> y{false, true, false, true, false, true, true};
  double wins = 0, pairs = 0;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = 0; j < s.size(); ++j)
      if (y[i] && !y[j]) {
        pairs += 1;
        wins += s[i] > s[j] ? 1 : s[i] == s[j] ? 0.5 : 0;
      }
  EXPECT_DOUBLE_EQ(binpick::eval::roc_auc(s, y), wins / pairs);
}

TEST(Discriminator, BadTrainingSetsAndModelFilesAreErrors) {
  const bpl::SweptVolumeParams grid;
  const int size = 2 * 3 * 2 * 4 + kGraspValues;
  EXPECT_THROW(bpl::SweptVolumeDiscriminator::train({}, {}, grid), binpick::InputError);
  auto one_class = synthetic(20, 1, size);
  for (auto& t : one_class) t.success = true;
  EXPECT_THROW(bpl::SweptVolumeDiscriminator::train(one_class, {}, grid), binpick::InputError);
  auto wrong_size = synthetic(20, 1, size);
  wrong_size[3].feature.pop_back();
  EXPECT_THROW(bpl::SweptVolumeDiscriminator::train(wrong_size, {}, grid), binpick::InputError);
  auto nan = synthetic(20, 1, size);
  nan[2].feature[0] = std::nanf("");
  EXPECT_THROW(bpl::SweptVolumeDiscriminator::train(nan, {}, grid), binpick::InputError);

  binpick::test::TempDir dir;
  const auto model = bpl::SweptVolumeDiscriminator::train(synthetic(100, 1, size), {}, grid);
  EXPECT_THROW(model.probability(std::vector<float>(static_cast<std::size_t>(size - 1), 0.0f)), binpick::InputError);
  const auto path = dir.path() / "model.json";
  model.save(path);
  std::ifstream in(path);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto edited = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    t.replace(at, from.size(), to);
    const auto p = dir.path() / "edited.json";
    std::ofstream(p) << t;
    return p;
  };
  const auto message = [](const std::filesystem::path& p) {
    try {
      bpl::SweptVolumeDiscriminator::load(p);
    } catch (const binpick::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(edited("\"format_version\": 4", "\"format_version\": 3")).find("format_version"), std::string::npos);
  EXPECT_NE(message(edited("\"feature_size\": 55", "\"feature_size\": 54")).find("feature_size"), std::string::npos);
  EXPECT_NE(message(edited("\"cells_length\": 4", "\"cells_length\": 5")).find("feature_size"), std::string::npos);
  // A grid whose feature size overflows an int (the fuzzer's cells_length 1111111114).
  EXPECT_NE(message(edited("\"cells_length\": 4", "\"cells_length\": 1111111114")).find("swept_volume.cells"), std::string::npos);
  EXPECT_NE(message(edited("\"classifier\": \"random_forest\"", "\"classifier\": \"linear_svm\"")).find("linear"), std::string::npos);
  EXPECT_NE(message(dir.path() / "missing.json").find("not found"), std::string::npos);
  // Trees that are not trees (the fuzzer's class index out of range crashed OpenCV's predict
  // when the file held OpenCV's model): a child before its parent, a feature out of range,
  // a leaf of another class.
  const auto tree_edited = [&](const std::string& key, int value) {
    auto j = nlohmann::json::parse(text);
    auto& tree = j["forest"]["trees"][0];
    std::size_t node = 0;  // the root (a split), or for a label the first leaf
    if (key == "label")
      while (tree["var"][node].get<int>() >= 0) ++node;
    tree[key][node] = value;
    const auto p = dir.path() / "tree.json";
    std::ofstream(p) << j.dump();
    return p;
  };
  EXPECT_NE(message(tree_edited("left", 0)).find("forest.trees[0]"), std::string::npos);
  EXPECT_NE(message(tree_edited("var", size)).find("node 0"), std::string::npos);
  EXPECT_NE(message(tree_edited("label", 7)).find("forest.trees[0]"), std::string::npos);
}

// binpick evaluates the exported model; OpenCV's own prediction with the same training is the
// reference: the fraction of trees voting held, and the SVM's raw decision value.
TEST(Discriminator, ExportedModelsPredictAsOpenCv) {
  const int size = 2 * 3 * 2 * 4 + kGraspValues;
  const auto train = synthetic(120, 3, size), test = synthetic(60, 4, size);
  cv::Mat x(static_cast<int>(train.size()), size, CV_32F), y(static_cast<int>(train.size()), 1, CV_32S);
  for (std::size_t i = 0; i < train.size(); ++i) {
    std::copy(train[i].feature.begin(), train[i].feature.end(), x.ptr<float>(static_cast<int>(i)));
    y.at<int>(static_cast<int>(i)) = train[i].success;
  }
  const bpl::DiscriminatorParams params;  // the forest as train() builds it, same seed
  const auto ours = bpl::SweptVolumeDiscriminator::train(train, params, {});
  cv::theRNG().state = params.seed;
  const auto forest = cv::ml::RTrees::create();
  forest->setMaxDepth(params.forest_max_depth);
  forest->setMinSampleCount(params.forest_min_samples);
  forest->setCVFolds(0);
  forest->setUseSurrogates(false);
  forest->setCalculateVarImportance(false);
  forest->setActiveVarCount(0);
  forest->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER, params.forest_trees, 0));
  forest->train(cv::ml::TrainData::create(x, cv::ml::ROW_SAMPLE, y));
  int differing = 0;
  for (const auto& s : test) {
    cv::Mat votes;
    forest->getVotes(cv::Mat(1, size, CV_32F, const_cast<float*>(s.feature.data())), votes, 0);
    double held = 0, total = 0;
    for (int c = 0; c < votes.cols; ++c) {
      total += votes.at<int>(1, c);
      if (votes.at<int>(0, c) == 1) held += votes.at<int>(1, c);
    }
    EXPECT_DOUBLE_EQ(ours.probability(s.feature), held / total);
    differing += ours.probability(s.feature) != ours.probability(test.front().feature);
  }
  EXPECT_GT(differing, 10) << "the test samples reach different leaves";

  bpl::DiscriminatorParams linear;
  linear.kind = bpl::ClassifierKind::LinearSvm;
  const auto svm_ours = bpl::SweptVolumeDiscriminator::train(train, linear, {});
  const auto svm = cv::ml::SVM::create();
  svm->setType(cv::ml::SVM::C_SVC);
  svm->setKernel(cv::ml::SVM::LINEAR);
  svm->setC(linear.svm_c);
  svm->setTermCriteria(cv::TermCriteria(cv::TermCriteria::MAX_ITER + cv::TermCriteria::EPS, 10000, 1e-6));
  svm->train(cv::ml::TrainData::create(x, cv::ml::ROW_SAMPLE, y));
  // p = 1 / (1 + exp(a f + b)) of OpenCV's decision value f, with the Platt sigmoid saved.
  binpick::test::TempDir dir;
  svm_ours.save(dir.path() / "svm.json");
  std::ifstream in(dir.path() / "svm.json");
  const auto platt = nlohmann::json::parse(in)["linear"]["platt"];
  for (const auto& s : test) {
    const double f = svm->predict(cv::Mat(1, size, CV_32F, const_cast<float*>(s.feature.data())), cv::noArray(),
                                  cv::ml::StatModel::RAW_OUTPUT);
    EXPECT_NEAR(svm_ours.probability(s.feature), 1 / (1 + std::exp(platt[0].get<double>() * f + platt[1].get<double>())), 1e-5);
  }
}

TEST(Grasp, EveryBundledPartHasAntipodalGrasps) {
  const bg::GripperGeometry gripper;
  for (const auto& name : bg::part_names()) {
    const auto part = bg::make_part(name);
    const auto grasps = bpl::antipodal_grasps(part.mesh, gripper);
    EXPECT_GE(grasps.size(), 12u) << name;
    EXPECT_LE(static_cast<int>(grasps.size()), bpl::AntipodalParams{}.max_grasps) << name;
    for (const auto& g : grasps) {
      const Pose T_tool_object = g.T_object_tool.inverse();
      for (const auto& v : part.mesh.vertices) ASSERT_FALSE(bpl::blocks_gripper(T_tool_object * v, gripper, g.opening)) << name;
    }
  }
}

TEST(Grasp, ACupIsPinchedAcrossItsWallAndGraspedAcrossItsOutside) {
  // The nominal cup: 3 cm outer radius, 2 mm wall, its axis z from the bottom at z = 0.
  const bg::CupParams cup;
  const auto mesh = bg::make_cup(cup).mesh;
  const bg::GripperGeometry gripper;
  const bpl::AntipodalParams params;
  const auto grasps = bpl::antipodal_grasps(mesh, gripper, params);
  int pinches = 0, across = 0;
  for (const auto& g : grasps) {
    const Vec3 x = g.T_object_tool.linear().col(0), z = g.T_object_tool.linear().col(2);
    const Vec3 centre = g.T_object_tool.translation() - params.depth * z;
    if (g.opening < 0.03) {
      // A pinch: the closing line within the tilt of radial, through the wall's middle (its
      // 2 mm seen along a line up to 8 degrees off), a finger inside the cup.
      ++pinches;
      const Vec3 radial = Vec3(centre.x(), centre.y(), 0).normalized();
      EXPECT_LE(std::acos(std::min(1.0, std::abs(x.dot(radial)))), (params.max_tilt_deg + 1) * M_PI / 180);
      EXPECT_NEAR(Vec3(centre.x(), centre.y(), 0).norm(), cup.radius - cup.wall_thickness / 2, 0.0005);
      EXPECT_GE(g.opening - params.opening_margin, cup.wall_thickness - 1e-4);
      EXPECT_LE(g.opening - params.opening_margin, cup.wall_thickness / std::cos(params.max_tilt_deg * M_PI / 180) + 1e-4);
    } else {
      ++across;
      EXPECT_NEAR(g.opening, std::min(gripper.max_opening, 2 * cup.radius + params.opening_margin), 0.002);
    }
  }
  EXPECT_GE(pinches, 4);
  EXPECT_GE(across, 4);
}

namespace {

// The default cell's arm and bin; the block's surface points (3 x 6 x 2 cm) every 5 mm.
struct Cell {
  bpl::RobotPlacement robot;
  bg::Bin bin;
  bg::Table table;
};

Cell default_cell() {
  const auto cell = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  return {binpick::pipeline::robot_placement(cell), cell.bin, cell.table};
}

std::vector<Eigen::Vector3f> block_points() {
  std::vector<Eigen::Vector3f> points;
  const Vec3 h(0.015, 0.03, 0.01);
  for (double x = -h.x(); x <= h.x() + 1e-9; x += 0.005)
    for (double y = -h.y(); y <= h.y() + 1e-9; y += 0.005)
      for (double z = -h.z(); z <= h.z() + 1e-9; z += 0.005)
        if (std::abs(std::abs(x) - h.x()) < 1e-9 || std::abs(std::abs(y) - h.y()) < 1e-9 || std::abs(std::abs(z) - h.z()) < 1e-9)
          points.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  return points;
}

// Top-down grasps of the block (its z up): across its 3 cm (x) and across its 6 cm (y); and one
// from the side.
std::vector<bpl::Grasp> block_grasps() {
  return {{bpl::tool_pose(Vec3(0, 0, -0.005), Vec3(0, 0, -1), Vec3(1, 0, 0), "test"), 0.05},
          {bpl::tool_pose(Vec3(0, 0, -0.005), Vec3(0, 0, -1), Vec3(0, 1, 0), "test"), 0.08},
          {bpl::tool_pose(Vec3(0.03, 0, 0), Vec3(-1, 0, 0), Vec3(0, 1, 0), "test"), 0.08}};
}

// A linear SVM on synthetic trials: success when the fingers' cells are empty, failure when
// 1 to 8 of them hold points.
bpl::SweptVolumeDiscriminator clutter_discriminator(int size) {
  std::vector<bpl::TrainingSample> trials;
  for (int i = 0; i < 200; ++i) {
    bpl::TrainingSample t;
    t.feature.assign(static_cast<std::size_t>(size), 0.0f);
    if (i % 2)
      for (int m = 0; m <= i % 8; ++m)
        t.feature[static_cast<std::size_t>((i * 7 + 5 * m) % (size - kGraspValues))] = 0.2f + 0.8f * static_cast<float>((i + m) % 5) / 4;
    t.feature[static_cast<std::size_t>(size - 1)] = static_cast<float>(i % 10) / 10;
    t.success = i % 2 == 0;
    trials.push_back(t);
  }
  bpl::DiscriminatorParams params;
  params.kind = bpl::ClassifierKind::LinearSvm;
  return bpl::SweptVolumeDiscriminator::train(trials, params, {});
}

Pose at(const bg::Bin& bin, double x, double y, double z) { return Pose(Eigen::Translation3d(bin.T_world_bin * Vec3(x, y, z))); }

// A sheet of half extents hx x hy lying on z = 0, its faces and mid-plane every 2 mm, one
// layer after another.
std::vector<Eigen::Vector3f> sheet_points(double hx, double hy, double thickness) {
  std::vector<Eigen::Vector3f> points;
  for (double z : {0.0, thickness / 2, thickness})
    for (double x = -hx; x <= hx + 1e-9; x += 0.002)
      for (double y = -hy; y <= hy + 1e-9; y += 0.002) points.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  return points;
}

// The lowest corner of the closed fingertips (the frame of T_bin_tool): what presses in a drag.
Vec3 lowest_fingertip_corner(const Pose& T_bin_tool, const bg::GripperGeometry& gripper) {
  Vec3 lowest(0, 0, 1e18);
  for (double sx : {-1.0, 1.0})
    for (double sy : {-1.0, 1.0}) {
      const Vec3 corner = T_bin_tool * Vec3(sx * gripper.finger_thickness, sy * gripper.finger_width / 2, 0);
      if (corner.z() < lowest.z()) lowest = corner;
    }
  return lowest;
}

}  // namespace

TEST(GraspSelection, ClutterInAFingersPathMakesTheOtherGraspWinAndTheRobotReachesIt) {
  const auto cell = default_cell();
  const bpl::SweptVolume volume(bg::GripperGeometry{}, cell.bin);
  const std::vector<bpl::DetectedObject> objects{{4, at(cell.bin, 0.0, 0.0, 0.01)}};
  // A neighbour right beside the block's +x face: inside the +x finger's path of the grasp
  // across x, outside both fingers of the grasp across y.
  std::vector<Eigen::Vector3f> scene;
  for (double y = -0.008; y <= 0.008; y += 0.002)
    for (double z = 0.012; z <= 0.03; z += 0.002) scene.push_back((cell.bin.T_world_bin * Vec3(0.022, y, z)).cast<float>());
  for (int threads : {1, 2}) {
    bpl::GraspSelectionParams params;
    params.num_threads = threads;
    params.turn_towards_down = false;  // the grasps as given
    const bpl::GraspSelector selector(cell.robot, cell.bin, cell.table, volume, params, clutter_discriminator(volume.feature_size()));
    const auto choice = selector.choose(objects, block_grasps(), block_points(), scene);
    ASSERT_TRUE(choice.found());
    const auto& best = choice.candidates.front();
    EXPECT_EQ(best.object_id, 4);
    EXPECT_EQ(best.grasp, 1) << "the grasp across y keeps its fingers clear of the neighbour";
    EXPECT_GE(best.probability, 0.5);
    EXPECT_EQ(best.feature.points_in_volume, 0);
    // The robot reaches it: FK of the tool link at q is the grasp; the fingers opened to 8 cm.
    const Pose reached = cell.robot.T_world_base * cell.robot.robot.forward("tool_link", best.q);
    EXPECT_LT((reached.translation() - best.T_world_tool.translation()).norm(), 1e-4);
    EXPECT_LT(Eigen::AngleAxisd(reached.linear().transpose() * best.T_world_tool.linear()).angle(), 1e-3);
    ASSERT_TRUE(cell.robot.gripper.has_value());
    for (int j : cell.robot.gripper->finger_joints) EXPECT_NEAR(best.q[j], 0.01, 1e-9);
    const auto find = [&](int grasp) {
      return *std::find_if(choice.candidates.begin(), choice.candidates.end(), [&](const auto& c) { return c.grasp == grasp; });
    };
    EXPECT_EQ(find(0).rejection, bpl::GraspRejection::PredictedFailure);
    EXPECT_GT(find(0).feature.points_in_volume, 50);
    EXPECT_EQ(find(2).rejection, bpl::GraspRejection::Approach) << "from the side: 90 degrees";
  }
}

TEST(GraspSelection, AnAmbiguousObjectIsTakenByAGraspThatHoldsItInEveryAlternativePose) {
  // The 3 x 6 cm block, or (the alternative) the block turned a quarter about its vertical: the
  // 5 cm grasp across x would land its open fingers on the turned block (6 cm along x); the
  // 8 cm grasp across y holds either. The baseline takes the first feasible grasp (across x)
  // of an unambiguous block, and the grasp across y of the ambiguous one.
  const auto cell = default_cell();
  const bpl::SweptVolume volume(bg::GripperGeometry{}, cell.bin);
  bpl::GraspSelectionParams params;
  params.turn_towards_down = false;  // the grasps as given
  const bpl::GraspSelector baseline(cell.robot, cell.bin, cell.table, volume, params);
  const Pose T = at(cell.bin, 0.0, 0.0, 0.01);
  const Pose turned = T * Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ());
  const auto plain = baseline.choose({{1, T}}, block_grasps(), block_points(), {});
  ASSERT_TRUE(plain.found());
  EXPECT_EQ(plain.candidates.front().grasp, 0);
  const auto ambiguous = baseline.choose({{1, T, {}, {turned}}}, block_grasps(), block_points(), {});
  ASSERT_TRUE(ambiguous.found());
  EXPECT_EQ(ambiguous.candidates.front().grasp, 1);
  EXPECT_TRUE(ambiguous.candidates.front().holds_for_alternatives);
  const auto across_x = *std::find_if(ambiguous.candidates.begin(), ambiguous.candidates.end(),
                                      [](const auto& c) { return c.grasp == 0; });
  EXPECT_FALSE(across_x.holds_for_alternatives);
  // An alternative the pads miss altogether (the block 10 cm away) leaves no grasp that holds
  // both: the choice is still made, and says so.
  const auto apart = baseline.choose({{1, T, {}, {at(cell.bin, 0.1, 0.0, 0.01)}}}, block_grasps(), block_points(), {});
  ASSERT_TRUE(apart.found());
  EXPECT_FALSE(apart.candidates.front().holds_for_alternatives);
  EXPECT_EQ(apart.candidates.front().grasp, 0);
}

TEST(GraspSelection, BaselineTakesTheHighestObjectAndReportsUnreachableOnes) {
  const auto cell = default_cell();
  const bpl::SweptVolume volume(bg::GripperGeometry{}, cell.bin);
  bpl::GraspSelectionParams params;
  params.turn_towards_down = false;  // the grasps as given
  const bpl::GraspSelector baseline(cell.robot, cell.bin, cell.table, volume, params);
  EXPECT_FALSE(baseline.has_discriminator());
  // Object 1 lies on object 0's height + 3 cm; object 2 is far outside the arm's reach.
  const std::vector<bpl::DetectedObject> objects{
      {0, at(cell.bin, -0.1, 0.0, 0.01)}, {1, at(cell.bin, 0.1, 0.0, 0.04)}, {2, Pose(Eigen::Translation3d(3.0, 0, 0.5))}};
  const auto choice = baseline.choose(objects, block_grasps(), block_points(), {});
  ASSERT_TRUE(choice.found());
  EXPECT_EQ(choice.candidates.front().object_id, 1) << "the highest object the arm reaches";
  EXPECT_EQ(choice.candidates.front().grasp, 0) << "its first feasible grasp";
  EXPECT_LT(choice.candidates.front().probability, 0) << "no discriminator";
  const auto find = [&](int object, int grasp) {
    return *std::find_if(choice.candidates.begin(), choice.candidates.end(),
                         [&](const auto& c) { return c.object_id == object && c.grasp == grasp; });
  };
  EXPECT_EQ(find(2, 0).rejection, bpl::GraspRejection::Unreachable);
  EXPECT_NE(find(2, 0).reason.find("no IK solution"), std::string::npos) << find(2, 0).reason;
  EXPECT_EQ(find(0, 0).rejection, bpl::GraspRejection::NotChecked) << "checked after the higher object's";
  EXPECT_EQ(choice.candidates.size(), 9u);
}

TEST(GraspSelection, WithoutAModelClearFingersFirstPassesOverAGraspWhoseFingersSweepANeighbour) {
  // Block 4 lies 3 cm higher than block 5, with a neighbour beside its +x face: in the +x
  // finger's path of the grasp across x (its first), not in the fingers' of the grasp across
  // y. The paper's baseline takes the first feasible grasp of the highest block; clear fingers
  // first takes its grasp across y, and with a neighbour beside its +y face too, block 5.
  const auto cell = default_cell();
  const bpl::SweptVolume volume(bg::GripperGeometry{}, cell.bin);
  const std::vector<bpl::DetectedObject> objects{{4, at(cell.bin, 0.0, 0.0, 0.04)}, {5, at(cell.bin, -0.1, 0.0, 0.01)}};
  std::vector<Eigen::Vector3f> beside_x, beside_x_and_y;
  for (double u = -0.008; u <= 0.008; u += 0.002)
    for (double z = 0.032; z <= 0.05; z += 0.002) {
      beside_x.push_back((cell.bin.T_world_bin * Vec3(0.022, u, z)).cast<float>());
      beside_x_and_y.push_back(beside_x.back());
      beside_x_and_y.push_back((cell.bin.T_world_bin * Vec3(u, 0.037, z)).cast<float>());
    }
  bpl::GraspSelectionParams params;
  params.turn_towards_down = false;  // the grasps as given
  const auto best = [&](bpl::ModelFreeRank rank, const std::vector<Eigen::Vector3f>& scene) {
    params.without_model = rank;
    const auto choice = bpl::GraspSelector(cell.robot, cell.bin, cell.table, volume, params).choose(objects, block_grasps(), block_points(), scene);
    EXPECT_TRUE(choice.found());
    return std::make_tuple(choice.candidates.front().object_id, choice.candidates.front().grasp, choice.candidates.front().feature.points_in_volume);
  };
  const auto [highest_object, highest_grasp, highest_swept] = best(bpl::ModelFreeRank::Highest, beside_x);
  EXPECT_EQ(highest_object, 4);
  EXPECT_EQ(highest_grasp, 0);
  EXPECT_GT(highest_swept, 50) << "the baseline's fingers sweep the neighbour";
  EXPECT_EQ(best(bpl::ModelFreeRank::ClearFingersFirst, beside_x), std::make_tuple(4, 1, 0));
  EXPECT_EQ(best(bpl::ModelFreeRank::ClearFingersFirst, beside_x_and_y), std::make_tuple(5, 0, 0));
}

TEST(Discriminator, TrainingSetFilesAppendAndRejectBadLines) {
  binpick::test::TempDir dir;
  const auto path = dir.path() / "trials.jsonl";
  auto a = synthetic(3, 1, 50);
  const auto b = synthetic(2, 2, 50);
  a[1].group = "pile 7";
  bpl::append_training_set(path, a);
  bpl::append_training_set(path, b);
  const auto all = bpl::load_training_set(path);
  ASSERT_EQ(all.size(), 5u);
  EXPECT_EQ(all[3].feature, b[0].feature);
  EXPECT_EQ(all[4].success, b[1].success);
  EXPECT_EQ(all[0].provenance, "synthetic 0");
  EXPECT_EQ(all[1].group, "pile 7");
  EXPECT_EQ(all[2].group, "");
  const auto message = [](const std::filesystem::path& p) {
    try {
      bpl::load_training_set(p);
    } catch (const binpick::InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // An interrupted append (a process killed mid-write): the unfinished line is dropped when
  // read, and cut off before the next append, which then reads back whole.
  std::ofstream(path, std::ios::app) << "{\"format_version\": 3, \"feature\": [0.5";
  EXPECT_EQ(bpl::load_training_set(path).size(), 5u);
  const auto c = synthetic(2, 3, 50);
  bpl::append_training_set(path, c);
  const auto appended = bpl::load_training_set(path);
  ASSERT_EQ(appended.size(), 7u);
  EXPECT_EQ(appended[6].feature, c[1].feature);
  // The same trials appended twice: the repeat names the line it repeats.
  const auto twice = dir.path() / "twice.jsonl";
  bpl::append_training_set(twice, a);
  bpl::append_training_set(twice, {a[1]});
  EXPECT_NE(message(twice).find("twice.jsonl:4"), std::string::npos) << message(twice);
  EXPECT_NE(message(twice).find("repeats the trial of line 2"), std::string::npos) << message(twice);
  // An unreadable line before the last is an error naming it.
  const auto broken = dir.path() / "broken.jsonl";
  std::ofstream(broken) << "{\"format_version\": 3, \"feature\": [0.5\n";
  bpl::append_training_set(broken, a);
  EXPECT_NE(message(broken).find("broken.jsonl:1"), std::string::npos) << message(broken);
  EXPECT_NE(message(broken).find("malformed"), std::string::npos) << message(broken);
  const auto short_line = dir.path() / "short.jsonl";
  bpl::append_training_set(short_line, a);
  bpl::append_training_set(short_line, {{std::vector<float>(10, 0.0f), true, "other grid", "", ""}});
  EXPECT_NE(message(short_line).find("short.jsonl:4"), std::string::npos) << message(short_line);
  EXPECT_NE(message(dir.path() / "none.jsonl").find("not found"), std::string::npos);
}

TEST(GraspSelection, ASideGraspTurnsAboutItsClosingLineToStraightDown) {
  // From the side (approach -x), closing along y, at the block's centre: turned about the
  // closing line, the same contacts are taken from straight above, clear of the block.
  const auto cell = default_cell();
  const bpl::SweptVolume volume(bg::GripperGeometry{}, cell.bin);
  const bpl::GraspSelector selector(cell.robot, cell.bin, cell.table, volume);
  const std::vector<bpl::Grasp> side{{bpl::tool_pose(Vec3::Zero(), Vec3(-1, 0, 0), Vec3(0, 1, 0), "test"), 0.08}};
  const auto objects = std::vector<bpl::DetectedObject>{{0, at(cell.bin, 0.0, 0.0, 0.01)}};
  const auto all = selector.candidates(objects, side, block_points(), {});
  ASSERT_EQ(all.size(), 3u) << "turns of 0, +30 and -30 degrees";
  EXPECT_NEAR(all[0].feature.approach_angle, 0.0, 1e-9);
  EXPECT_NEAR(all[1].feature.approach_angle * 180 / M_PI, 30.0, 1e-6);
  EXPECT_NEAR(all[2].feature.approach_angle * 180 / M_PI, 30.0, 1e-6);
  EXPECT_TRUE(all[0].T_world_tool.translation().isApprox(objects[0].T_world_object.translation(), 1e-9)) << "turned about its own line";
  EXPECT_TRUE(all[0].T_world_tool.linear().col(0).isApprox(Vec3(0, 1, 0), 1e-9)) << "the closing direction is kept";
  const auto choice = selector.choose(objects, side, block_points(), {});
  ASSERT_TRUE(choice.found());
  EXPECT_EQ(choice.candidates.front().turn_deg, 0.0);
}

TEST(SweptVolume, HalfATurnAboutTheApproachSwapsTheFingers) {
  bg::Bin bin;
  const bpl::SweptVolume volume(bg::GripperGeometry{}, bin);
  Pose T_world_tool(Eigen::Translation3d(0.02, -0.01, 0.05));
  T_world_tool.linear() = (Eigen::AngleAxisd(0.3, Vec3::UnitZ()) * Eigen::AngleAxisd(M_PI - 0.2, Vec3::UnitX())).toRotationMatrix();
  // Points scattered through both fingers' boxes (opened to 7 cm) and around them.
  std::vector<Eigen::Vector3f> points;
  std::uint64_t s = 5;
  const auto uniform = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  for (int i = 0; i < 3000; ++i)
    points.push_back((T_world_tool * Vec3(0.1 * (uniform() - 0.5), 0.03 * (uniform() - 0.5), -0.08 * uniform())).cast<float>());
  const binpick::perception::NearestNeighbors scene(points);
  const auto target = volume.target_points(scene, binpick::perception::NearestNeighbors({Eigen::Vector3f::Constant(1.0f)}));
  const auto f = volume.feature(scene, target, T_world_tool, 0.07, {0.8, 0.06, {}});
  const auto turned = volume.feature(scene, target, T_world_tool * Eigen::AngleAxisd(M_PI, Vec3::UnitZ()), 0.07, {0.8, 0.06, {}});
  ASSERT_GT(f.points_in_volume, 500);
  EXPECT_EQ(turned.points_in_volume, f.points_in_volume);
  const auto predicted = volume.half_turned(f);
  ASSERT_EQ(predicted.values.size(), turned.values.size());
  for (std::size_t i = 0; i < turned.values.size(); ++i) EXPECT_FLOAT_EQ(predicted.values[i], turned.values[i]) << "value " << i;
  EXPECT_NE(f.values, turned.values) << "the points are not symmetric: the turn must move them between cells";
  EXPECT_THROW(volume.half_turned(bpl::GraspFeature{}), binpick::InputError);
}

TEST(GraspSelection, TheSameGraspHalfATurnAboutItsApproachKeepsTheWristCameraOffTheWall) {
  const auto cell = default_cell();
  const bpl::SweptVolume volume(bg::GripperGeometry{}, cell.bin);
  bpl::GraspSelectionParams params;
  params.turn_towards_down = false;
  const bpl::GraspSelector baseline(cell.robot, cell.bin, cell.table, volume, params);
  // The block 5 cm from a short wall, grasped across y: the camera (8 cm to one side of the
  // wrist, across the closing direction) reaches over that wall on one side only.
  const std::vector<bpl::Grasp> across_y{block_grasps()[1]};
  int turned = 0;
  for (double x : {-0.15, 0.15}) {
    const auto choice = baseline.choose({{0, at(cell.bin, x, 0.0, 0.01)}}, across_y, block_points(), {});
    ASSERT_TRUE(choice.found()) << "block at x " << x;
    const auto& best = choice.candidates.front();
    const Pose reached = cell.robot.T_world_base * cell.robot.robot.forward("tool_link", best.q);
    EXPECT_LT((reached.translation() - best.T_world_tool.translation()).norm(), 1e-4);
    EXPECT_LT(Eigen::AngleAxisd(reached.linear().transpose() * best.T_world_tool.linear()).angle(), 1e-3);
    const Pose as_given = at(cell.bin, x, 0.0, 0.01) * across_y[0].T_object_tool;
    const double angle = Eigen::AngleAxisd(as_given.linear().transpose() * best.T_world_tool.linear()).angle();
    EXPECT_NEAR(angle, best.half_turned ? M_PI : 0.0, 1e-6);
    turned += best.half_turned;
  }
  EXPECT_EQ(turned, 1) << "the grasp as given fits at one wall, its half turn at the other";
}

TEST(Discriminator, LeaveOnePartOutScoresEachPartWithAModelThatNeverSawIt) {
  // Three parts whose trials follow one rule (held when the fingers' cells are nearly empty):
  // a model of the other two parts predicts the third.
  const int size = 2 * 3 * 2 * 4 + kGraspValues;
  auto trials = synthetic(360, 7, size);
  const std::vector<std::string> parts{"washer", "cup", "l_bracket"};
  for (std::size_t i = 0; i < trials.size(); ++i) trials[i].part = parts[i % 3];
  bpl::DiscriminatorParams params;
  params.kind = bpl::ClassifierKind::LinearSvm;
  const auto holdouts = binpick::eval::leave_one_part_out(trials, params, {});
  ASSERT_EQ(holdouts.size(), 3u);
  EXPECT_EQ(holdouts[0].part, "cup") << "in name order";
  for (const auto& h : holdouts) {
    ASSERT_TRUE(h.trained);
    // The reference: the model trained on the other parts by hand, its predictions counted.
    std::vector<bpl::TrainingSample> others, own;
    for (const auto& t : trials) (t.part == h.part ? own : others).push_back(t);
    const auto model = bpl::SweptVolumeDiscriminator::train(others, params, {});
    int held = 0, accepted = 0, accepted_held = 0;
    for (const auto& t : own) {
      const bool accept = model.probability(t.feature) >= 0.5;
      held += t.success, accepted += accept, accepted_held += accept && t.success;
    }
    EXPECT_EQ(h.score.trials, 120);
    EXPECT_DOUBLE_EQ(h.score.success_rate, held / 120.0);
    EXPECT_DOUBLE_EQ(h.score.accepted_fraction, accepted / 120.0);
    EXPECT_DOUBLE_EQ(h.score.accepted_success_rate, static_cast<double>(accepted_held) / accepted);
    EXPECT_GT(h.score.accepted_success_rate, h.score.success_rate + 0.2) << h.part << ": the rule carries over";
    EXPECT_GT(h.score.roc_auc, 0.9) << h.part;
  }
  // The part survives the training set file.
  binpick::test::TempDir dir;
  bpl::append_training_set(dir.path() / "trials.jsonl", {trials[0], trials[1]});
  const auto loaded = bpl::load_training_set(dir.path() / "trials.jsonl");
  ASSERT_EQ(loaded.size(), 2u);
  EXPECT_EQ(loaded[0].part, trials[0].part);
  EXPECT_EQ(loaded[1].part, trials[1].part);
  // A trial without a part, or one part only: errors.
  auto unknown = trials;
  unknown[5].part.clear();
  EXPECT_THROW(binpick::eval::leave_one_part_out(unknown, params, {}), binpick::InputError);
  for (auto& t : unknown) t.part = "cup";
  EXPECT_THROW(binpick::eval::leave_one_part_out(unknown, params, {}), binpick::InputError);
}

TEST(Discriminator, TheShippedPartAgnosticModelTakesThisFeatureLayout) {
  // data/models/part_agnostic.json (scripts/train-models.sh): trials of every zoo part.
  const auto model = bpl::SweptVolumeDiscriminator::load(binpick::test::kDataDir / "models" / "part_agnostic.json");
  const bpl::SweptVolume volume(bg::GripperGeometry{}, bg::Bin{});
  ASSERT_EQ(model.feature_size(), volume.feature_size());
  EXPECT_GE(model.training_samples(), 500);
  // What it learned: fingers closing on clutter fail more often than fingers in free space
  // (the same straight-down grasp, the same part and contacts otherwise).
  std::vector<float> free_space(static_cast<std::size_t>(volume.feature_size()), 0.0f), cluttered = free_space;
  for (int i = 0; i < volume.cell_count(); ++i) cluttered[static_cast<std::size_t>(i)] = 1.0f;
  for (auto* f : {&free_space, &cluttered}) {
    const std::size_t tail = static_cast<std::size_t>(volume.cell_count());
    (*f)[tail + 1] = 1.0f;   // away from the walls
    (*f)[tail + 2] = 0.9f;   // contact quality
    (*f)[tail + 3] = 0.5f;   // a 5 cm opening
    (*f)[tail + 4] = 0.35f;  // a 7 cm part
  }
  EXPECT_GT(model.probability(free_space), model.probability(cluttered) + 0.1);
}

TEST(Discriminator, CrossValidationByPileDoesNotLearnThePiles) {
  // 40 piles of 10 trials; a pile's trials share its label and (up to noise) its feature, and
  // nothing else tells success from failure. Stratified folds put every pile into the
  // training part and the forest looks the label up; folds of whole piles leave it guessing.
  std::vector<bpl::TrainingSample> trials;
  std::uint64_t s = 3;
  const auto uniform = [&] {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * 0x1.0p-53;
  };
  for (int pile = 0; pile < 40; ++pile) {
    const bool held = uniform() < 0.5;
    std::vector<float> signature(2 * 3 * 2 * 4 + kGraspValues);
    for (auto& v : signature) v = static_cast<float>(uniform());
    for (int t = 0; t < 10; ++t) {
      bpl::TrainingSample sample;
      sample.feature = signature;
      for (auto& v : sample.feature) v = std::clamp(v + 0.02f * static_cast<float>(uniform() - 0.5), 0.0f, 1.0f);
      sample.success = held;
      sample.group = "pile " + std::to_string(pile);
      trials.push_back(sample);
    }
  }
  bpl::DiscriminatorParams params;
  const auto by_pile = binpick::eval::cross_validate(trials, params, {}, 5, 1);
  EXPECT_TRUE(by_pile.grouped);
  EXPECT_LT(by_pile.accuracy, 0.75);
  for (auto& t : trials) t.group.clear();
  const auto stratified = binpick::eval::cross_validate(trials, params, {}, 5, 1);
  EXPECT_FALSE(stratified.grouped);
  EXPECT_GT(stratified.accuracy, 0.9);
}

TEST(Grasp, WallGraspsCloseAlongTheWallsTheObjectLiesAgainst) {
  // A 6 x 3 x 2 cm block, turned 30 degrees about z: against the +x wall, in the middle, in
  // the +x/+y corner.
  const bg::TriangleMesh mesh = bg::box_mesh(Vec3(0.03, 0.015, 0.01));
  const bg::GripperGeometry gripper;
  const auto cell = default_cell();
  const binpick::Mat3 R = Eigen::AngleAxisd(30 * M_PI / 180, Vec3::UnitZ()).toRotationMatrix();
  const double reach_x = 0.03 * std::cos(M_PI / 6) + 0.015 * std::sin(M_PI / 6);  // the block's extent from its centre along x
  const double reach_y = 0.03 * std::sin(M_PI / 6) + 0.015 * std::cos(M_PI / 6);
  const auto posed = [&](double x, double y) {
    Pose T = at(cell.bin, x, y, 0.01);
    T.linear() = R;
    return T;
  };
  const double wall_x = cell.bin.inner_size.x() / 2, wall_y = cell.bin.inner_size.y() / 2;
  const double max_across = std::sin(bpl::AntipodalParams{}.max_wall_angle_deg * M_PI / 180) + 1e-9;
  // Against the +x wall: every closing line within the angle of parallel to it (across x).
  const Pose T_wall = posed(wall_x - reach_x - 0.002, 0.0);
  const auto along = bpl::wall_grasps(mesh, gripper, cell.bin, T_wall);
  ASSERT_FALSE(along.empty());
  EXPECT_LE(static_cast<int>(along.size()), bpl::WallGraspParams{}.grasps_per_wall);
  for (const auto& g : along) EXPECT_LE(std::abs((T_wall * g.T_object_tool).linear().col(0).x()), max_across);
  // In the middle, further than a palm half-width from every wall: none.
  EXPECT_TRUE(bpl::wall_grasps(mesh, gripper, cell.bin, posed(0.0, 0.0)).empty());
  // In the corner: along either wall, and some along each.
  const Pose T_corner = posed(wall_x - reach_x - 0.002, wall_y - reach_y - 0.002);
  int along_x_wall = 0, along_y_wall = 0;
  for (const auto& g : bpl::wall_grasps(mesh, gripper, cell.bin, T_corner)) {
    const Vec3 x = (T_corner * g.T_object_tool).linear().col(0);
    ASSERT_TRUE(std::abs(x.x()) <= max_across || std::abs(x.y()) <= max_across);
    along_x_wall += std::abs(x.x()) <= max_across;
    along_y_wall += std::abs(x.y()) <= max_across;
  }
  EXPECT_GT(along_x_wall, 0);
  EXPECT_GT(along_y_wall, 0);
  bpl::WallGraspParams bad;
  bad.grasps_per_wall = 0;
  EXPECT_THROW(bpl::wall_grasps(mesh, gripper, cell.bin, T_wall, bad), binpick::InputError);
}

TEST(GraspSelection, AFlatPartOnTheBottomIsTakenByTheLowestMillimetresOfThePads) {
  // A 4 x 8 cm sheet lying on the bottom, a top-down grasp across its 4 cm closing 12 mm behind
  // the fingertips at `contact` over the bottom: backed off until the tips are bottom_clearance
  // above it, when the closing line stays behind the tips and the sheet reaches
  // min_pad_overlap behind them; else it is left in the bottom (and collides there).
  const auto cell = default_cell();
  const bg::GripperGeometry gripper;
  const bpl::SweptVolume volume(gripper, cell.bin);
  const bpl::GraspSelectionParams params;
  const bpl::GraspSelector selector(cell.robot, cell.bin, cell.table, volume, params);
  const double depth = 0.012;
  struct Case {
    double thickness, contact;
    bool backed_off;
  };
  // 4 mm, contact at 2 mm: 1 mm behind the tips, the sheet 3 mm behind them (the earlier rule,
  // contacts 2 mm behind the tips, refused it). 1.8 mm, contact at 1.5 mm: the sheet reaches
  // only 0.8 mm behind the tips. 1.5 mm, contact at 0.75 mm: the contact would lie beyond them.
  for (const Case& c : {Case{0.004, 0.002, true}, Case{0.0018, 0.0015, false}, Case{0.0015, 0.00075, false}}) {
    const std::vector<bpl::Grasp> grasps{{bpl::tool_pose(Vec3(0, 0, c.contact - depth), Vec3(0, 0, -1), Vec3(1, 0, 0), "test"), 0.06, depth}};
    const auto all = selector.candidates({{0, at(cell.bin, 0.0, 0.0, 0.0)}}, grasps, sheet_points(0.02, 0.04, c.thickness), {});
    ASSERT_FALSE(all.empty());
    const auto& straight = all.front();
    ASSERT_EQ(straight.turn_deg, 0.0);
    const double tips = (cell.bin.T_world_bin.inverse() * straight.T_world_tool).translation().z();
    if (c.backed_off) {
      EXPECT_NEAR(straight.backoff, depth - c.contact + params.bottom_clearance, 1e-9) << c.thickness;
      EXPECT_NEAR(tips, params.bottom_clearance, 1e-9) << c.thickness;
    } else {
      EXPECT_EQ(straight.backoff, 0.0) << c.thickness;
      EXPECT_NEAR(tips, c.contact - depth, 1e-9) << c.thickness;
    }
  }
}

TEST(GraspSelection, APartAgainstAWallIsDraggedAwayFromIt) {
  // The 3 x 6 x 2 cm block 2 mm from the +x wall, its long side along it.
  const auto cell = default_cell();
  const bg::GripperGeometry gripper;
  const bpl::SweptVolume volume(gripper, cell.bin);
  const bpl::GraspSelector selector(cell.robot, cell.bin, cell.table, volume);
  const double gap = 0.002, x = cell.bin.inner_size.x() / 2 - 0.015 - gap;
  const bpl::DragParams params;
  const auto plan = selector.plan_drag({{3, at(cell.bin, 0.0, 0.0, 0.01)}, {7, at(cell.bin, x, 0.0, 0.01)}}, block_points(), {}, params);
  ASSERT_TRUE(plan.found()) << plan.reason;
  EXPECT_EQ(plan.object_id, 7) << "the block in the middle is not against a wall";
  const Vec3 inward = cell.bin.T_world_bin.linear() * -Vec3::UnitX();
  EXPECT_LT((plan.direction - inward).norm(), 1e-9);
  const double near = gripper.max_opening / 2 + gripper.finger_thickness;
  EXPECT_NEAR(plan.distance, near + params.clearance - gap, 1e-6) << "until a palm half-width and the clearance from the wall";
  ASSERT_EQ(plan.T_world_tool_path.size(), 2u);
  const Pose T_bin_start = cell.bin.T_world_bin.inverse() * plan.T_world_tool_path[0];
  const Vec3 press = lowest_fingertip_corner(T_bin_start, gripper);
  EXPECT_NEAR(press.z(), 0.02 - params.press_depth, 1e-6) << "the pads pressed into the top";
  EXPECT_LE(std::abs(press.x() - x), 0.015 + 1e-6) << "on the block";
  EXPECT_LE(std::abs(press.y()), 0.03 + 1e-6);
  EXPECT_LT(T_bin_start.linear().col(2).z(), -std::cos(bpl::GraspSelectionParams{}.max_approach_deg * M_PI / 180) + 1e-9)
      << "the tool points down, within the approach limit";
  EXPECT_LT((plan.T_world_tool_path[1].translation() - plan.T_world_tool_path[0].translation() - plan.distance * plan.direction).norm(), 1e-9);
  for (std::size_t i = 0; i < 2; ++i) {
    const Pose reached = cell.robot.T_world_base * cell.robot.robot.forward("tool_link", plan.q_path[i]);
    EXPECT_LT((reached.translation() - plan.T_world_tool_path[i].translation()).norm(), 1e-4) << i;
  }
  // Nothing against a wall; and the block's top covered by something it does not explain.
  const auto none = selector.plan_drag({{3, at(cell.bin, 0.0, 0.0, 0.01)}}, block_points(), {});
  EXPECT_FALSE(none.found());
  EXPECT_EQ(none.reason, "no object lies against a wall");
  std::vector<Eigen::Vector3f> over;
  for (double y = -0.03; y <= 0.03; y += 0.002)
    for (double dx = -0.015; dx <= 0.015; dx += 0.002) over.push_back((cell.bin.T_world_bin * Vec3(x + dx, y, 0.04)).cast<float>());
  const auto covered = selector.plan_drag({{7, at(cell.bin, x, 0.0, 0.01)}}, block_points(), over);
  EXPECT_FALSE(covered.found());
  EXPECT_NE(covered.reason.find("covered"), std::string::npos) << covered.reason;
}

TEST(GraspSelection, AThinSheetAgainstAWallIsPressedOnlyDownToTheBottomClearance) {
  // A 3 x 6 cm sheet 2.5 mm thick (a washer's thickness) 2 mm from the -y wall, next to the
  // robot: the pads cannot press 6 mm into it. The closed fingertips' lowest corner presses its
  // top down to the bottom clearance, over the sheet.
  const auto cell = default_cell();
  const bg::GripperGeometry gripper;
  const bpl::SweptVolume volume(gripper, cell.bin);
  const bpl::GraspSelectionParams selection;
  const bpl::GraspSelector selector(cell.robot, cell.bin, cell.table, volume, selection);
  const double thickness = 0.0025, y = -cell.bin.inner_size.y() / 2 + 0.015 + 0.002;
  const auto plan = selector.plan_drag({{2, at(cell.bin, 0.05, y, 0.0)}}, sheet_points(0.03, 0.015, thickness), {});
  ASSERT_TRUE(plan.found()) << plan.reason;
  const Vec3 press = lowest_fingertip_corner(cell.bin.T_world_bin.inverse() * plan.T_world_tool_path[0], gripper);
  EXPECT_NEAR(press.z(), selection.bottom_clearance, 1e-9) << "2.5 mm less the clearance into the sheet, not 6 mm";
  EXPECT_LE(std::abs(press.x() - 0.05), 0.03 + 1e-6) << "over the sheet";
  EXPECT_LE(std::abs(press.y() - y), 0.015 + 1e-6);
  const Vec3 inward = cell.bin.T_world_bin.linear() * Vec3::UnitY();
  EXPECT_LT((plan.direction - inward).norm(), 1e-9);
}
