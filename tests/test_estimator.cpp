// CvfhCrhIcpEstimator: known poses of rendered objects recovered, thread-count independence.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "../src/internal/pcl_cloud.hpp"
#include "binpick/error.hpp"
#include "binpick/eval/pcl_reference_estimator.hpp"
#include "binpick/eval/pose_metrics.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/geometry/polyhedron.hpp"
#include "binpick/geometry/symmetry.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/perception/cvfh_crh_icp_estimator.hpp"
#include "binpick/perception/nearest_neighbors.hpp"
#include "binpick/perception/point_to_point_icp.hpp"
#include "binpick/perception/roll_alignment.hpp"
#include "binpick/pipeline/cell.hpp"
#include "binpick/render/depth_camera.hpp"
#include "../src/perception/neighbor_search.hpp"
#include "real_scan.hpp"
#include "test_paths.hpp"

#include <pcl/features/normal_3d.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/registration/icp.h>

namespace bp = binpick::perception;
namespace bg = binpick::geometry;
using binpick::Pose;
using binpick::Vec3;

namespace {

const binpick::pipeline::Cell& cell() {
  static const auto c = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  return c;
}

bp::ViewDatabase database(const std::string& part) {
  bp::ViewDatabaseParams params;
  params.intrinsics = cell().sensor.camera.intrinsics;
  return bp::ViewDatabase::from_mesh(bg::make_part(part).mesh, params);
}

// Objects rendered by the cell's sensor, all in one segment cut by the ground-truth ids (the
// estimator is tested here, not the segmentation), downsampled like the segmenter does.
// `capture_camera`, when given, receives the whole capture in the camera frame.
std::vector<bp::Segment> one_segment_of(const bg::TriangleMesh& mesh, const std::vector<Pose>& T_world_objects, bool noise,
                                        std::vector<Eigen::Vector3f>* capture_camera = nullptr, std::uint64_t seed = 11) {
  binpick::render::RayCaster scene;
  scene.add(cell().bin.mesh(), Pose::Identity(), binpick::kBackground);
  for (std::size_t k = 0; k < T_world_objects.size(); ++k) scene.add(mesh, T_world_objects[k], static_cast<int>(k));
  scene.commit();
  auto params = cell().sensor.camera;
  params.noise.enabled = noise;
  const auto frame = binpick::render::DepthCamera(params).render(scene, cell().sensor.T_world_camera, seed);
  std::vector<Eigen::Vector3f> points;
  for (std::size_t i = 0; i < frame.points.size(); ++i)
    if (frame.ids[i] >= 0) points.push_back(cell().sensor.T_world_camera.cast<float>() * frame.points[i]);
  if (capture_camera) *capture_camera = frame.points;
  bp::Segment segment;
  segment.points = bp::voxel_downsample(points, bp::SegmentationParams{}.voxel_size);
  return {segment};
}

std::vector<bp::Segment> single_object_segments(const bg::TriangleMesh& mesh, const Pose& T_world_object, bool noise,
                                                std::vector<Eigen::Vector3f>* capture_camera = nullptr) {
  return one_segment_of(mesh, {T_world_object}, noise, capture_camera);
}

Pose resting_pose(const bg::TriangleMesh& mesh, const Eigen::AngleAxisd& rotation, const Vec3& xy) {
  Pose T = Pose::Identity();
  T.rotate(rotation);
  const double lift = -mesh.transformed(T).bounds().min().z() + 0.003;
  T.pretranslate(Vec3(xy.x(), xy.y(), lift));
  return cell().bin.T_world_bin * T;
}

double rotation_error_deg(const Pose& a, const Pose& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() * 180.0 / M_PI;
}

}  // namespace

class KnownPoseTest : public ::testing::TestWithParam<int> {};

TEST_P(KnownPoseTest, LBracketPoseRecoveredWithin2mmAnd2Degrees) {
  static const bp::CvfhCrhIcpEstimator estimator(database("l_bracket"));
  const auto mesh = bg::make_part("l_bracket").mesh;
  // Several orientations, so that different database views match.
  const std::vector<Eigen::AngleAxisd> rotations{
      Eigen::AngleAxisd(0.0, Vec3::UnitZ()), Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()),
      Eigen::AngleAxisd(1.0, Vec3(1, 1, 0).normalized()), Eigen::AngleAxisd(2.5, Vec3(0.2, -1, 0.4).normalized()),
      Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitY())};
  const auto rotation = rotations[static_cast<std::size_t>(GetParam())];
  const Pose truth = resting_pose(mesh, rotation, Vec3(0.03, -0.02, 0));
  const auto segments = single_object_segments(mesh, truth, false);
  ASSERT_EQ(segments.size(), 1u);
  const auto result = estimator.estimate(segments, cell().sensor.T_world_camera);
  ASSERT_EQ(result.detections.size(), 1u);
  const auto& d = result.detections[0];
  EXPECT_LT((d.T_world_object.translation() - truth.translation()).norm(), 0.002);
  EXPECT_LT(rotation_error_deg(d.T_world_object, truth), 2.0);
  EXPECT_GT(d.inlier_ratio, 0.9);
}

INSTANTIATE_TEST_SUITE_P(FiveOrientations, KnownPoseTest, ::testing::Range(0, 5));

TEST(Estimator, FlippedCandidatesFindPosesTheBestMatchGetsTurnedOver) {
  // A drawn L-bracket (not the nominal one) in random resting orientations, with noise, the
  // floor and the whole capture: with the principal-axis flips of the best candidates at
  // least as many poses are right (ADD under the part's symmetries < 0.1 diameter), and most.
  const auto part = bg::make_part("l_bracket", 1);
  bp::ViewDatabaseParams vp;
  vp.intrinsics = cell().sensor.camera.intrinsics;
  const auto db = bp::ViewDatabase::from_mesh(part.mesh, vp);
  bp::EstimatorParams with, without;
  without.flip_candidates = false;
  const bp::CvfhCrhIcpEstimator flipping(db, with), plain(db, without);
  std::vector<Pose> symmetries{Pose::Identity()};
  for (const auto& S : bg::detect_symmetries(part.mesh).transformations()) symmetries.push_back(S);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  int right_with = 0, right_without = 0;
  const int trials = 8;
  for (int t = 0; t < trials; ++t) {
    const Vec3 axis(angle(rng), angle(rng), angle(rng));
    const Pose truth = resting_pose(part.mesh, Eigen::AngleAxisd(angle(rng), axis.normalized()), Vec3(0.02, 0.01, 0));
    bp::Scene scene;
    const auto segments = single_object_segments(part.mesh, truth, true, &scene.points_camera);
    scene.floor_world = Eigen::Vector4d(0, 0, 1, -cell().bin.T_world_bin.translation().z());
    const auto right = [&](const bp::EstimationResult& r) {
      return r.detections.size() == 1 &&
             binpick::eval::add_symmetric_error(db.model_points(), r.detections[0].T_world_object, truth, symmetries).error <
                 0.1 * db.object_diameter();
    };
    right_with += right(flipping.estimate(segments, cell().sensor.T_world_camera, scene));
    right_without += right(plain.estimate(segments, cell().sensor.T_world_camera, scene));
  }
  EXPECT_GE(right_with, right_without);
  EXPECT_GE(right_with, trials - 1);
  std::cout << "right poses: " << right_with << " with flips, " << right_without << " without, of " << trials << "\n";
}

// With the true floor the pose is found; with a floor 1 cm higher, the true pose reaches
// through it, and whatever is reported does not.
TEST(Estimator, PosesThroughTheFloorAreRejected) {
  static const bp::CvfhCrhIcpEstimator estimator(database("l_bracket"));
  const auto mesh = bg::make_part("l_bracket").mesh;
  const Pose truth = resting_pose(mesh, Eigen::AngleAxisd(0.0, Vec3::UnitZ()), Vec3(0.03, -0.02, 0));
  const auto segments = single_object_segments(mesh, truth, false);
  const double bottom = cell().bin.T_world_bin.translation().z();
  const auto on_floor = estimator.estimate(segments, cell().sensor.T_world_camera, bp::Scene{Eigen::Vector4d(0, 0, 1, -bottom), {}});
  ASSERT_EQ(on_floor.detections.size(), 1u);
  EXPECT_LT((on_floor.detections[0].T_world_object.translation() - truth.translation()).norm(), 0.002);
  const double raised = mesh.transformed(truth).bounds().min().z() + 0.01;
  const auto& params = estimator.params();
  for (const auto& d : estimator.estimate(segments, cell().sensor.T_world_camera, bp::Scene{Eigen::Vector4d(0, 0, 1, -raised), {}}).detections) {
    EXPECT_GT((d.T_world_object.translation() - truth.translation()).norm(), 0.01);
    int below = 0;
    const auto& model = estimator.database().model_points();
    for (const auto& p : model) below += (d.T_world_object * p.cast<double>()).z() < raised - params.floor_tolerance;
    EXPECT_LE(below, params.max_below_floor * static_cast<double>(model.size()) + 0.01 * static_cast<double>(model.size()));
  }
}

// With the true capture the pose is found and violates no free space; with a capture that saw
// 5 cm farther through the object's pixels, every pose explaining the segment would stand
// where the camera saw through, and nothing is reported.
TEST(Estimator, PosesInObservedFreeSpaceAreRejected) {
  static const bp::CvfhCrhIcpEstimator estimator(database("l_bracket"));
  const auto mesh = bg::make_part("l_bracket").mesh;
  const Pose truth = resting_pose(mesh, Eigen::AngleAxisd(0.0, Vec3::UnitZ()), Vec3(0.03, -0.02, 0));
  bp::Scene scene;
  const auto segments = single_object_segments(mesh, truth, false, &scene.points_camera);
  scene.points_camera.emplace_back(1.0f, 1.0f, 1e-9f);  // a point at the lens must not stretch the depth grid
  const auto seen = estimator.estimate(segments, cell().sensor.T_world_camera, scene);
  ASSERT_EQ(seen.detections.size(), 1u);
  EXPECT_LT((seen.detections[0].T_world_object.translation() - truth.translation()).norm(), 0.002);
  EXPECT_LT(seen.detections[0].free_space_violation, 0.05);

  const Eigen::Isometry3f T_camera_world = cell().sensor.T_world_camera.inverse().cast<float>();
  bp::Scene through;
  for (const auto& p : segments[0].points) {
    const Eigen::Vector3f c = T_camera_world * p;
    through.points_camera.push_back(c * (c.norm() + 0.05f) / c.norm());
  }
  EXPECT_TRUE(estimator.estimate(segments, cell().sensor.T_world_camera, through).detections.empty());
}

TEST(Estimator, SameResultForOneAndTwoThreads) {
  const auto mesh = bg::make_part("l_bracket").mesh;
  auto segments = single_object_segments(mesh, resting_pose(mesh, Eigen::AngleAxisd(0.7, Vec3::UnitX()), Vec3(0, 0, 0)), true);
  const auto more = single_object_segments(mesh, resting_pose(mesh, Eigen::AngleAxisd(2.0, Vec3::UnitY()), Vec3(-0.1, 0.05, 0)), true);
  segments.insert(segments.end(), more.begin(), more.end());
  segments.back().id = 1;
  bp::EstimatorParams p;
  p.num_threads = 1;
  const auto one = bp::CvfhCrhIcpEstimator(database("l_bracket"), p).estimate(segments, cell().sensor.T_world_camera);
  p.num_threads = 2;
  const auto two = bp::CvfhCrhIcpEstimator(database("l_bracket"), p).estimate(segments, cell().sensor.T_world_camera);
  ASSERT_EQ(one.detections.size(), two.detections.size());
  EXPECT_EQ(one.hypotheses, two.hypotheses);
  for (std::size_t i = 0; i < one.detections.size(); ++i) {
    EXPECT_EQ(one.detections[i].segment_id, two.detections[i].segment_id);
    EXPECT_TRUE(one.detections[i].T_world_object.isApprox(two.detections[i].T_world_object, 1e-12));
    EXPECT_EQ(one.detections[i].score, two.detections[i].score);
  }
}

TEST(Estimator, ASegmentOfTouchingObjectsIsSplitByThePoseOfOne) {
  // Two drawn U-channels side by side, 1 mm apart, in one segment as when no segmenter cuts
  // them apart. No pose explains 0.7 of the segment, so without splitting nothing is found;
  // split into the best pose's inliers and the rest, both channels are found (ADD under the
  // part's symmetries < 10 % of its diameter; alone, each is found within about 3 %).
  const auto part = bg::make_part("u_channel", 3);
  bp::ViewDatabaseParams vp;
  vp.intrinsics = cell().sensor.camera.intrinsics;
  const auto db = bp::ViewDatabase::from_mesh(part.mesh, vp);
  bp::EstimatorParams never;
  never.split_rounds = 0;
  const bp::CvfhCrhIcpEstimator splitting(db), whole(db, never);
  std::vector<Pose> symmetries{Pose::Identity()};
  for (const auto& S : bg::detect_symmetries(part.mesh).transformations()) symmetries.push_back(S);
  const auto box = [&](const Pose& T) { return part.mesh.transformed(T).bounds(); };
  const Pose a = resting_pose(part.mesh, Eigen::AngleAxisd(0.3, Vec3::UnitZ()), Vec3(-0.03, -0.01, 0));
  Pose b = resting_pose(part.mesh, Eigen::AngleAxisd(0.3, Vec3::UnitZ()), Vec3::Zero());
  b.pretranslate(Vec3(box(a).max().x() - box(b).min().x() + 0.001, box(a).center().y() - box(b).center().y(), 0));
  bp::Scene scene;
  const auto segments = one_segment_of(part.mesh, {a, b}, true, &scene.points_camera);
  scene.floor_world = Eigen::Vector4d(0, 0, 1, -cell().bin.T_world_bin.translation().z());
  EXPECT_TRUE(whole.estimate(segments, cell().sensor.T_world_camera, scene).detections.empty());
  const auto found = splitting.estimate(segments, cell().sensor.T_world_camera, scene).detections;
  ASSERT_EQ(found.size(), 2u);
  for (const Pose& truth : {a, b}) {
    double best = 1e9;
    for (const auto& d : found) best = std::min(best, binpick::eval::add_symmetric_error(db.model_points(), d.T_world_object, truth, symmetries).error);
    EXPECT_LT(best, 0.1 * db.object_diameter());
  }
}

TEST(Estimator, PointPairHypothesesFindTouchingObjectsOfOneSegment) {
  // Four drawn L-brackets in a row, each touching the next, in one segment with the sensor's
  // noise: the point-pair hypotheses of the whole segment, verified and split as CVFH's are,
  // find every one (ADD under the part's symmetries < 10 % of its diameter), each once.
  const auto part = bg::make_part("l_bracket", 2);
  bp::ViewDatabaseParams vp;
  vp.intrinsics = cell().sensor.camera.intrinsics;
  const auto db = bp::ViewDatabase::from_mesh(part.mesh, bp::scaled_to_object(vp, part.mesh));
  bp::EstimatorParams params;
  params.hypotheses = bp::HypothesisSource::CvfhAndPpf;
  params.split_rounds = 3;
  const bp::CvfhCrhIcpEstimator estimator(db, params);
  std::vector<Pose> symmetries{Pose::Identity()};
  for (const auto& S : bg::detect_symmetries(part.mesh).transformations()) symmetries.push_back(S);
  std::vector<Pose> truth;
  for (int k = 0; k < 4; ++k) {
    Pose T = resting_pose(part.mesh, Eigen::AngleAxisd(0.5 * k, Vec3(std::cos(k), std::sin(k), 0.3).normalized()), Vec3::Zero());
    const double x = truth.empty() ? -0.08 : part.mesh.transformed(truth.back()).bounds().max().x() + 0.0005;
    T.pretranslate(Vec3(x - part.mesh.transformed(T).bounds().min().x(), 0, 0));
    truth.push_back(T);
  }
  bp::Scene scene;
  const auto segments = one_segment_of(part.mesh, truth, true, &scene.points_camera);
  scene.floor_world = Eigen::Vector4d(0, 0, 1, -cell().bin.T_world_bin.translation().z());
  const auto found = estimator.estimate(segments, cell().sensor.T_world_camera, scene).detections;
  EXPECT_EQ(found.size(), truth.size());
  for (const Pose& T : truth) {
    int matches = 0;
    for (const auto& d : found)
      matches += binpick::eval::add_symmetric_error(db.model_points(), d.T_world_object, T, symmetries).error < 0.1 * db.object_diameter();
    EXPECT_EQ(matches, 1) << "object at " << T.translation().transpose();
  }
}

TEST(Estimator, ACupOnItsSideSeenFromAboveIsAmbiguousAndTheTruthIsAmongItsPoses) {
  // Lying on its side under the camera, a cup shows its outer wall: turned end over end it
  // shows the same. The detection is ambiguous, and the true pose is the winner or an
  // alternative (ADD under its symmetries < 10 % of its diameter).
  const auto part = bg::make_part("cup");
  bp::ViewDatabaseParams vp;
  vp.intrinsics = cell().sensor.camera.intrinsics;
  const auto db = bp::ViewDatabase::from_mesh(part.mesh, bp::scaled_to_object(vp, part.mesh));
  const bp::CvfhCrhIcpEstimator estimator(db);
  std::vector<Pose> symmetries{Pose::Identity()};
  for (const auto& S : bg::detect_symmetries(part.mesh).transformations(0.05)) symmetries.push_back(S);
  const Vec3 below = cell().bin.T_world_bin.inverse() * Vec3(cell().sensor.T_world_camera.translation());
  const Pose truth = resting_pose(part.mesh, Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()), Vec3(below.x(), below.y(), 0));
  bp::Scene scene;
  const auto segments = single_object_segments(part.mesh, truth, true, &scene.points_camera);
  scene.floor_world = Eigen::Vector4d(0, 0, 1, -cell().bin.T_world_bin.translation().z());
  const auto found = estimator.estimate(segments, cell().sensor.T_world_camera, scene).detections;
  ASSERT_EQ(found.size(), 1u);
  EXPECT_TRUE(found[0].ambiguous());
  std::vector<Pose> poses{found[0].T_world_object};
  poses.insert(poses.end(), found[0].alternatives.begin(), found[0].alternatives.end());
  double best = 1e9;
  for (const auto& T : poses) best = std::min(best, binpick::eval::add_symmetric_error(db.model_points(), T, truth, symmetries).error);
  EXPECT_LT(best, 0.1 * db.object_diameter());
}

TEST(Estimator, PoseSigmaIsTheSpreadOfThePoseOverNoiseDraws) {
  // The reference: the same L-bracket under 16 noise draws. For each surface point of the
  // model (with its normal), the spread of its displacement along the normal between the
  // estimated and the true pose; the largest such standard deviation is what pose_sigma
  // predicts from one draw. Within a factor 2 (the sensor's quantization is not Gaussian).
  const auto mesh = bg::make_part("l_bracket").mesh;
  static const bp::CvfhCrhIcpEstimator estimator(database("l_bracket"));
  const auto& surface = estimator.database().oriented_surface();
  const Pose truth = resting_pose(mesh, Eigen::AngleAxisd(1.0, Vec3(1, 1, 0).normalized()), Vec3(0.03, -0.02, 0));
  constexpr int kDraws = 16;
  std::vector<double> sum(surface.size(), 0.0), sum2(surface.size(), 0.0);
  double predicted = 0;
  for (int draw = 0; draw < kDraws; ++draw) {
    const auto found = estimator.estimate(one_segment_of(mesh, {truth}, true, nullptr, 100 + static_cast<std::uint64_t>(draw)),
                                          cell().sensor.T_world_camera).detections;
    ASSERT_EQ(found.size(), 1u);
    ASSERT_LT((found[0].T_world_object.translation() - truth.translation()).norm(), 0.004) << "draw " << draw;
    predicted += found[0].pose_sigma / kDraws;
    const Pose delta = truth.inverse() * found[0].T_world_object;
    for (std::size_t i = 0; i < surface.size(); ++i) {
      const Vec3 x = surface.points[i].cast<double>();
      const double along = surface.normals[i].cast<double>().dot(delta * x - x);
      sum[i] += along;
      sum2[i] += along * along;
    }
  }
  double spread = 0;
  for (std::size_t i = 0; i < surface.size(); ++i)
    spread = std::max(spread, std::sqrt(std::max(0.0, sum2[i] / kDraws - (sum[i] / kDraws) * (sum[i] / kDraws))));
  EXPECT_GT(predicted, 0.5 * spread) << "spread " << spread;
  EXPECT_LT(predicted, 2.0 * spread) << "spread " << spread;
}

TEST(Estimator, TurningASymmetricPartAboutItsAxisIsNoPoseUncertainty) {
  // A stepped shaft lying on its side: no measurement pins its turn about its axis, but that
  // turn moves no surface along its normal, so the pose is certain (and not ambiguous).
  const auto part = bg::make_part("stepped_shaft");
  const bp::CvfhCrhIcpEstimator estimator(database("stepped_shaft"));
  const Vec3 below = cell().bin.T_world_bin.inverse() * Vec3(cell().sensor.T_world_camera.translation());
  const Pose truth = resting_pose(part.mesh, Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()), Vec3(below.x(), below.y(), 0));
  const auto found = estimator.estimate(single_object_segments(part.mesh, truth, true), cell().sensor.T_world_camera).detections;
  ASSERT_EQ(found.size(), 1u);
  EXPECT_GT(found[0].pose_sigma, 0.0);
  EXPECT_LT(found[0].pose_sigma, 0.02 * estimator.database().object_diameter());
  EXPECT_FALSE(found[0].ambiguous());
}

TEST(Estimator, APartTooSmallForPointPairsFallsBackToCvfhWithAWarning) {
  bp::EstimatorParams params;
  params.hypotheses = bp::HypothesisSource::Ppf;
  params.ppf.sampling = 0.2;  // what a part of five pixels across gets (pipeline::estimator_params)
  const bp::CvfhCrhIcpEstimator estimator(database("hex_bolt"), params);
  EXPECT_EQ(estimator.params().hypotheses, bp::HypothesisSource::Cvfh);
  ASSERT_EQ(estimator.warnings().size(), 1u);
  EXPECT_NE(estimator.warnings()[0].find("too small for point-pair features"), std::string::npos) << estimator.warnings()[0];
  EXPECT_TRUE(bp::CvfhCrhIcpEstimator(database("hex_bolt")).warnings().empty());
  EXPECT_EQ(bp::hypothesis_source_from_string("cvfh+ppf"), bp::HypothesisSource::CvfhAndPpf);
  EXPECT_EQ(bp::to_string(bp::HypothesisSource::Ppf), "ppf");
  EXPECT_THROW(bp::hypothesis_source_from_string("sift"), binpick::InputError);
}

TEST(Estimator, NoSegmentsNoDetections) {
  const bp::CvfhCrhIcpEstimator estimator(database("hex_bolt"));
  EXPECT_TRUE(estimator.estimate({}, cell().sensor.T_world_camera).detections.empty());
  EXPECT_THROW(bp::CvfhCrhIcpEstimator(bp::ViewDatabase{}), binpick::InputError);
}
TEST(Estimator, OutOfRangeSplitParametersAreErrors) {
  // The parameters are checked before the database: an empty one names "views" only when
  // they pass.
  const auto field_of = [](const bp::EstimatorParams& params) -> std::string {
    try {
      bp::CvfhCrhIcpEstimator(bp::ViewDatabase{}, params);
    } catch (const binpick::InputError& e) {
      return e.field();
    }
    return "no error";
  };
  EXPECT_EQ(field_of({}), "views");
  const auto with = [](auto set) {
    bp::EstimatorParams p;
    set(p);
    return p;
  };
  EXPECT_EQ(field_of(with([](auto& p) { p.split_rounds = 0; })), "views") << "0: never split";
  EXPECT_EQ(field_of(with([](auto& p) { p.split_min_share = 0.5; })), "views");
  EXPECT_EQ(field_of(with([](auto& p) { p.split_rounds = -1; })), "estimator");
  for (double coverage : {-0.1, 1.5, double(NAN)}) EXPECT_EQ(field_of(with([&](auto& p) { p.split_min_coverage = coverage; })), "estimator") << coverage;
  for (double share : {0.0, 0.6, double(NAN)}) EXPECT_EQ(field_of(with([&](auto& p) { p.split_min_share = share; })), "estimator") << share;
}

TEST(RollAlignment, RecoversAKnownCameraRoll) {
  // A database view rolled about the optical axis: the roll is among the peaks, within a bin.
  const auto db = database("l_bracket");
  for (int v : {0, 5, 13, 20, 33}) {
    const auto& view = db.views()[static_cast<std::size_t>(v)];
    for (double deg : {0.0, 40.0, 130.0, 250.0}) {
      const Eigen::Matrix3f R = Eigen::AngleAxisf(static_cast<float>(deg * M_PI / 180), Eigen::Vector3f::UnitZ()).toRotationMatrix();
      std::vector<Eigen::Vector3f> points;
      for (const auto& p : view.points) points.push_back(R * p);
      const auto d = bp::compute_global_descriptors(points, db.params().descriptors);
      ASSERT_GE(d.size(), 1u);
      const auto peaks = bp::crh_roll_peaks(d.roll_histograms[0], view.descriptors.roll_histograms[0]);
      ASSERT_FALSE(peaks.empty());
      const double error = std::remainder(peaks[0] * 180 / M_PI - deg, 360.0);
      EXPECT_LT(std::abs(error), 3.0) << "view " << v << " roll " << deg;
    }
  }
}

TEST(RollAlignment, RollTransformMapsCentroidsAndRolls) {
  const Eigen::Vector3d cs(0.05, -0.02, 0.6), cv(0.0, 0.01, 0.55);
  const Eigen::Matrix4d T = bp::roll_transform(cs, cv, 0.7);
  const Eigen::Matrix3d R = T.block<3, 3>(0, 0);
  EXPECT_TRUE((R * cv + T.block<3, 1>(0, 3)).isApprox(cs, 1e-12));
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  // Rolling by 2 pi is no roll.
  EXPECT_TRUE(bp::roll_transform(cs, cv, 2 * M_PI).isApprox(bp::roll_transform(cs, cv, 0.0), 1e-12));
}

TEST(PoseMetrics, AgainstAnalyticValues) {
  std::vector<Eigen::Vector3f> model;
  for (const auto& v : bg::icosphere(4).vertices) model.push_back((0.05 * v).cast<float>());  // a sphere, r = 5 cm
  Pose a = Pose::Identity(), b = Pose::Identity();
  b.translation() = Vec3(0.003, -0.004, 0.0);
  EXPECT_NEAR(binpick::eval::add_error(model, a, b), 0.005, 1e-7);  // a pure translation moves every point by it
  // A rotation about the centre: ADD grows with the angle, ADD-S of the sphere stays ~0.
  Pose c = Pose::Identity();
  c.rotate(Eigen::AngleAxisd(0.5, Vec3(1, 2, 0).normalized()));
  EXPECT_GT(binpick::eval::add_error(model, a, c), 0.015);
  EXPECT_LT(binpick::eval::adds_error(model, a, c), 0.003);  // closest-point on a discrete sphere
  EXPECT_LE(binpick::eval::adds_error(model, a, b), binpick::eval::add_error(model, a, b) + 1e-9);
  EXPECT_NEAR(binpick::eval::rotation_error(a, c), 0.5, 1e-12);
}

TEST(RealScan, MilkCartonFoundAndNothingElse) {
  // The real Kinect scene with a view database from milk.pcd, cropped exactly out of it: the
  // carton's true pose in the scene is the identity (camera frame = world frame here).
  BINPICK_REQUIRE_REAL_DATA("pcl/milk_cartoon_all_small_clorox.pcd");
  const auto scene = binpick::io::load_capture(external_path);
  const auto milk = binpick::io::load_capture(external_path.parent_path() / "milk.pcd");
  bp::RecordedView view;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : milk.points)
    if (std::isfinite(p.z())) {
      view.points.push_back(p);
      centroid += p.cast<double>();
    }
  centroid /= static_cast<double>(view.points.size());
  std::vector<Eigen::Vector3f> points;
  for (const auto& p : scene.points) points.push_back(p);
  // The table as the "bin bottom": its plane by RANSAC (PCL), the bin frame's z its normal.
  const auto table = binpick::test::dominant_plane(points);
  ASSERT_TRUE(table.found);
  const bg::Bin table_region = binpick::test::region_on(table, centroid, Vec3(1.2, 1.2, 0.4));

  const bp::CvfhCrhIcpEstimator estimator(bp::ViewDatabase::from_recorded({view}, {}));
  bp::SegmentationParams sp;
  sp.object_diameter = estimator.database().object_diameter();
  sp.plane_distance = 0.01;  // real sensor noise on the table
  sp.wall_margin = 0.0;
  const auto segments = bp::segment_cloud(points, table_region, sp);
  ASSERT_GE(segments.segments.size(), 2u);  // the carton and its neighbours
  const auto result = estimator.estimate(segments.segments, Pose::Identity());
  ASSERT_EQ(result.detections.size(), 1u) << "only the milk carton is reported as milk";
  EXPECT_LT(result.detections[0].T_world_object.translation().norm(), 0.01);
  EXPECT_LT(rotation_error_deg(result.detections[0].T_world_object, Pose::Identity()), 5.0);
}

TEST(NearestNeighbors, AgreesWithBruteForceAndFlann) {
  // A noisy surface with duplicated points (ties go to the lowest index), a grid with exact
  // ties, and queries near, far above and outside the clouds.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  std::vector<Eigen::Vector3f> surface, grid, queries;
  for (int i = 0; i < 4000; ++i) {
    const float x = u(rng), y = u(rng);
    surface.emplace_back(x, y, 0.02f * std::sin(30.0f * x) + 0.001f * u(rng));
    if (i % 10 == 0) surface.push_back(surface.back());
  }
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) grid.emplace_back(0.005f * static_cast<float>(i), 0.005f * static_cast<float>(j), 0.0f);
  for (int i = 0; i < 600; ++i) queries.emplace_back(u(rng), u(rng), (i % 3 == 0 ? 10.0f : 0.3f) * u(rng));
  for (int i = 0; i < 50; ++i) queries.emplace_back(0.0025f * static_cast<float>(i), 0.0025f, 0.0f);  // grid ties
  for (const auto* points : {&surface, &grid}) {
    auto cloud = std::make_shared<binpick::Cloud>();
    for (const auto& p : *points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    pcl::KdTreeFLANN<pcl::PointXYZ> flann;
    flann.setInputCloud(cloud);
    const bp::NearestNeighbors one_thread(*points, 1), three_threads(*points, 3);
    const float inf = std::numeric_limits<float>::infinity();
    for (const auto& q : queries) {
      std::size_t best = 0;
      for (std::size_t i = 1; i < points->size(); ++i)
        if ((points->at(i) - q).squaredNorm() < (points->at(best) - q).squaredNorm()) best = i;
      const auto hit = one_thread.nearest(q);
      ASSERT_EQ(hit.index, best);
      EXPECT_EQ(hit.squared_distance, (points->at(best) - q).squaredNorm());
      EXPECT_EQ(hit.point, points->at(best));
      EXPECT_EQ(three_threads.nearest(q).index, best);
      // From a guess (a nearby query's nearest, as ICP's previous correspondence, or any point
      // at all): the same point, also for duplicates and grid ties.
      const auto nearby = one_thread.nearest(q + Eigen::Vector3f(0.002f, -0.001f, 0.001f));
      EXPECT_EQ(one_thread.nearest(q, nearby, inf).index, best);
      const std::size_t any = static_cast<std::size_t>(rng() % points->size());
      EXPECT_EQ(one_thread.nearest(q, {any, 0.0f, points->at(any)}, inf).index, best);
      EXPECT_EQ(one_thread.nearest(q, {points->size(), 0.0f, q}, inf).index, best);
      const auto bounded = one_thread.nearest(q, 0.01f);
      EXPECT_EQ(one_thread.nearest(q, nearby, 0.01f).index, bounded.index) << "a guess beyond the bound is no hit";
      std::vector<int> index(1);
      std::vector<float> distance2(1);
      flann.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, index, distance2);
      EXPECT_NEAR(hit.squared_distance, distance2[0], 1e-6f * distance2[0] + 1e-12f);  // float sums in another order
    }
  }
  // k nearest and radius queries against a sorted brute force.
  const bp::NearestNeighbors tree(surface);
  for (std::size_t q = 0; q < queries.size(); q += 7) {
    std::vector<std::pair<float, std::size_t>> all;
    for (std::size_t i = 0; i < surface.size(); ++i) all.emplace_back((surface[i] - queries[q]).squaredNorm(), i);
    std::sort(all.begin(), all.end());
    const auto k = tree.k_nearest(queries[q], 12);
    ASSERT_EQ(k.size(), 12u);
    for (std::size_t i = 0; i < k.size(); ++i) EXPECT_EQ(k[i].index, all[i].second);
    const float radius = 0.01f;
    const auto near = tree.within(queries[q], radius);
    const auto inside = std::count_if(all.begin(), all.end(), [&](const auto& a) { return a.first <= radius * radius; });
    ASSERT_EQ(near.size(), static_cast<std::size_t>(inside));
    for (std::size_t i = 0; i < near.size(); ++i) EXPECT_EQ(near[i].index, all[i].second);
    // Bounded nearest and existence: the brute force's nearest when it is within the bound
    // (a third of the queries are far above the surface, so both cases occur).
    EXPECT_EQ(tree.any_within(queries[q], radius), inside > 0);
    const auto bounded = tree.nearest(queries[q], radius);
    if (inside > 0) {
      EXPECT_EQ(bounded.index, all[0].second);
      EXPECT_EQ(bounded.squared_distance, all[0].first);
    } else {
      EXPECT_EQ(bounded.index, surface.size());
      EXPECT_EQ(bounded.squared_distance, std::numeric_limits<float>::infinity());
    }
  }
  EXPECT_EQ(bp::NearestNeighbors(grid).k_nearest(Eigen::Vector3f::Zero(), 5000).size(), grid.size());
  EXPECT_THROW(bp::NearestNeighbors({}), binpick::InputError);
  EXPECT_THROW(bp::NearestNeighbors({Eigen::Vector3f(NAN, 0, 0)}), binpick::InputError);
}

TEST(NearestNeighbors, BoxQueriesOfferEveryPointInsideAsABruteForce) {
  // Oriented boxes, some unbounded (a column, a half space), over a noisy surface: the points
  // offered within the box are exactly the brute force's; `any` stops at the first accepted.
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 5000; ++i) {
    const float x = u(rng), y = u(rng);
    points.emplace_back(x, y, 0.02f * std::sin(30.0f * x) + 0.01f * u(rng));
  }
  const bp::NearestNeighbors tree(points);
  const float inf = std::numeric_limits<float>::infinity();
  int nonempty = 0, empty = 0;
  for (int trial = 0; trial < 60; ++trial) {
    Eigen::Affine3f T_box_world(Eigen::AngleAxisf(10 * u(rng), Eigen::Vector3f(u(rng), u(rng), u(rng) + 0.05f).normalized()));
    T_box_world.translation() = Eigen::Vector3f(u(rng), u(rng), u(rng));
    const Eigen::Vector3f low(u(rng) - 0.02f, u(rng) - 0.02f, trial % 3 == 0 ? -inf : u(rng) - 0.05f);
    const Eigen::AlignedBox3f box(low, low + Eigen::Vector3f(0.04f, 0.02f, 0.1f) * (1 + trial % 4));
    std::set<const Eigen::Vector3f*> inside;
    for (const auto& p : points)
      if (box.contains(T_box_world * p)) inside.insert(&p);
    std::size_t offered_inside = 0;
    EXPECT_FALSE(tree.any_in_box(T_box_world, box, [&](const Eigen::Vector3f& p) {
      const Eigen::Vector3f q = T_box_world * p;
      EXPECT_LE((q - q.cwiseMax(box.min()).cwiseMin(box.max())).norm(), 1.1e-5f) << "offered, but outside the box and its slack";
      offered_inside += box.contains(q);
      return false;
    }));
    EXPECT_EQ(offered_inside, inside.size()) << "trial " << trial;
    EXPECT_EQ(tree.any_in_box(T_box_world, box, [&](const Eigen::Vector3f& p) { return box.contains(T_box_world * p); }), !inside.empty());
    (inside.empty() ? empty : nonempty) += 1;
  }
  EXPECT_GT(nonempty, 10);
  EXPECT_GT(empty, 3);
}

TEST(NeighborSearch, PclAlgorithmsGiveWhatTheyGiveWithTheirKdTree) {
  // Three noisy blobs and a plane: Euclidean clusters identical, normals within 1e-4.
  std::mt19937 rng(5);
  std::normal_distribution<float> n(0.0f, 0.004f);
  auto cloud = std::make_shared<binpick::Cloud>();
  for (int b = 0; b < 3; ++b)
    for (int i = 0; i < 400; ++i) cloud->push_back(pcl::PointXYZ(0.1f * static_cast<float>(b) + n(rng), n(rng), n(rng)));
  for (int i = 0; i < 30; ++i)
    for (int j = 0; j < 30; ++j) cloud->push_back(pcl::PointXYZ(0.003f * static_cast<float>(i), 0.2f + 0.003f * static_cast<float>(j), 0.0f));
  const auto clusters = [&](pcl::search::Search<pcl::PointXYZ>::Ptr search) {
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
    ec.setClusterTolerance(0.006);
    ec.setMinClusterSize(20);
    ec.setSearchMethod(search);
    ec.setInputCloud(cloud);
    std::vector<pcl::PointIndices> found;
    ec.extract(found);
    std::set<std::vector<int>> sets;
    for (auto& c : found) {
      std::sort(c.indices.begin(), c.indices.end());
      sets.insert(c.indices);
    }
    return sets;
  };
  const auto ours = clusters(std::make_shared<bp::detail::NeighborSearch>());
  EXPECT_EQ(ours, clusters(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>()));
  EXPECT_GE(ours.size(), 4u);
  const auto normals = [&](pcl::search::Search<pcl::PointXYZ>::Ptr search) {
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setInputCloud(cloud);
    ne.setSearchMethod(search);
    ne.setRadiusSearch(0.01);
    pcl::PointCloud<pcl::Normal> result;
    ne.compute(result);
    return result;
  };
  const auto a = normals(std::make_shared<bp::detail::NeighborSearch>());
  const auto b = normals(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    EXPECT_LT((a[i].getNormalVector3fMap() - b[i].getNormalVector3fMap()).norm(), 1e-4f) << i;
}

TEST(PointToPointIcp, RecoversAKnownMotionAndAgreesWithPcl) {
  // The L-bracket's views as the target, a subset moved by a known small motion as the source.
  const auto db = database("l_bracket");
  const auto& target = db.model_points();
  Eigen::Matrix4f motion = Eigen::Matrix4f::Identity();
  motion.topLeftCorner<3, 3>() = Eigen::AngleAxisf(0.05f, Eigen::Vector3f(0.3f, 1.f, 0.2f).normalized()).toRotationMatrix();
  motion.topRightCorner<3, 1>() = Eigen::Vector3f(0.003f, -0.002f, 0.001f);
  std::vector<Eigen::Vector3f> source;
  auto source_cloud = std::make_shared<binpick::Cloud>();
  auto target_cloud = std::make_shared<binpick::Cloud>();
  for (std::size_t i = 0; i < target.size(); i += 7) {
    source.push_back((motion * target[i].homogeneous()).head<3>());
    source_cloud->push_back(pcl::PointXYZ(source.back().x(), source.back().y(), source.back().z()));
  }
  for (const auto& p : target) target_cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  bp::IcpParams params;
  params.max_iterations = 60;
  const auto ours = bp::PointToPointIcp(target).align(source, Eigen::Matrix4f::Identity(), params);
  // The exact answer: the inverse of the motion.
  const Eigen::Matrix4f expected = motion.inverse();
  EXPECT_LT((ours.T_target_source.topRightCorner<3, 1>() - expected.topRightCorner<3, 1>()).norm(), 2e-4);
  EXPECT_LT(Eigen::AngleAxisf(Eigen::Matrix3f(ours.T_target_source.topLeftCorner<3, 3>() *
                                              expected.topLeftCorner<3, 3>().transpose())).angle(), 2e-3);
  // PCL's ICP with the same settings lands on the same transform.
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setInputSource(source_cloud);
  icp.setInputTarget(target_cloud);
  icp.setMaximumIterations(params.max_iterations);
  icp.setMaxCorrespondenceDistance(params.max_distance);
  icp.setTransformationEpsilon(1e-12);
  icp.setEuclideanFitnessEpsilon(1e-12);
  binpick::Cloud aligned;
  icp.align(aligned);
  EXPECT_LT((icp.getFinalTransformation() - ours.T_target_source).cwiseAbs().maxCoeff(), 5e-4);
}

TEST(EstimatorParams, DistancesScaleWithSmallPartsDownToTheSensorNoise) {
  const bp::EstimatorParams defaults;
  // 6 cm and more: unchanged (the bundled parts).
  const auto large = bp::scaled_to_object(defaults, 0.078, 0.0014);
  EXPECT_EQ(large.inlier_distance, defaults.inlier_distance);
  EXPECT_EQ(large.icp_max_distance, defaults.icp_max_distance);
  // 3 cm: half of each distance, above the noise floor.
  const auto half = bp::scaled_to_object(defaults, 0.03, 0.0005);
  EXPECT_NEAR(half.inlier_distance, defaults.inlier_distance / 2, 1e-12);
  EXPECT_NEAR(half.refine_max_distance, defaults.refine_max_distance / 2, 1e-12);
  EXPECT_NEAR(half.icp_max_distance, defaults.icp_max_distance / 2, 1e-12);
  EXPECT_NEAR(half.free_space_tolerance, defaults.free_space_tolerance / 2, 1e-12);
  EXPECT_NEAR(half.floor_tolerance, defaults.floor_tolerance / 2, 1e-12);
  // 1.5 cm with a 1.4 mm sensor noise: the tolerances stop at 2 and 3 sigma.
  const auto small = bp::scaled_to_object(defaults, 0.015, 0.0014);
  EXPECT_NEAR(small.inlier_distance, 0.0028, 1e-12);
  EXPECT_NEAR(small.floor_tolerance, 0.0028, 1e-12);
  EXPECT_NEAR(small.refine_max_distance, 0.0042, 1e-12);
  EXPECT_NEAR(small.icp_max_distance, 0.0042, 1e-12);
  EXPECT_NEAR(small.free_space_tolerance, 0.0042, 1e-12);
  EXPECT_EQ(small.min_inlier_ratio, defaults.min_inlier_ratio);
}

// The PCL reference pipeline (pcl_reference_estimator.hpp) on one rendered object with its
// whole capture, noise on: what its verification accepts is the rendered truth, and one of
// five orientations at least is recovered (its CRH hypotheses miss the others: the flat
// faces of the bracket give no roll, which binpick's extra rolls and flips make up for).
TEST(PclReference, PclsPointPairPosesAreFoundAndOnlyRightOnesVerified) {
  // PCL's PPF alone (PPFEstimation, PPFHashMapSearch, PPFRegistration per segment), refined by
  // PCL's ICP: three drawn L-brackets apart, one segment each, with noise. PCL's best pose of a
  // segment is right (3 mm, 3 degrees) for at least one (measured: one; the others 37 and 170
  // degrees off), and what PapazovHV verifies is right.
  const auto mesh = bg::make_part("l_bracket").mesh;
  const std::vector<Pose> truth{resting_pose(mesh, Eigen::AngleAxisd(0.0, Vec3::UnitZ()), Vec3(-0.1, -0.05, 0)),
                                resting_pose(mesh, Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()), Vec3(0.03, 0.06, 0)),
                                resting_pose(mesh, Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitY()), Vec3(0.1, -0.06, 0))};
  std::vector<Eigen::Vector3f> capture;
  one_segment_of(mesh, truth, true, &capture);
  std::vector<bp::Segment> segments;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    segments.push_back(single_object_segments(mesh, truth[k], true)[0]);
    segments.back().id = static_cast<int>(k);
  }
  const auto right = [&](const bp::Detection& d) {
    const Pose& T = truth[static_cast<std::size_t>(d.segment_id)];
    return (d.T_world_object.translation() - T.translation()).norm() < 0.003 && rotation_error_deg(d.T_world_object, T) < 3.0;
  };
  binpick::eval::PclReferenceParams params;
  params.hypotheses = bp::HypothesisSource::Ppf;
  binpick::eval::PclReferenceParams everything = params;  // the verification accepts every pose
  everything.support_threshold = 0;
  everything.penalty_threshold = everything.conflict_threshold = 1e9;
  const auto all = binpick::eval::PclReferenceEstimator(database("l_bracket"), cell().sensor.camera.intrinsics, everything)
                       .estimate(segments, cell().sensor.T_world_camera, capture);
  EXPECT_EQ(all.hypotheses, 3) << "one pose per segment";
  ASSERT_EQ(all.detections.size(), 3u);
  EXPECT_GE(std::count_if(all.detections.begin(), all.detections.end(), right), 1);
  for (const auto& d : all.detections) EXPECT_EQ(d.view, -1);
  const auto verified = binpick::eval::PclReferenceEstimator(database("l_bracket"), cell().sensor.camera.intrinsics, params)
                            .estimate(segments, cell().sensor.T_world_camera, capture);
  for (const auto& d : verified.detections) EXPECT_TRUE(right(d)) << "segment " << d.segment_id;
}

TEST(PclReference, VerifiedPosesOfAnObjectAloneAreTheTruth) {
  static const binpick::eval::PclReferenceEstimator reference(database("l_bracket"), cell().sensor.camera.intrinsics);
  const auto mesh = bg::make_part("l_bracket").mesh;
  const std::vector<Eigen::AngleAxisd> rotations{
      Eigen::AngleAxisd(0.0, Vec3::UnitZ()), Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()),
      Eigen::AngleAxisd(1.0, Vec3(1, 1, 0).normalized()), Eigen::AngleAxisd(2.5, Vec3(0.2, -1, 0.4).normalized()),
      Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitY())};
  int recovered = 0;
  for (const auto& rotation : rotations) {
    const Pose truth = resting_pose(mesh, rotation, Vec3(0.03, -0.02, 0));
    std::vector<Eigen::Vector3f> capture;
    const auto segments = single_object_segments(mesh, truth, true, &capture);
    const auto result = reference.estimate(segments, cell().sensor.T_world_camera, capture);
    EXPECT_GT(result.hypotheses, 0);
    EXPECT_LE(result.detections.size(), 1u);
    for (const auto& d : result.detections) {
      EXPECT_LT((d.T_world_object.translation() - truth.translation()).norm(), 0.003);
      EXPECT_LT(rotation_error_deg(d.T_world_object, truth), 3.0);
      EXPECT_GT(d.inlier_ratio, 0.8);
      ++recovered;
    }
  }
  EXPECT_GE(recovered, 1);
  // A capture that is not the intrinsics' image is refused.
  EXPECT_THROW(reference.estimate(single_object_segments(mesh, resting_pose(mesh, rotations[0], Vec3::Zero()), false),
                                  cell().sensor.T_world_camera, std::vector<Eigen::Vector3f>(10)),
               binpick::InputError);
}
