// Recorded sequences from the simulated cell: files, ground truth consistent with the clouds,
// reproducibility, and outputs that are never left half-written.
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>

#include <gtest/gtest.h>

#include "binpick/error.hpp"
#include "binpick/eval/sequence_evaluation.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/harness/sequence.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace bio = binpick::io;
namespace bh = binpick::harness;
using binpick::Vec3;

namespace {

// Distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

double mesh_distance(const binpick::geometry::TriangleMesh& mesh, const Vec3& p) {
  double best = 1e9;
  for (const auto& t : mesh.triangles)
    best = std::min(best, point_triangle_distance(p, mesh.vertices[t[0]], mesh.vertices[t[1]], mesh.vertices[t[2]]));
  return best;
}

bh::SequenceParams small_params(bool noise) {
  bh::SequenceParams p;
  p.count = 6;
  p.picks = 2;
  p.seed = 7;
  p.noise = noise;
  return p;
}

const std::filesystem::path kDefaultCell = binpick::test::kDataDir / "cells" / "default.yaml";

}  // namespace

TEST(Sequence, GroundTruthIsConsistentWithTheClouds) {
  const binpick::test::TempDir dir;
  const auto cell = binpick::pipeline::read_cell(kDefaultCell);
  const auto out = dir.path() / "seq";
  const auto result = bh::simulate_sequence(cell, small_params(false), out);
  EXPECT_EQ(result.frames, 3);
  const auto info = bio::load_sequence_info(out / "sequence.json");
  ASSERT_EQ(info.frames.size(), 3u);
  EXPECT_EQ(info.count, 6);
  EXPECT_FALSE(info.noise);
  const auto model = bio::load_object_model(cell.object);
  EXPECT_NEAR(info.object_diameter, model.diameter(), 1e-9);
  // The sequence's own cell and mesh describe the same object.
  const auto copy = binpick::pipeline::read_cell(out / info.cell);
  EXPECT_NEAR(bio::load_object_model(copy.object).mesh.volume(), model.mesh.volume(), 1e-9);

  for (int k = 0; k < 3; ++k) {
    const auto truth = bio::load_frame_truth(out / info.frames[static_cast<std::size_t>(k)]);
    EXPECT_EQ(truth.frame, k);
    ASSERT_EQ(truth.objects.size(), static_cast<std::size_t>(6 - k)) << "frame k is captured after k picks";
    EXPECT_EQ(truth.picked_before.has_value(), k > 0);
    for (const auto& o : truth.objects) {
      if (truth.picked_before) {
        EXPECT_NE(o.id, *truth.picked_before);
      }
      EXPECT_GE(o.visible_fraction, 0.0);
      EXPECT_LE(o.visible_fraction, 1.0);
    }
    const auto capture = bio::load_capture(out / truth.cloud);
    EXPECT_TRUE(capture.T_world_camera.isApprox(truth.T_world_camera, 1e-6));
    int w = 0, h = 0;
    const auto labels = bio::load_labels(out / truth.labels, &w, &h);
    ASSERT_EQ(labels.size(), capture.points.size());
    for (const auto& o : truth.objects) {
      const binpick::Pose T_object_camera = o.T_world_object.inverse() * truth.T_world_camera;
      int count = 0;
      double worst = 0.0;
      for (std::size_t i = 0; i < labels.size(); ++i) {
        if (labels[i] != o.id) continue;
        ++count;
        worst = std::max(worst, mesh_distance(model.mesh, T_object_camera * capture.points[i].cast<double>()));
      }
      EXPECT_EQ(count, o.visible_pixels) << "object " << o.id;
      EXPECT_LT(worst, 0.001) << "object " << o.id << " in frame " << k;
    }
  }
}

TEST(Sequence, SameSeedSameFramesForAnyThreadCount) {
  const binpick::test::TempDir dir;
  const auto cell = binpick::pipeline::read_cell(kDefaultCell);
  auto p = small_params(true);
  p.picks = 1;
  p.num_threads = 1;
  bh::simulate_sequence(cell, p, dir.path() / "a");
  p.num_threads = 2;
  bh::simulate_sequence(cell, p, dir.path() / "b");
  for (const char* frame : {"frame_000.pcd", "frame_001.pcd"}) {
    const auto a = bio::load_capture(dir.path() / "a" / frame), b = bio::load_capture(dir.path() / "b" / frame);
    ASSERT_EQ(a.points.size(), b.points.size());
    for (std::size_t i = 0; i < a.points.size(); ++i) {
      if (std::isnan(a.points[i].z())) {
        ASSERT_TRUE(std::isnan(b.points[i].z()));
      } else {
        ASSERT_EQ(a.points[i], b.points[i]);
      }
    }
  }
}

TEST(Sequence, RepeatedCapturesShowTheSamePileWithFreshNoise) {
  const binpick::test::TempDir dir;
  const auto cell = binpick::pipeline::read_cell(kDefaultCell);
  auto p = small_params(true);
  p.picks = 1;
  p.captures = 2;
  const auto out = dir.path() / "seq";
  EXPECT_EQ(bh::simulate_sequence(cell, p, out).frames, 4);
  const auto info = bio::load_sequence_info(out / "sequence.json");
  ASSERT_EQ(info.frames.size(), 4u);
  std::vector<bio::FrameTruth> truth;
  for (const auto& f : info.frames) truth.push_back(bio::load_frame_truth(out / f));
  // Frames 0, 1: the dropped pile; frames 2, 3: after the one pick, which only frame 2 reports.
  for (int k : {0, 2}) {
    const auto& a = truth[static_cast<std::size_t>(k)];
    const auto& b = truth[static_cast<std::size_t>(k) + 1];
    ASSERT_EQ(a.objects.size(), k == 0 ? 6u : 5u);
    ASSERT_EQ(b.objects.size(), a.objects.size());
    for (std::size_t i = 0; i < a.objects.size(); ++i) {
      EXPECT_EQ(a.objects[i].id, b.objects[i].id);
      EXPECT_TRUE(a.objects[i].T_world_object.isApprox(b.objects[i].T_world_object, 1e-12));
    }
    EXPECT_FALSE(b.picked_before.has_value());
    EXPECT_FALSE(b.pick_held.has_value());
  }
  EXPECT_FALSE(truth[0].picked_before.has_value());
  EXPECT_TRUE(truth[2].picked_before.has_value());
  // The same pile, another noise draw: depths differ, by the noise only.
  const auto a = bio::load_capture(out / "frame_000.pcd"), b = bio::load_capture(out / "frame_001.pcd");
  ASSERT_EQ(a.points.size(), b.points.size());
  int both = 0, differ = 0, far = 0;
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    if (std::isnan(a.points[i].z()) || std::isnan(b.points[i].z())) continue;
    ++both;
    const float dz = std::abs(a.points[i].z() - b.points[i].z());
    differ += dz > 0;
    far += dz > 0.02f;
  }
  ASSERT_GT(both, 100000);
  EXPECT_GT(differ, both / 10);  // (disparity quantization maps many draws to one depth)
  EXPECT_LT(far, both / 100);  // depth discontinuities only
  p.captures = 0;
  EXPECT_THROW(bh::simulate_sequence(cell, p, dir.path() / "bad"), binpick::InputError);
}

TEST(Sequence, BadRequestsLeaveNothingBehind) {
  const binpick::test::TempDir dir;
  const auto cell = binpick::pipeline::read_cell(kDefaultCell);
  auto p = small_params(false);
  p.count = 500;
  EXPECT_THROW(bh::simulate_sequence(cell, p, dir.path() / "seq"), binpick::InputError);
  p = small_params(false);
  p.picks = 7;
  EXPECT_THROW(bh::simulate_sequence(cell, p, dir.path() / "seq"), binpick::InputError);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path())) << "no partial output";
  // An existing folder is kept unless overwrite is asked for.
  std::filesystem::create_directory(dir.path() / "seq");
  std::ofstream(dir.path() / "seq" / "keep.txt") << "old";
  EXPECT_THROW(bh::simulate_sequence(cell, small_params(false), dir.path() / "seq"), binpick::InputError);
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "seq" / "keep.txt"));
}

TEST(Sequence, BundledDemoSequenceIsComplete) {
  const auto dir = binpick::test::kDataDir / "sequences" / "demo";
  const auto info = bio::load_sequence_info(dir / "sequence.json");
  ASSERT_EQ(info.frames.size(), static_cast<std::size_t>(info.picks + 1));
  EXPECT_TRUE(info.noise);
  const auto cell = binpick::pipeline::read_cell(dir / info.cell);
  EXPECT_NEAR(bio::load_object_model(cell.object).diameter(), info.object_diameter, 1e-6);
  for (std::size_t k = 0; k < info.frames.size(); ++k) {
    const auto truth = bio::load_frame_truth(dir / info.frames[k]);
    EXPECT_EQ(truth.objects.size(), static_cast<std::size_t>(info.count) - k);
    const auto capture = bio::load_capture(dir / truth.cloud);
    EXPECT_EQ(capture.width, static_cast<std::uint32_t>(truth.intrinsics.width));
    EXPECT_TRUE(capture.T_world_camera.isApprox(truth.T_world_camera, 1e-6));
    EXPECT_EQ(bio::load_labels(dir / truth.labels).size(), capture.points.size());
  }
}

TEST(Sequence, AGraspThatBlowsUpAtTheCellsStepIsRunAgainWithASmallerOne) {
  // Seed 2's spur gears, 20 in a pile: the highest one, held between the pads, made MuJoCo's
  // accelerations blow up at the cell's 2 ms step, and simulate stopped with an error. The
  // grasp now runs again from its start at 1 ms, and the sequence is complete.
  const binpick::test::TempDir dir;
  auto cell = binpick::pipeline::read_cell(kDefaultCell);
  cell.object.part = "spur_gear";
  cell.object.seed = 2;
  bh::SequenceParams p;
  p.count = 20;
  p.picks = 1;
  p.seed = 2;
  const auto result = bh::simulate_sequence(cell, p, dir.path() / "seq");
  EXPECT_EQ(result.frames, 2);
  EXPECT_EQ(bio::load_sequence_info(dir.path() / "seq" / "sequence.json").frames.size(), 2u);
}

TEST(Sequence, RandomZooPartInAPileOf20IsRecognized) {
  // A zoo part drawn from a seed (the suite's, or BINPICK_TEST_SEED=fresh; printed, and
  // BINPICK_TEST_SEED=N with BINPICK_TEST_PART=NAME repeats a draw), 20 of them dropped into the default cell's bin, noise on, recognized with
  // the cell's defaults (cvfh+ppf): at least half of the visible objects found within 0.1 x
  // the diameter (symmetry-aware), and at least 0.6 of the detections right. README's zoo
  // table (3 fresh seeds): pile recall 0.54 to 0.96 but for the parts passed over here, as
  // by Zoo.RandomPartSpreadOverTheBinIsRecognized (bolt flanges, parts under 15 pixels at the
  // bin bottom), and hex nuts and washers under 2 cm, whose pose error at the sensor's noise
  // is about the recall bound. A part too large for 20 of it to fit the bin is drawn again.
  auto cell = binpick::pipeline::read_cell(kDefaultCell);
  const double pixel =
      (cell.sensor.T_world_camera.translation() - cell.bin.T_world_bin.translation()).z() / cell.sensor.camera.intrinsics.fx;
  const auto& families = binpick::geometry::part_names();
  const char* part = std::getenv("BINPICK_TEST_PART");
  std::uint64_t seed = binpick::test::draw_seed();
  const binpick::test::TempDir dir;
  bh::SequenceParams params;
  params.count = 20;
  params.picks = 0;
  for (;; ++seed) {
    cell.object.part = part ? part : families[seed % families.size()];
    const double diameter = binpick::geometry::make_part(cell.object.part, seed).mesh.diameter();
    const bool small_flat = (cell.object.part == "hex_nut" || cell.object.part == "washer") && diameter < 0.02;
    if (!part && (cell.object.part == "bolt_flange" || diameter < 15 * pixel || small_flat)) continue;
    cell.object.seed = seed;
    params.seed = seed;
    try {
      bh::simulate_sequence(cell, params, dir.path() / "pile");
      break;
    } catch (const binpick::InputError& e) {  // a part too large for 20 of it in the bin: draw again
      if (part) throw;
      std::cout << cell.object.part << " with seed " << seed << " passed over: " << e.what() << "\n";
    }
  }
  const auto views = binpick::pipeline::cell_views(cell);
  const binpick::perception::CvfhCrhIcpEstimator estimator(views, binpick::pipeline::estimator_params(cell, views.object_diameter(), 2));
  binpick::eval::EvaluationParams evaluation;
  evaluation.recognition = binpick::pipeline::recognition_params(cell, views);
  const auto e = binpick::eval::evaluate_sequence(dir.path() / "pile", estimator, evaluation);
  std::cout << cell.object.part << " drawn with seed " << seed << " (BINPICK_TEST_PART=" << cell.object.part
            << " BINPICK_TEST_SEED=" << seed << " repeats it): recall " << e.recall_visible() << ", precision " << e.precision()
            << ", " << e.total.confidently_wrong << " of " << e.total.detections << " detections confidently wrong\n";
  EXPECT_GE(e.recall_visible(), 0.5) << cell.object.part << ", seed " << seed;
  EXPECT_GE(e.precision(), 0.6) << cell.object.part << ", seed " << seed;
}
