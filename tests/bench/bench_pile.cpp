// Benchmark of full recognition (segmentation, descriptors, hypotheses, ICP, scoring) of a
// simulated pile of 20 parts in the default cell, 640x480, noise on, with the cell's settings
// as `binpick eval` uses them. Parts of three sizes from the zoo (nominal dimensions); the
// piles are simulated once (seed 1) into the build folder.
// Run: build/tests/bench/bench_pile --benchmark_filter=BM_RecognizePile --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
// and build/tests/bench/bench_pile --benchmark_filter=BM_PickingLoop (the closed loop, below).
// Args: part (0 hex_nut, 1 l_bracket, 2 cup), threads, budget (1: the estimator's defaults;
// 0: without its budgets, every hypothesis through all ICP iterations and scored against every
// model point, as before they were introduced; 2: the defaults with CVFH's 11 extra rolls
// beside the point pairs, as before extra_rolls = -1).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <limits>
#include <map>

#include "binpick/harness/picking.hpp"
#include "binpick/harness/sequence.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "test_paths.hpp"

namespace {

using namespace binpick;

const char* const kParts[] = {"hex_nut", "l_bracket", "cup"};

struct Pile {
  pipeline::Cell cell;
  perception::ViewDatabase views;
  std::vector<Eigen::Vector3f> points_camera;
  Pose T_world_camera = Pose::Identity();
};

const Pile& pile(int part) {
  static std::map<int, Pile> piles;
  auto found = piles.find(part);
  if (found != piles.end()) return found->second;
  Pile p;
  p.cell = pipeline::read_cell(test::kDataDir / "cells" / "default.yaml");
  p.cell.object = {};
  p.cell.object.part = kParts[part];
  const auto dir = std::filesystem::path(BINPICK_BENCH_DIR) / ("pile_" + p.cell.object.part);
  if (!std::filesystem::exists(dir / "sequence.json")) {
    harness::SequenceParams params;
    params.count = 20;
    params.picks = 0;
    harness::simulate_sequence(p.cell, params, dir);
  }
  const auto info = io::load_sequence_info(dir / "sequence.json");
  const auto truth = io::load_frame_truth(dir / info.frames.front());
  const auto capture = io::load_capture(dir / truth.cloud);
  for (const auto& q : capture.points) p.points_camera.push_back(q);
  p.T_world_camera = capture.T_world_camera;
  perception::ViewDatabaseParams vp;
  vp.intrinsics = p.cell.sensor.camera.intrinsics;
  const auto mesh = io::load_object_model(p.cell.object).mesh;
  p.views = perception::ViewDatabase::from_mesh(mesh, perception::scaled_to_object(vp, mesh));
  return piles.emplace(part, std::move(p)).first->second;
}

void BM_RecognizePile(benchmark::State& state) {
  const Pile& p = pile(static_cast<int>(state.range(0)));
  const int threads = static_cast<int>(state.range(1));
  auto params = pipeline::estimator_params(p.cell, p.views.object_diameter(), threads);
  if (state.range(2) == 0) {
    params.score_points = std::numeric_limits<int>::max();
    params.screen_keep = 0;
    params.refine_points = std::numeric_limits<int>::max();
  }
  if (state.range(2) == 2) params.extra_rolls = 11;
  const perception::CvfhCrhIcpEstimator estimator(p.views, params);
  const perception::IncrementalRecognizer recognizer(estimator, p.cell.bin, pipeline::recognition_params(p.cell, p.views));
  perception::IncrementalResult result;
  for (auto _ : state) {
    result = recognizer.recognize(p.points_camera, p.T_world_camera, {});
    benchmark::DoNotOptimize(result);
  }
  state.SetLabel(kParts[state.range(0)]);
  state.counters["objects"] = static_cast<double>(result.objects.size());
  state.counters["hypotheses"] = result.hypotheses;
  state.counters["icp_s"] = result.icp_seconds;
  state.counters["descriptors_s"] = result.descriptor_seconds;
}
BENCHMARK(BM_RecognizePile)
    ->ArgsProduct({{0, 1, 2}, {1, 2}, {0, 1, 2}})
    ->ArgNames({"part", "threads", "budget"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);

// The closed loop on the same pile (dropped anew, seed 101) until the bin is empty, with the
// shipped part-agnostic model and planned views: the vision and planning time per pick (view
// planning, incremental recognition with the occupancy map update, grasp choice), not the
// simulated trials. Args: part, threads.
void BM_PickingLoop(benchmark::State& state) {
  const Pile& p = pile(static_cast<int>(state.range(0)));
  harness::PickingRunParams params;
  params.count = 20;
  params.seed = 101;
  params.num_threads = static_cast<int>(state.range(1));
  harness::PickingRunResult run;
  for (auto _ : state)
    run = harness::run_picking(p.cell, p.views, planning::SweptVolumeDiscriminator::load(test::kDataDir / "models" / "part_agnostic.json"), params);
  double view = 0, recognition = 0, selection = 0;
  for (const auto& s : run.steps)
    if (s.object_id >= 0) view += s.view_seconds, recognition += s.recognition_seconds, selection += s.selection_seconds;
  const double picks = std::max(1, run.picks);
  state.SetLabel(kParts[state.range(0)]);
  state.counters["vision_planning_s_per_pick"] = run.vision_planning_seconds_per_pick();
  state.counters["view_s"] = view / picks;
  state.counters["recognition_s"] = recognition / picks;
  state.counters["selection_s"] = selection / picks;
  state.counters["picks"] = run.picks;
  state.counters["held"] = run.successes;
  state.counters["left"] = run.remaining;
}
BENCHMARK(BM_PickingLoop)->ArgsProduct({{0, 1, 2}, {2}})->ArgNames({"part", "threads"})->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
