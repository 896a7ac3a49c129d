// Benchmarks of the simulated cell: rendering a frame, dropping and settling a pile, picks,
// and the collection of labelled grasp trials.
// Run: build/tests/bench/bench_cell --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>

#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/harness/picking.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/render/depth_camera.hpp"
#include "binpick/sim/bin_physics.hpp"
#include "test_paths.hpp"

namespace {

using namespace binpick;

pipeline::Cell default_cell() { return pipeline::read_cell(test::kDataDir / "cells" / "default.yaml"); }

geometry::ObjectModel part_model(const std::string& name) {
  io::ObjectConfig object;
  object.part = name;
  return io::load_object_model(object);
}

// A settled pile of 20 L-brackets in the default cell, as a ray-casting scene.
struct PileScene {
  pipeline::Cell cell = default_cell();
  render::RayCaster scene;
  PileScene() {
    sim::BinPhysics physics(cell.bin, cell.table, part_model("l_bracket"));
    physics.drop(20, 1);
    scene.add(cell.bin.mesh(), Pose::Identity(), kBackground);
    scene.add(cell.table.mesh(), Pose::Identity(), kBackground);
    for (const auto& o : physics.objects()) scene.add(physics.object_model().mesh, o.T_world_object, o.id);
    scene.commit();
  }
};

const PileScene& pile() {
  static const PileScene instance;
  return instance;
}

// 640x480 frame of a bin with 20 objects; arg 0: threads, arg 1: noise on (1) or off (0).
void BM_RenderFrame(benchmark::State& state) {
  const auto& p = pile();
  geometry::DepthCameraParams params = p.cell.sensor.camera;
  params.num_threads = static_cast<int>(state.range(0));
  params.noise.enabled = state.range(1) != 0;
  const render::DepthCamera camera(params);
  std::uint64_t seed = 0;
  for (auto _ : state) benchmark::DoNotOptimize(camera.render(p.scene, p.cell.sensor.T_world_camera, ++seed));
  state.SetLabel(params.noise.enabled ? "noise on" : "noise off");
}
BENCHMARK(BM_RenderFrame)->Args({1, 1})->Args({2, 1})->Args({2, 0})->Unit(benchmark::kMillisecond)->UseRealTime();

// Dropping 20 objects and stepping until at rest (wall time), per bundled part.
void BM_DropAndSettle20(benchmark::State& state) {
  const auto cell = default_cell();
  const std::string name = geometry::part_names()[static_cast<std::size_t>(state.range(0))];
  const auto model = part_model(name);
  double sim_time = 0;
  std::uint64_t seed = 0;
  for (auto _ : state) {
    sim::BinPhysics physics(cell.bin, cell.table, model);
    sim_time += physics.drop(20, ++seed).settle.sim_time;
  }
  state.counters["sim_s"] = benchmark::Counter(sim_time, benchmark::Counter::kAvgIterations);
  state.SetLabel(name);
}
BENCHMARK(BM_DropAndSettle20)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// Picks from a pile of 20 L-brackets (the drop is not timed): ten times the highest object,
// each pick with its approach, closing, lift and the rest settling. Time per pick.
void BM_PickFromPile(benchmark::State& state) {
  const auto cell = default_cell();
  const auto model = part_model("l_bracket");
  constexpr int kPicks = 10;
  double sim_time = 0;
  int held = 0;
  for (auto _ : state) {
    state.PauseTiming();
    sim::BinPhysics physics(cell.bin, cell.table, model);
    physics.drop(20, 1);
    state.ResumeTiming();
    for (int k = 0; k < kPicks; ++k) {
      const auto objects = physics.objects();
      const auto highest = std::max_element(objects.begin(), objects.end(), [](const auto& a, const auto& b) {
        return a.T_world_object.translation().z() < b.T_world_object.translation().z();
      });
      const auto pick = physics.pick(highest->id);
      held += pick.held;
      sim_time += pick.settle.sim_time;
    }
  }
  state.counters["s_per_pick"] =
      benchmark::Counter(kPicks, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["held"] = benchmark::Counter(held, benchmark::Counter::kAvgIterations);
  state.counters["settle_sim_s"] = benchmark::Counter(sim_time / kPicks, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_PickFromPile)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

// Labelled grasp trials (binpick train's collection) in the default cell: 16 trials from piles
// of 9 L-brackets, 4 per pile, so 4 piles; arg: threads (piles run one per thread).
void BM_CollectTrials(benchmark::State& state) {
  const auto cell = default_cell();
  harness::GraspTrialParams params;
  params.trials = 16;
  params.count = 9;
  params.max_trials_per_pile = 4;
  params.num_threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(harness::collect_grasp_trials(cell, params));
  state.counters["s_per_trial"] =
      benchmark::Counter(params.trials, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_CollectTrials)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
