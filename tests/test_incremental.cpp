// IncrementalRecognizer: Algorithm 1 against brute force, pose reuse on rendered scenes against
// their true poses, the step state, sensor pose correction, Algorithm 1 on a real static scene.
#include <algorithm>
#include <chrono>
#include <fstream>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <nlohmann/json.hpp>

#include "binpick/error.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/perception/incremental_recognizer.hpp"
#include "binpick/pipeline/picker.hpp"
#include "binpick/render/depth_camera.hpp"
#include "binpick/render/ray_caster.hpp"
#include "real_scan.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace bp = binpick::perception;
namespace bg = binpick::geometry;
using binpick::Pose;
using binpick::Vec3;

namespace {

const binpick::pipeline::Cell& cell() {
  static const auto c = binpick::pipeline::read_cell(binpick::test::kDataDir / "cells" / "default.yaml");
  return c;
}

const bp::CvfhCrhIcpEstimator& estimator() {
  static const bp::CvfhCrhIcpEstimator e = [] {
    bp::ViewDatabaseParams params;
    params.intrinsics = cell().sensor.camera.intrinsics;
    return bp::CvfhCrhIcpEstimator(bp::ViewDatabase::from_mesh(bg::make_part("l_bracket").mesh, params));
  }();
  return e;
}

// L-brackets lying flat (leg up) at these bin positions, yawed.
std::vector<Pose> flat_brackets(const std::vector<Eigen::Vector3d>& xy_yaw) {
  const auto mesh = bg::make_part("l_bracket").mesh;
  std::vector<Pose> poses;
  for (const auto& v : xy_yaw) {
    Pose T = Pose::Identity();
    T.rotate(Eigen::AngleAxisd(v.z(), Vec3::UnitZ()));
    T.pretranslate(Vec3(v.x(), v.y(), -mesh.transformed(T).bounds().min().z() + 0.001));
    poses.push_back(cell().bin.T_world_bin * T);
  }
  return poses;
}

// The scene rendered by the cell's sensor with noise (camera frame, NaN where no return).
std::vector<Eigen::Vector3f> render(const std::vector<Pose>& objects, std::uint64_t seed) {
  binpick::render::RayCaster scene;
  scene.add(cell().bin.mesh(), Pose::Identity(), binpick::kBackground);
  const auto mesh = bg::make_part("l_bracket").mesh;
  for (std::size_t i = 0; i < objects.size(); ++i) scene.add(mesh, objects[i], static_cast<int>(i));
  scene.commit();
  return binpick::render::DepthCamera(cell().sensor.camera).render(scene, cell().sensor.T_world_camera, seed).points;
}

const bp::TrackedObject* nearest(const std::vector<bp::TrackedObject>& objects, const Pose& T) {
  const bp::TrackedObject* best = nullptr;
  for (const auto& o : objects)
    if (!best || (o.detection.T_world_object.translation() - T.translation()).norm() <
                     (best->detection.T_world_object.translation() - T.translation()).norm())
      best = &o;
  return best;
}

}  // namespace

TEST(Algorithm1, CountsMatchBruteForceAndMergingStaysBounded) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 0.1f);
  std::vector<Eigen::Vector3f> previous, current;
  std::vector<int> labels;
  for (int i = 0; i < 600; ++i) {
    previous.emplace_back(u(rng), u(rng), u(rng));
    labels.push_back(i % 4);
  }
  for (int i = 0; i < 500; ++i) current.emplace_back(u(rng), u(rng), u(rng));
  bp::MergeParams params;
  params.min_distance = 0.008;
  params.threshold = 1.0;
  const auto result = bp::merge_unchanged_segments(previous, labels, current, params);
  ASSERT_EQ(result.segments.size(), 4u);
  std::vector<int> near(4), far(4);
  for (const auto& p : current) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < previous.size(); ++i)
      if ((previous[i] - p).squaredNorm() < (previous[best] - p).squaredNorm()) best = i;
    ++((previous[best] - p).norm() < params.min_distance ? near : far)[static_cast<std::size_t>(labels[best])];
  }
  for (int t = 0; t < 4; ++t) {
    EXPECT_EQ(result.segments[t].near, near[t]);
    EXPECT_EQ(result.segments[t].far, far[t]);
    EXPECT_EQ(result.segments[t].merged, near[t] > 0 && far[t] < params.threshold * near[t]);
  }
  // Merging a cloud into itself adds nothing (every voxel is taken), however often.
  auto again = bp::merge_unchanged_segments(previous, labels, previous, params);
  EXPECT_EQ(again.points.size(), previous.size());
  EXPECT_EQ(again.current_points, static_cast<int>(previous.size()));
}

TEST(Algorithm1, PointsThePreviousCaptureDidNotMeasureAreNotCounted) {
  // The previous capture (camera at the origin, looking along +z, 2 mrad between pixels)
  // measured a 20 x 20 cm patch at z = 1 m; segment 0 is that patch. The current capture sees
  // the patch and a strip beside it, 2 cm closer, where the previous capture had no depth: far
  // points that are new surface.
  std::vector<Eigen::Vector3f> seen, strip;
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j) {
      const float x = -0.1f + 0.002f * static_cast<float>(i), y = -0.1f + 0.002f * static_cast<float>(j);
      seen.emplace_back(x, y, 1.0f);
      if (i < 50) strip.emplace_back(0.1f + 0.002f * static_cast<float>(i), y, 0.98f);
    }
  const auto coverage = bp::ViewCoverage::of_capture(seen, Pose::Identity());
  EXPECT_TRUE(coverage.observed(Eigen::Vector3f(0, 0, 0.5f)));
  EXPECT_FALSE(coverage.observed(Eigen::Vector3f(0.15f, 0, 1)));
  EXPECT_FALSE(coverage.observed(Eigen::Vector3f(0, 0, -1)));  // behind the camera
  std::vector<Eigen::Vector3f> current = seen;
  current.insert(current.end(), strip.begin(), strip.end());
  const std::vector<int> labels(seen.size(), 0);
  const auto blind = bp::merge_unchanged_segments(seen, labels, current, {}, Eigen::Vector3f::Zero());
  EXPECT_FALSE(blind.segments[0].merged);  // far/near = 5000/10000 counted as change
  const auto aware = bp::merge_unchanged_segments(seen, labels, current, {}, Eigen::Vector3f::Zero(), &coverage);
  EXPECT_TRUE(aware.segments[0].merged);
  EXPECT_EQ(aware.segments[0].far, 0);
  EXPECT_GE(aware.segments[0].near, 9000);  // all but the patch's outermost directions
  EXPECT_THROW(bp::ViewCoverage::of_capture(seen, Pose::Identity(), 0.0f), binpick::InputError);
  EXPECT_TRUE(bp::ViewCoverage::of_capture({}, Pose::Identity()).empty());
}

TEST(Algorithm1, ASegmentTheCurrentCaptureSeesThroughWasTakenAway) {
  // Two 4 x 4 cm tops 2 cm above the bottom (z = 0), side by side 1 mm apart, seen from 0.5 m
  // above; then segment 0's object is taken away. The current capture measures the bottom
  // where it lay, which is no object point: its only current point is a stray one of its
  // neighbour's edge, near it and nothing far, so Algorithm 1 alone would merge it back.
  std::vector<Eigen::Vector3f> previous, capture_world;
  std::vector<int> labels;
  for (int i = 0; i < 81; ++i)
    for (int j = 0; j < 40; ++j) {
      const float x = -0.0405f + 0.001f * static_cast<float>(i), y = -0.02f + 0.001f * static_cast<float>(j);
      previous.emplace_back(x, y, 0.02f);
      labels.push_back(x < 0 ? 0 : 1);
      capture_world.emplace_back(x, y, x < 0 ? 0.0f : 0.02f);
    }
  std::vector<Eigen::Vector3f> current;  // object points: the neighbour, and one stray point
  for (const auto& p : capture_world)
    if (p.z() > 0.01f) current.push_back(p);
  current.emplace_back(-0.0012f, 0.0f, 0.02f);
  Pose T_world_camera(Eigen::Translation3d(0, 0, 0.5));
  T_world_camera.rotate(Eigen::AngleAxisd(M_PI, Vec3::UnitX()));  // looking down
  std::vector<Eigen::Vector3f> capture;
  for (const auto& p : capture_world) capture.push_back(T_world_camera.inverse().cast<float>() * p);
  const auto coverage = bp::ViewCoverage::of_capture(capture, T_world_camera);
  EXPECT_TRUE(coverage.seen_through({-0.02f, 0, 0.02f}, 0.006f));   // the bottom 2 cm beyond
  EXPECT_FALSE(coverage.seen_through({-0.02f, 0, 0.02f}, 0.03f));   // within the tolerance
  EXPECT_FALSE(coverage.seen_through({0.02f, 0, 0.02f}, 0.006f));   // still there
  EXPECT_FALSE(coverage.seen_through({0.2f, 0, 0.02f}, 0.006f));    // not measured
  const Eigen::Vector3f sensor = T_world_camera.translation().cast<float>();
  const auto blind = bp::merge_unchanged_segments(previous, labels, current, {}, sensor);
  EXPECT_TRUE(blind.segments[0].merged) << "near " << blind.segments[0].near << ", far " << blind.segments[0].far;
  const auto aware = bp::merge_unchanged_segments(previous, labels, current, {}, sensor, nullptr, &coverage);
  EXPECT_FALSE(aware.segments[0].merged);
  EXPECT_GE(aware.segments[0].far, 0.75 * 41 * 40);  // all but the cells next to its neighbour and the capture's edge
  EXPECT_TRUE(aware.segments[1].merged);
  EXPECT_EQ(aware.segments[1].far, 0);
  EXPECT_EQ(aware.points.size(), current.size()) << "nothing of the taken object comes back";
}

TEST(Algorithm1, ASegmentTheCurrentCaptureCouldNotSeeIsKept) {
  // Two 4 x 4 cm tops 2 cm above the bottom, seen from above; then, from the current view, a
  // plate 10 cm above the bottom that is no object (cropped from the object points, as a bin
  // wall that hides the objects beside it from an oblique view) covers segment 0, and segment 1
  // lies outside the image. Neither has a near or a far point: nothing tells they changed, and
  // both are kept. A segment the capture sees through is not, as before.
  std::vector<Eigen::Vector3f> previous;
  std::vector<int> labels;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const float x = -0.05f + 0.001f * static_cast<float>(i), y = -0.02f + 0.001f * static_cast<float>(j);
      previous.emplace_back(x, y, 0.02f);  // segment 0 around x = -0.03
      labels.push_back(0);
      previous.emplace_back(x + 0.45f, y, 0.02f);  // segment 1 around x = 0.42: out of the view below
      labels.push_back(1);
    }
  Pose T_world_camera(Eigen::Translation3d(0, 0, 0.4));
  T_world_camera.rotate(Eigen::AngleAxisd(M_PI, Vec3::UnitX()));  // looking down
  std::vector<Eigen::Vector3f> capture_world;  // the plate over segment 0, the bottom elsewhere
  for (float x = -0.2f; x <= 0.2f; x += 0.001f)
    for (float y = -0.15f; y <= 0.15f; y += 0.001f) {
      const bool plate = x > -0.06f && x < 0.0f && std::abs(y) < 0.03f;
      capture_world.emplace_back(x, y, plate ? 0.1f : 0.0f);
    }
  const std::vector<Eigen::Vector3f> current;  // no object points
  std::vector<Eigen::Vector3f> capture;
  for (const auto& p : capture_world) capture.push_back(T_world_camera.inverse().cast<float>() * p);
  const auto coverage = bp::ViewCoverage::of_capture(capture, T_world_camera);
  // hidden() against the scene's geometry: behind the plate, outside the capture, or in view.
  EXPECT_TRUE(coverage.hidden({-0.03f, 0, 0.02f}, 0.006f));
  EXPECT_TRUE(coverage.hidden({0.42f, 0, 0.02f}, 0.006f));
  EXPECT_FALSE(coverage.hidden({0.1f, 0, 0.02f}, 0.006f)) << "in view, nothing in front";
  EXPECT_FALSE(coverage.hidden({-0.03f, 0, 0.098f}, 0.006f)) << "on the plate, within the tolerance";
  const Eigen::Vector3f sensor = T_world_camera.translation().cast<float>();
  const auto merge = bp::merge_unchanged_segments(previous, labels, current, {}, sensor, nullptr, &coverage);
  for (int s = 0; s < 2; ++s) {
    EXPECT_TRUE(merge.segments[static_cast<std::size_t>(s)].merged) << s;
    EXPECT_EQ(merge.segments[static_cast<std::size_t>(s)].near, 0);
    EXPECT_EQ(merge.segments[static_cast<std::size_t>(s)].points, 1600);
    EXPECT_GE(merge.segments[static_cast<std::size_t>(s)].hidden, 1600 * 9 / 10);
  }
  // The same view without the plate sees the bottom through segment 0: taken away.
  std::vector<Eigen::Vector3f> bare;
  for (const auto& p : capture_world) bare.push_back(T_world_camera.inverse().cast<float>() * Eigen::Vector3f(p.x(), p.y(), 0.0f));
  const auto bare_coverage = bp::ViewCoverage::of_capture(bare, T_world_camera);
  const auto taken = bp::merge_unchanged_segments(previous, labels, {}, {}, sensor, nullptr, &bare_coverage);
  EXPECT_FALSE(taken.segments[0].merged);
  EXPECT_TRUE(taken.segments[1].merged) << "still out of the view";
}

TEST(Algorithm1, NearZeroIsNotMergedAndBadLabelsAreErrors) {
  const std::vector<Eigen::Vector3f> previous{{0, 0, 0}, {1, 0, 0}};
  const auto result = bp::merge_unchanged_segments(previous, {0, 1}, {{0.004f, 0, 0}}, {});
  EXPECT_TRUE(result.segments[0].merged);
  EXPECT_EQ(result.segments[1].near, 0);
  EXPECT_FALSE(result.segments[1].merged);
  EXPECT_EQ(result.points.size(), 2u);  // the current point and segment 0's
  EXPECT_THROW(bp::merge_unchanged_segments(previous, {0}, {}, {}), binpick::InputError);
  EXPECT_THROW(bp::merge_unchanged_segments(previous, {0, -2}, {}, {}), binpick::InputError);
}

// Four separated L-brackets; the second capture has new noise, the third has one bracket moved
// by 3 cm and another removed (poses the estimator finds: its recall is tested elsewhere). Reused poses stay on the truth; moved ones are not reused.
TEST(IncrementalRecognizer, ReusesUnmovedPosesAndReestimatesMovedOnes) {
  const bp::IncrementalRecognizer recognizer(estimator(), cell().bin);
  auto truth = flat_brackets({{-0.1, -0.07, 1.2}, {0.1, -0.08, 1.2}, {-0.11, 0.07, -0.8}, {0.11, 0.07, -0.8}});
  const auto first = recognizer.recognize(render(truth, 1), cell().sensor.T_world_camera, {});
  ASSERT_EQ(first.objects.size(), 4u);
  EXPECT_TRUE(first.merged.segments.empty());

  // An ambiguous object stays so when its pose is reused: its alternatives follow the pose.
  auto memory = first.memory;
  const Pose apart = memory.objects[0].detection.T_world_object * Pose(Eigen::AngleAxisd(M_PI, Vec3::UnitX()));
  memory.objects[0].detection.alternatives = {apart};
  const auto second = recognizer.recognize(render(truth, 2), cell().sensor.T_world_camera, memory);
  for (const auto& o : second.objects) {
    if (o.id != memory.objects[0].id) continue;
    EXPECT_TRUE(o.reused);
    ASSERT_EQ(o.detection.alternatives.size(), 1u);
    const Pose correction = o.detection.T_world_object * memory.objects[0].detection.T_world_object.inverse();
    EXPECT_TRUE(o.detection.alternatives[0].isApprox(correction * apart, 1e-9));
  }
  ASSERT_EQ(second.merged.segments.size(), first.segments.size());
  for (const auto& c : second.merged.segments) EXPECT_TRUE(c.merged) << "segment " << c.segment << " far " << c.far << " near " << c.near;
  ASSERT_EQ(second.objects.size(), 4u);
  EXPECT_EQ(second.estimated_segments, 0);
  EXPECT_TRUE(second.gone.empty());
  for (const auto& T : truth) {
    const auto* o = nearest(second.objects, T);
    EXPECT_TRUE(o->reused);
    EXPECT_LT((o->detection.T_world_object.translation() - T.translation()).norm(), 0.002);
  }

  const int moved_id = nearest(second.objects, truth[1])->id, removed_id = nearest(second.objects, truth[3])->id;
  truth[1].pretranslate(cell().bin.T_world_bin.linear() * Vec3(-0.03, 0.0, 0.0));
  truth.pop_back();
  const auto third = recognizer.recognize(render(truth, 3), cell().sensor.T_world_camera, second.memory);
  ASSERT_EQ(third.objects.size(), 3u);
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const auto* o = nearest(third.objects, truth[k]);
    EXPECT_LT((o->detection.T_world_object.translation() - truth[k].translation()).norm(), 0.003) << "object " << k;
    EXPECT_EQ(o->reused, k != 1) << "object " << k;
  }
  EXPECT_EQ(third.gone.size(), 2u);
  EXPECT_NE(std::find(third.gone.begin(), third.gone.end(), moved_id), third.gone.end());
  EXPECT_NE(std::find(third.gone.begin(), third.gone.end(), removed_id), third.gone.end());
}

TEST(IncrementalRecognizer, AThinPartThatWasPickedIsForgottenNotMergedBack) {
  // Washers 3.9 mm thick (the zoo's seed 102) lying flat: taking one away leaves the bottom
  // 3.9 mm below where it was, nearer than Algorithm 1's near distance (6 mm).
  const auto washer = bg::make_part("washer", 102).mesh;
  bp::ViewDatabaseParams views;
  views.intrinsics = cell().sensor.camera.intrinsics;
  const bp::CvfhCrhIcpEstimator washers(bp::ViewDatabase::from_mesh(washer, views));
  const bp::IncrementalRecognizer recognizer(washers, cell().bin);
  std::vector<Pose> truth;
  for (const auto& xy : {Vec3(-0.1, -0.06, 0), Vec3(0.1, -0.06, 0), Vec3(-0.1, 0.06, 0), Vec3(0.1, 0.06, 0)}) {
    Pose T = Pose::Identity();
    T.pretranslate(xy + Vec3(0, 0, -washer.bounds().min().z() + 0.0005));
    truth.push_back(cell().bin.T_world_bin * T);
  }
  const auto rendered = [&](const std::vector<Pose>& objects, std::uint64_t seed) {
    binpick::render::RayCaster scene;
    scene.add(cell().bin.mesh(), Pose::Identity(), binpick::kBackground);
    for (std::size_t i = 0; i < objects.size(); ++i) scene.add(washer, objects[i], static_cast<int>(i));
    scene.commit();
    return binpick::render::DepthCamera(cell().sensor.camera).render(scene, cell().sensor.T_world_camera, seed).points;
  };
  const auto first = recognizer.recognize(rendered(truth, 1), cell().sensor.T_world_camera, {});
  ASSERT_EQ(first.objects.size(), 4u);
  const Pose taken = truth.back();
  const int taken_id = nearest(first.objects, taken)->id;
  truth.pop_back();
  const auto after = rendered(truth, 2);
  const auto near_taken = [&](const std::vector<bp::TrackedObject>& objects) {
    return std::count_if(objects.begin(), objects.end(), [&](const auto& o) {
      return (o.detection.T_world_object.translation() - taken.translation()).norm() < 0.01;
    });
  };
  // Without forgetting: its points are merged back as unchanged and its pose reused.
  EXPECT_EQ(near_taken(recognizer.recognize(after, cell().sensor.T_world_camera, first.memory).objects), 1);

  auto memory = first.memory;
  EXPECT_FALSE(recognizer.forget(memory, 1000)) << "an unknown id";
  EXPECT_EQ(memory.points_world.size(), first.memory.points_world.size());
  ASSERT_TRUE(recognizer.forget(memory, taken_id));
  EXPECT_EQ(memory.objects.size(), 3u);
  EXPECT_EQ(memory.points_world.size(), memory.labels.size());
  // Brute force: the points kept are exactly those farther than the near distance from the
  // taken washer's posed model.
  const auto& model = washers.database().model_points();
  const Pose T_taken = nearest(first.objects, taken)->detection.T_world_object;
  std::size_t expected = 0;
  for (const auto& p : first.memory.points_world)
    expected += std::none_of(model.begin(), model.end(), [&](const Eigen::Vector3f& q) {
      return (p.cast<double>() - T_taken * q.cast<double>()).norm() <= recognizer.params().merge.min_distance;
    });
  EXPECT_EQ(memory.points_world.size(), expected);
  EXPECT_LT(memory.points_world.size(), first.memory.points_world.size());

  const auto next = recognizer.recognize(after, cell().sensor.T_world_camera, memory);
  EXPECT_EQ(near_taken(next.objects), 0);
  EXPECT_EQ(next.objects.size(), 3u);
  for (const auto& T : truth) EXPECT_TRUE(nearest(next.objects, T)->reused);
}

// The cell without its robot: recognition and state alone.
binpick::pipeline::Cell cell_without_robot() {
  auto c = cell();
  c.robot.reset();
  return c;
}

TEST(StepState, RoundTripAndBadStatesAreErrors) {
  binpick::test::TempDir dir;
  EXPECT_FALSE(binpick::pipeline::load_step_state(dir.path()).has_value());
  binpick::pipeline::Picker picker(cell_without_robot(), estimator().database());
  const auto truth = flat_brackets({{-0.12, -0.07, 0.3}, {0.1, -0.08, 1.2}});
  const auto points = render(truth, 1);
  const auto first = picker.step(points, cell().sensor.T_world_camera);
  EXPECT_EQ(first.step, 0);
  EXPECT_FALSE(first.grasp || first.next_view) << "no robot, no grasp or view";
  EXPECT_FALSE(binpick::pipeline::load_step_state(dir.path()).has_value());  // the caller saves it
  picker.save(dir.path());
  const auto loaded = binpick::pipeline::load_step_state(dir.path());
  ASSERT_TRUE(loaded.has_value());
  EXPECT_EQ(loaded->steps, 1);
  EXPECT_EQ(loaded->memory.points_world, first.recognition.memory.points_world);
  EXPECT_EQ(loaded->memory.labels, first.recognition.memory.labels);
  EXPECT_EQ(loaded->memory.coverage.measured, first.recognition.memory.coverage.measured);
  EXPECT_GT(std::count(loaded->memory.coverage.measured.begin(), loaded->memory.coverage.measured.end(), 1), 10000);
  EXPECT_EQ(loaded->occupancy, picker.occupancy().to_bytes());
  ASSERT_EQ(loaded->memory.objects.size(), first.recognition.objects.size());
  for (std::size_t i = 0; i < loaded->memory.objects.size(); ++i)
    EXPECT_TRUE(loaded->memory.objects[i].detection.T_world_object.isApprox(first.recognition.objects[i].detection.T_world_object, 1e-12));
  {  // alternatives and pose_sigma survive too
    binpick::test::TempDir other;
    auto state = picker.state();
    ASSERT_GE(state.memory.objects.size(), 2u);
    state.memory.objects[0].detection.alternatives.clear();
    state.memory.objects[1].detection.alternatives = {binpick::Pose::Identity(), state.memory.objects[1].detection.T_world_object.inverse()};
    state.memory.objects[1].detection.pose_sigma = 0.0042;
    binpick::pipeline::save_step_state(state, other.path());
    const auto back = binpick::pipeline::load_step_state(other.path());
    ASSERT_TRUE(back.has_value());
    EXPECT_TRUE(back->memory.objects[0].detection.alternatives.empty());
    ASSERT_EQ(back->memory.objects[1].detection.alternatives.size(), 2u);
    EXPECT_TRUE(back->memory.objects[1].detection.alternatives[1].isApprox(state.memory.objects[1].detection.alternatives[1], 1e-12));
    EXPECT_EQ(back->memory.objects[1].detection.pose_sigma, 0.0042);
  }
  binpick::pipeline::Picker again(cell_without_robot(), estimator().database());
  again.load(dir.path());
  const auto second = again.step(points, cell().sensor.T_world_camera);
  EXPECT_EQ(second.step, 1);
  EXPECT_TRUE(second.incremental);
  EXPECT_EQ(again.steps(), 2);
  again.reset();
  EXPECT_EQ(again.step(points, cell().sensor.T_world_camera).step, 0);
  EXPECT_THROW(again.step(points, cell().sensor.T_world_camera, {999}), binpick::InputError);
  EXPECT_EQ(again.steps(), 1) << "a bad picked id leaves the state as it was";
  // The sensor pose history keeps the latest kSensorPoseHistory poses, however many steps.
  {
    binpick::test::TempDir long_run;
    auto state = picker.state();
    state.steps = static_cast<int>(binpick::pipeline::kSensorPoseHistory);
    state.sensor_poses.assign(binpick::pipeline::kSensorPoseHistory, binpick::Pose::Identity());
    binpick::pipeline::save_step_state(state, long_run.path());
    binpick::pipeline::Picker resumed(cell_without_robot(), estimator().database());
    resumed.load(long_run.path());
    const auto next = resumed.step(points, cell().sensor.T_world_camera);
    const auto after = resumed.state();
    EXPECT_EQ(after.steps, static_cast<int>(binpick::pipeline::kSensorPoseHistory) + 1);
    ASSERT_EQ(after.sensor_poses.size(), binpick::pipeline::kSensorPoseHistory);
    EXPECT_TRUE(after.sensor_poses.back().isApprox(next.T_world_camera, 1e-12));
    EXPECT_TRUE(after.sensor_poses.front().isApprox(binpick::Pose::Identity(), 1e-12));
  }

  // A flipped byte (checksum), a truncated file, another file, another version.
  const auto path = binpick::pipeline::step_state_path(dir.path());
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto write = [&path](const std::string& b) { std::ofstream(path, std::ios::binary) << b; };
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x5a;
  write(flipped);
  EXPECT_THROW(binpick::pipeline::load_step_state(dir.path()), binpick::InputError);
  write(bytes.substr(0, bytes.size() - 9));
  EXPECT_THROW(binpick::pipeline::load_step_state(dir.path()), binpick::InputError);
  write("not a state");
  EXPECT_THROW(binpick::pipeline::load_step_state(dir.path()), binpick::InputError);
  std::string other_version = bytes;
  other_version[8] = 9;
  write(other_version);
  EXPECT_THROW(binpick::pipeline::load_step_state(dir.path()), binpick::InputError);
  // A state made with another object's view database.
  write(bytes);
  bp::ViewDatabaseParams params;
  params.intrinsics = cell().sensor.camera.intrinsics;
  binpick::pipeline::Picker bolts(cell_without_robot(), bp::ViewDatabase::from_mesh(bg::make_part("hex_bolt").mesh, params));
  EXPECT_THROW(bolts.load(dir.path()), binpick::InputError);
  // ... or another occupancy resolution.
  auto coarse = cell_without_robot();
  coarse.occupancy.resolution *= 2;
  binpick::pipeline::Picker other_map(coarse, estimator().database());
  EXPECT_THROW(other_map.load(dir.path()), binpick::InputError);
  EXPECT_EQ(other_map.steps(), 0) << "a state not loaded leaves the Picker as it was";
}

TEST(ObjectIdentity, TheSameObjectHashesAlikeAnotherScaleOrSymmetryNot) {
  const auto bracket = binpick::io::load_object_model(cell().object, cell().limits);
  EXPECT_EQ(bg::identity_of(bracket).hash, bg::identity_of(binpick::io::load_object_model(cell().object, cell().limits)).hash);
  EXPECT_EQ(bg::identity_of(bracket).name, "l_bracket");
  auto scaled = bracket;
  for (auto& v : scaled.mesh.vertices) v *= 1.001;  // a 4 cm bracket 40 micrometres larger
  EXPECT_NE(bg::identity_of(scaled).hash, bg::identity_of(bracket).hash);
  auto turned = bracket;  // declared symmetric under a half turn about z (object.symmetries)
  turned.symmetries.discrete.push_back(Pose(Eigen::AngleAxisd(M_PI, binpick::Vec3::UnitZ())));
  EXPECT_NE(bg::identity_of(turned).hash, bg::identity_of(bracket).hash);
  auto nut = cell().object;
  nut.part = "hex_nut";
  EXPECT_NE(bg::identity_of(binpick::io::load_object_model(nut, cell().limits)).hash, bg::identity_of(bracket).hash);
}

TEST(Picker, ViewsAndStatesOfAnotherObjectOrBinAreRefused) {
  const auto cell_a = cell_without_robot();
  bp::ViewDatabaseParams params;
  params.intrinsics = cell_a.sensor.camera.intrinsics;
  const auto views = bp::ViewDatabase::from_object(binpick::io::load_object_model(cell_a.object, cell_a.limits), params);
  auto cell_b = cell_a;
  cell_b.object.part = "hex_nut";
  try {
    binpick::pipeline::Picker wrong(cell_b, views);
    ADD_FAILURE() << "views of an L-bracket taken for a hex nut";
  } catch (const binpick::InputError& e) {
    EXPECT_EQ(e.field(), "object");
    EXPECT_NE(e.problem().find("hex_nut"), std::string::npos) << e.what();
    EXPECT_NE(e.problem().find("l_bracket"), std::string::npos) << e.what();
  }
  // A state saved by one picker, loaded by a picker of another object or another bin.
  binpick::test::TempDir dir;
  binpick::pipeline::Picker picker(cell_a, views);
  picker.step(render(flat_brackets({{-0.12, -0.07, 0.3}}), 1), cell_a.sensor.T_world_camera);
  picker.save(dir.path());
  const auto loaded = binpick::pipeline::load_step_state(dir.path());
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->object.hash, views.object().hash);
  EXPECT_EQ(loaded->object.name, "l_bracket");
  EXPECT_TRUE(loaded->T_world_bin.isApprox(cell_a.bin.T_world_bin));
  EXPECT_EQ(loaded->bin_size, cell_a.bin.inner_size);
  binpick::pipeline::Picker(cell_a, views).load(dir.path());  // its own cell: fine
  const auto field_of_load = [&](const binpick::pipeline::Cell& c, const std::filesystem::path& state) {
    try {
      binpick::pipeline::Picker(c, views).load(state);
    } catch (const binpick::InputError& e) {
      EXPECT_NE(e.problem().find("--reset"), std::string::npos) << e.what();
      return e.field();
    }
    return std::string("accepted");
  };
  auto cell_moved = cell_a;
  cell_moved.bin.T_world_bin.translation().x() += 0.01;
  EXPECT_EQ(field_of_load(cell_moved, dir.path()), "bin");
  auto cell_larger = cell_a;
  cell_larger.bin.inner_size.y() += 0.01;
  EXPECT_EQ(field_of_load(cell_larger, dir.path()), "bin");
  binpick::test::TempDir other;
  auto state = picker.state();
  state.object.hash ^= 1;
  binpick::pipeline::save_step_state(state, other.path());
  EXPECT_EQ(field_of_load(cell_a, other.path()), "object");
}

TEST(Picker, ChecksItsInputAndWarnsWhatItWentOnWith) {
  binpick::pipeline::Picker picker(cell_without_robot(), estimator().database());
  const auto points = render(flat_brackets({{-0.12, -0.07, 0.3}}), 1);
  const Pose T = cell().sensor.T_world_camera;
  // A clean capture: no warning; the points in the bin counted as a brute force does.
  const auto clean = picker.step(points, T);
  EXPECT_TRUE(clean.warnings.empty()) << clean.warnings.front();
  int in_bin = 0;
  for (const auto& p : points) in_bin += p.allFinite() && cell().bin.contains(T * p.cast<double>(), 0.01);
  EXPECT_EQ(clean.points_in_bin, in_bin);
  EXPECT_GT(in_bin, 50000);
  picker.reset();
  // Millimetres: refused, the state untouched.
  std::vector<Eigen::Vector3f> millimetres = points;
  for (auto& p : millimetres) p *= 1000.0f;
  try {
    picker.step(millimetres, T);
    ADD_FAILURE() << "a capture in millimetres was taken";
  } catch (const binpick::InputError& e) {
    EXPECT_EQ(e.field(), "points_camera");
    EXPECT_NE(e.problem().find("millimetres"), std::string::npos) << e.what();
  }
  EXPECT_EQ(picker.steps(), 0);
  // A controller's float32 pose: taken, re-orthonormalized, the correction told.
  Pose rounded = T;
  rounded.matrix() = T.matrix().cast<float>().cast<double>();
  rounded.matrix()(0, 1) += 1.7e-6;
  const auto from_float = picker.step(points, rounded);
  ASSERT_EQ(from_float.warnings.size(), 1u);
  EXPECT_NE(from_float.warnings[0].find("T_world_camera: re-orthonormalized"), std::string::npos) << from_float.warnings[0];
  EXPECT_LT((from_float.T_world_camera.linear().transpose() * from_float.T_world_camera.linear() - binpick::Mat3::Identity()).norm(), 1e-12);
  picker.reset();
  // A scaled pose: refused with its deviation.
  Pose scaled = T;
  scaled.matrix().topLeftCorner<3, 3>() *= 1.01;
  try {
    picker.step(points, scaled);
    ADD_FAILURE() << "a scaled pose was taken";
  } catch (const binpick::InputError& e) {
    EXPECT_EQ(e.field(), "T_world_camera");
    EXPECT_NE(e.problem().find("0.035 from orthonormal"), std::string::npos) << e.what();  // ||(1.01^2 - 1) I|| = 0.0201 sqrt 3
  }
  // Half the capture (another sensor's, or cropped), and a camera pose that looks past the bin.
  const std::vector<Eigen::Vector3f> half(points.begin(), points.begin() + static_cast<std::ptrdiff_t>(points.size() / 2));
  const auto cropped = picker.step(half, T);
  ASSERT_EQ(cropped.warnings.size(), 1u);
  EXPECT_NE(cropped.warnings[0].find("points_camera: " + std::to_string(half.size()) + " points, the cell's sensor gives 640 x 480"),
            std::string::npos)
      << cropped.warnings[0];
  picker.reset();
  Pose away = T;
  away.translation().x() += 2.0;
  const auto past = picker.step(points, away);
  EXPECT_EQ(past.points_in_bin, 0);
  ASSERT_EQ(past.warnings.size(), 1u);
  EXPECT_NE(past.warnings[0].find("no point lies in the bin"), std::string::npos) << past.warnings[0];
  const auto report = nlohmann::json::parse(binpick::pipeline::step_report(past));
  EXPECT_EQ(report["points_in_bin"], 0);
  EXPECT_EQ(report["warnings"], nlohmann::json(past.warnings));
}

TEST(Picker, AStepGraspsARecognizedObjectAndResumesTheSameFromAStateFolder) {
  // Three flat L-brackets: the first step finds them (simulator's poses), chooses a grasp on
  // one and a next view; the second step, after that object is taken, is the same whether the
  // Picker kept its state in memory or a new Picker loaded it from a folder.
  const auto truth = flat_brackets({{-0.12, -0.07, 0.3}, {0.1, -0.08, 1.2}, {0.02, 0.09, 2.4}});
  binpick::pipeline::Picker kept(cell(), estimator().database());
  const auto first = kept.step(render(truth, 1), cell().sensor.T_world_camera);
  ASSERT_EQ(first.recognition.objects.size(), truth.size());
  for (const auto& T : truth)
    EXPECT_LT((nearest(first.recognition.objects, T)->detection.T_world_object.translation() - T.translation()).norm(), 0.005);
  ASSERT_TRUE(first.grasp && first.grasp->found());
  ASSERT_TRUE(first.next_view && first.next_view->plan.found());
  const auto& view = first.next_view->plan.candidates[static_cast<std::size_t>(first.next_view->plan.best)];
  EXPECT_EQ(first.joint_names.size(), static_cast<std::size_t>(view.q.size()));
  const int taken = first.grasp->candidates.front().object_id;
  std::vector<Pose> left;
  for (const auto& o : first.recognition.objects)
    if (o.id != taken)
      left.push_back(*std::min_element(truth.begin(), truth.end(), [&](const Pose& a, const Pose& b) {
        return (a.translation() - o.detection.T_world_object.translation()).norm() <
               (b.translation() - o.detection.T_world_object.translation()).norm();
      }));
  ASSERT_EQ(left.size(), 2u);
  binpick::test::TempDir dir;
  kept.save(dir.path());
  binpick::pipeline::Picker resumed(cell(), estimator().database());
  resumed.load(dir.path());
  const auto after = render(left, 2);
  const auto a = kept.step(after, cell().sensor.T_world_camera, {taken});
  const auto b = resumed.step(after, cell().sensor.T_world_camera, {taken});
  ASSERT_EQ(a.recognition.objects.size(), 2u);
  ASSERT_EQ(b.recognition.objects.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(a.recognition.objects[i].id, b.recognition.objects[i].id);
    EXPECT_TRUE(a.recognition.objects[i].reused) << "the objects that stayed keep their poses";
    EXPECT_TRUE(a.recognition.objects[i].detection.T_world_object.isApprox(b.recognition.objects[i].detection.T_world_object, 1e-12));
  }
  ASSERT_TRUE(a.grasp->found() && b.grasp->found());
  EXPECT_EQ(a.grasp->candidates.front().object_id, b.grasp->candidates.front().object_id);
  EXPECT_TRUE(a.grasp->candidates.front().T_world_tool.isApprox(b.grasp->candidates.front().T_world_tool, 1e-12));
  ASSERT_TRUE(a.next_view->plan.found() && b.next_view->plan.found());
  EXPECT_EQ(a.next_view->plan.best, b.next_view->plan.best);
  EXPECT_EQ(kept.state().occupancy, resumed.state().occupancy);
}

// The step picture (issue 42, item 10): the capture's resolution, a legend band below, and
// the step's decisions where they lie: the grasp's pads over the grasped object, the next
// view's marker, each detection's outline (the colours of src/pipeline/step_picture.cpp).
TEST(Picker, ThePictureShowsTheStepAtTheCapturesResolution) {
  const auto truth = flat_brackets({{-0.12, -0.07, 0.3}, {0.1, -0.08, 1.2}, {0.02, 0.09, 2.4}});
  binpick::pipeline::Picker picker(cell(), estimator().database());
  const auto step = picker.step(render(truth, 1), cell().sensor.T_world_camera);
  ASSERT_TRUE(step.grasp && step.grasp->found());
  ASSERT_TRUE(step.next_view && step.next_view->plan.found());
  binpick::test::TempDir dir;
  picker.save_picture(step, dir.path() / "step.png");
  const cv::Mat image = cv::imread((dir.path() / "step.png").string(), cv::IMREAD_COLOR);
  const auto& intrinsics = cell().sensor.camera.intrinsics;
  ASSERT_EQ(image.cols, intrinsics.width);
  ASSERT_GT(image.rows, intrinsics.height + 60) << "a legend band below the view";
  // Where the picture puts a world point: the bin's inner rectangle and 2 cm around it fitted
  // into the view, x right and y up (the analytic reference).
  const auto& bin = cell().bin;
  const double scale = std::min(intrinsics.width / (bin.inner_size.x() + 0.04), intrinsics.height / (bin.inner_size.y() + 0.04));
  const auto expected = [&](const binpick::Vec3& p_world) {
    const binpick::Vec3 q = bin.T_world_bin.inverse() * p_world;
    return cv::Point2d(intrinsics.width / 2.0 + q.x() * scale, intrinsics.height / 2.0 - q.y() * scale);
  };
  // The pixels of one colour in the view (within 45 of it, summed over B, G, R: lines are
  // anti-aliased), and their centroid.
  const auto near = [](const cv::Vec3b& a, const cv::Vec3b& b) {
    return std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]) < 45;
  };
  const auto of_colour = [&](const cv::Vec3b& bgr, cv::Point2d* centroid) {
    int n = 0;
    cv::Point2d sum(0, 0);
    for (int r = 0; r < intrinsics.height; ++r)
      for (int c = 0; c < image.cols; ++c)
        if (near(image.at<cv::Vec3b>(r, c), bgr)) ++n, sum += cv::Point2d(c, r);
    if (centroid && n) *centroid = sum / n;
    return n;
  };
  cv::Point2d pads;
  EXPECT_GT(of_colour({255, 230, 0}, &pads), 40);
  EXPECT_LT(cv::norm(pads - expected(step.grasp->candidates.front().T_world_tool.translation())), 0.03 * scale)
      << "the pads lie around the tool's origin";
  EXPECT_GT(of_colour({0, 220, 255}, nullptr), 100) << "the estimated objects' outlines and labels";
  const auto& view = step.next_view->plan.candidates[static_cast<std::size_t>(step.next_view->plan.best)];
  const cv::Point2d marker = expected(view.T_world_camera.translation());
  cv::Point2d drawn;
  ASSERT_GT(of_colour({255, 160, 90}, &drawn), 20) << "the next view's marker or arrow";
  if (marker.x >= 0 && marker.y >= 0 && marker.x < image.cols && marker.y < intrinsics.height) {
    EXPECT_LT(cv::norm(drawn - marker), 80) << "the marker and its label by the camera's position";
  }
  // The legend band holds a swatch of each colour.
  const cv::Mat band = image.rowRange(intrinsics.height, image.rows);
  for (const cv::Vec3b& bgr : {cv::Vec3b(60, 60, 230), cv::Vec3b(60, 190, 60), cv::Vec3b(0, 220, 255), cv::Vec3b(255, 80, 255),
                              cv::Vec3b(255, 230, 0), cv::Vec3b(0, 150, 255), cv::Vec3b(255, 160, 90)}) {
    int n = 0;
    for (int r = 0; r < band.rows; ++r)
      for (int c = 0; c < band.cols; ++c) n += near(band.at<cv::Vec3b>(r, c), bgr);
    EXPECT_GT(n, 10) << "legend swatch " << bgr;
  }
}

TEST(Picker, AFailedGraspIsNotRetriedAndThreeFailuresGiveTheObjectUp) {
  // One L-bracket, the same capture at every step: its pose is reused, so a grasp reported
  // failed is not chosen again; after two failures it is due for another view (once), after
  // three it is left out. A held pick forgets it and clears it from the occupancy map.
  const auto truth = flat_brackets({{-0.12, -0.07, 0.3}});
  const auto points = render(truth, 3);
  binpick::pipeline::Picker picker(cell(), estimator().database());
  std::vector<std::pair<int, int>> tried;
  for (int failure = 0; failure < 3; ++failure) {
    const auto before = std::chrono::steady_clock::now();
    const auto r = picker.step(points, cell().sensor.T_world_camera);
    // The step's total is the whole step: its phases within it, it within the caller's clock.
    const double outside = std::chrono::duration<double>(std::chrono::steady_clock::now() - before).count();
    EXPECT_LE(r.recognition_seconds + r.map_seconds + r.selection_seconds + r.drag_seconds + r.view_seconds, r.total_seconds);
    EXPECT_LE(r.total_seconds, outside);
    EXPECT_GT(r.map_seconds, 0);
    EXPECT_GT(r.view_seconds, 0);
    const auto timings = nlohmann::json::parse(binpick::pipeline::step_report(r))["timings_s"];
    for (const char* phase : {"recognition", "map_update", "grasp_choice", "drag_planning", "next_view", "total"})
      EXPECT_TRUE(timings.contains(phase)) << phase;
    EXPECT_EQ(timings["total"].get<double>(), r.total_seconds);
    ASSERT_EQ(r.recognition.objects.size(), 1u);
    EXPECT_EQ(r.given_up, 0);
    EXPECT_EQ(picker.review_due(r), failure == 2) << "after the second failure, once";
    EXPECT_FALSE(picker.review_due(r));
    ASSERT_TRUE(r.grasp->found()) << "failure " << failure;
    const auto& chosen = r.grasp->candidates.front();
    const std::pair<int, int> pick{chosen.object_id, chosen.grasp};
    EXPECT_EQ(std::count(tried.begin(), tried.end(), pick), 0) << "a failed grasp chosen again";
    tried.push_back(pick);
    picker.report_pick(r, false);
    EXPECT_THROW(picker.report_pick(r, false), binpick::InputError) << "the same pick told twice";
  }
  const auto given_up = picker.step(points, cell().sensor.T_world_camera);
  EXPECT_EQ(given_up.given_up, 1);
  EXPECT_FALSE(given_up.grasp->found());
  // A fresh Picker picks it, and a held pick forgets it.
  binpick::pipeline::Picker other(cell(), estimator().database());
  const auto r = other.step(points, cell().sensor.T_world_camera);
  ASSERT_TRUE(r.grasp->found());
  const auto occupied = other.occupancy().occupied_cells().size();
  other.report_pick(r, true);
  EXPECT_TRUE(other.state().memory.objects.empty());
  EXPECT_LT(other.occupancy().occupied_cells().size(), occupied);
  EXPECT_THROW(other.report_drag(r, 0.0), binpick::InputError) << "the step planned no drag";
  // Told held, its id among the next step's picked is no contradiction; an unknown id still is.
  EXPECT_THROW(other.step(points, cell().sensor.T_world_camera, {r.grasp->candidates.front().object_id, 999}), binpick::InputError);
  const auto next = other.step(points, cell().sensor.T_world_camera, {r.grasp->candidates.front().object_id});
  ASSERT_TRUE(next.grasp->found());
  // A stale result (the step before) is refused: its grasp is not the last step's.
  other.report_pick(next, false);
  const auto after = other.step(points, cell().sensor.T_world_camera);
  ASSERT_TRUE(after.grasp->found());
  const auto pick_of = [](const auto& step) {
    return std::make_pair(step.grasp->candidates.front().object_id, step.grasp->candidates.front().grasp);
  };
  ASSERT_NE(pick_of(after), pick_of(next)) << "a failed grasp is not chosen again";
  try {
    other.report_pick(next, false);
    ADD_FAILURE() << "a stale result was taken";
  } catch (const binpick::InputError& e) {
    EXPECT_NE(e.problem().find("is not the last step's"), std::string::npos) << e.what();
  }
  // A state that must exist, and does not.
  binpick::test::TempDir empty;
  EXPECT_THROW(other.load(empty.path(), true), binpick::InputError);
  other.load(empty.path());  // a fresh start
  EXPECT_EQ(other.steps(), 0);
}

TEST(Picker, WhatThePicksToldSurvivesTheStateFolder) {
  // As above, but each step in a Picker of its own, loaded from the state folder the last one
  // saved, and each failure told through report_last_pick() as `binpick step --last-pick`
  // does: a failed grasp is still not chosen again, the review still comes once after the
  // second failure, and the third still gives the object up.
  const auto truth = flat_brackets({{-0.12, -0.07, 0.3}});
  const auto points = render(truth, 3);
  binpick::test::TempDir dir;
  const auto picker_from_folder = [&] {
    binpick::pipeline::Picker p(cell(), estimator().database());
    p.load(dir.path());
    return p;
  };
  std::vector<std::pair<int, int>> tried;
  for (int failure = 0; failure < 3; ++failure) {
    auto picker = picker_from_folder();
    if (failure > 0) picker.report_last_pick(false);
    EXPECT_THROW(picker.report_last_pick(false), binpick::InputError) << "reported twice";
    const auto r = picker.step(points, cell().sensor.T_world_camera);
    EXPECT_EQ(picker.review_due(r), failure == 2) << "after the second failure, once";
    ASSERT_TRUE(r.grasp->found()) << "failure " << failure;
    const auto& chosen = r.grasp->candidates.front();
    const std::pair<int, int> pick{chosen.object_id, chosen.grasp};
    EXPECT_EQ(std::count(tried.begin(), tried.end(), pick), 0) << "a failed grasp chosen again";
    tried.push_back(pick);
    EXPECT_EQ(picker.state().picks.last_grasp, chosen.grasp);
    picker.save(dir.path());
  }
  auto picker = picker_from_folder();
  picker.report_last_pick(false);
  const auto saved = picker.state().picks;
  ASSERT_EQ(saved.failure_sites.size(), 1u);
  EXPECT_EQ(saved.failure_sites[0].picks, 3);
  EXPECT_TRUE(saved.failure_sites[0].reviewed);
  EXPECT_EQ(saved.failed, tried);
  const auto given_up = picker.step(points, cell().sensor.T_world_camera);
  EXPECT_EQ(given_up.given_up, 1);
  EXPECT_FALSE(given_up.grasp->found());
  EXPECT_THROW(picker.report_last_pick(true), binpick::InputError) << "the step chose no grasp";
}

// The second capture is taken from a camera whose given pose is 6 mm and 0.6 degrees off: the
// registration recovers the error and every pose is reused where it was.
TEST(IncrementalRecognizer, CorrectsAnOffSensorPose) {
  const bp::IncrementalRecognizer recognizer(estimator(), cell().bin);
  const auto truth = flat_brackets({{-0.1, -0.07, 1.2}, {0.1, -0.08, 1.2}, {-0.11, 0.07, -0.8}, {0.11, 0.07, -0.8}});
  const auto first = recognizer.recognize(render(truth, 1), cell().sensor.T_world_camera, {});
  ASSERT_EQ(first.objects.size(), 4u);
  Pose error = Pose::Identity();
  error.rotate(Eigen::AngleAxisd(0.6 * M_PI / 180, Vec3(0.3, 1, 0.2).normalized()));
  error.pretranslate(Vec3(0.004, -0.003, 0.003));
  // The camera really is at T_world_camera; it is told error^-1 * T_world_camera.
  const Pose told = error.inverse() * cell().sensor.T_world_camera;
  const auto second = recognizer.recognize(render(truth, 2), told, first.memory);
  EXPECT_LT((second.correction.translation() - error.translation()).norm(), 0.0015);
  EXPECT_LT(Eigen::AngleAxisd(second.correction.linear() * error.linear().transpose()).angle() * 180 / M_PI, 0.2);
  for (const auto& c : second.merged.segments) EXPECT_TRUE(c.merged) << "segment " << c.segment;
  ASSERT_EQ(second.objects.size(), 4u);
  for (const auto& o : second.objects) EXPECT_TRUE(o.reused);
  // Without the correction the same capture changes every segment.
  bp::IncrementalParams off;
  off.registration.enabled = false;
  const auto uncorrected = bp::IncrementalRecognizer(estimator(), cell().bin, off).recognize(render(truth, 2), told, first.memory);
  int merged = 0;
  for (const auto& c : uncorrected.merged.segments) merged += c.merged;
  EXPECT_LT(merged, 4);
}

// A static real scene (three Kinect frames ~0.25 s apart, the sensor moving ~7 mm and 0.5
// degrees between them): after registration at least 90 % of the first frame's segments away
// from the image border are classified unchanged by Algorithm 1 with the default parameters
// against both later frames (measured 18 and 19 of 20; without registration 12 and 5).
TEST(RealScan, StaticSceneSegmentsAreMerged) {
  BINPICK_REQUIRE_REAL_DATA("pcl/grabber_sequences");
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(external_path)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 3u);
  std::vector<std::vector<Eigen::Vector3f>> frames;
  for (const auto& f : files) {
    frames.push_back(binpick::io::load_capture(f).points);
  }
  // The dominant plane (PCL RANSAC) of the first frame as the "bin bottom", a large region over it.
  const auto plane = binpick::test::dominant_plane(frames[0]);
  ASSERT_TRUE(plane.found);
  const bg::Bin region = binpick::test::region_on(plane, plane.inlier_centroid, Vec3(4.0, 4.0, 1.5));

  bp::SegmentationParams sp;
  sp.plane_distance = 0.01;  // real sensor noise on the plane
  sp.wall_margin = 0.0;
  const auto previous = bp::extract_object_points(frames[0], region, sp).points;
  std::vector<int> labels;
  const auto segments = bp::cluster_object_points(previous, sp, nullptr, &labels);
  ASSERT_GE(segments.size(), 2u);
  // Segments that reach the image border gain and lose surface as the sensor moves (parallax):
  // every interior segment must be merged, 90 % of the border ones. Kinect intrinsics
  // (fx = fy = 525, 640 x 480).
  std::vector<bool> at_border(segments.size(), false);
  for (const auto& sg : segments)
    for (const auto& p : sg.points) {
      const double u = 525.0 * p.x() / p.z() + 319.5, v = 525.0 * p.y() / p.z() + 239.5;
      if (u < 25 || v < 25 || u > 640 - 25 || v > 480 - 25) at_border[static_cast<std::size_t>(sg.id)] = true;
    }
  const auto interior = std::count(at_border.begin(), at_border.end(), false);
  ASSERT_GE(interior, 10) << "of " << segments.size() << " segments";
  const auto previous_view = bp::ViewCoverage::of_capture(frames[0], Pose::Identity());
  for (std::size_t k = 1; k < frames.size(); ++k) {
    auto current = bp::extract_object_points(frames[k], region, sp).points;
    const Pose correction = bp::register_to_previous(previous, current, bp::RegistrationParams{});
    EXPECT_GT(correction.translation().norm(), 0.002) << "the frames are not aligned as recorded";
    for (auto& p : current) p = correction.cast<float>() * p;
    const auto merged = bp::merge_unchanged_segments(previous, labels, current, bp::MergeParams{}, Eigen::Vector3f::Zero(),
                                                     &previous_view);
    // Against the frame as recorded (uncorrected): the registration is what makes them unchanged.
    const auto raw = bp::merge_unchanged_segments(previous, labels, bp::extract_object_points(frames[k], region, sp).points,
                                                  bp::MergeParams{}, Eigen::Vector3f::Zero(), &previous_view);
    int merged_interior = 0, raw_interior = 0, merged_border = 0;
    for (std::size_t t = 0; t < segments.size(); ++t) {
      if (at_border[t]) {
        merged_border += merged.segments[t].merged;
        continue;
      }
      merged_interior += merged.segments[t].merged;
      raw_interior += raw.segments[t].merged;
    }
    std::printf("frame %zu: %d of %d interior, %d of %d border segments merged (%d interior without registration)\n", k,
                merged_interior, static_cast<int>(interior), merged_border, static_cast<int>(segments.size() - interior), raw_interior);
    EXPECT_EQ(merged_interior, interior) << "frame " << k;
    EXPECT_GE(merged_border, 0.9 * static_cast<double>(segments.size() - interior)) << "frame " << k;
    EXPECT_GT(merged_interior, raw_interior) << "frame " << k;
  }
}
