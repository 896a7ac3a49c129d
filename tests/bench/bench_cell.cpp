// Benchmarks of the simulated cell: rendering a frame, and dropping and settling a pile.
// Run: build/tests/bench/bench_cell --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/render/depth_camera.hpp"
#include "binpick/sim/bin_physics.hpp"
#include "test_paths.hpp"

namespace {

using namespace binpick;

io::CellConfig default_cell() { return io::load_cell_config(test::kDataDir / "cells" / "default.yaml"); }

geometry::ObjectModel part_model(const std::string& name) {
  io::ObjectConfig object;
  object.part = name;
  return io::load_object_model(object);
}

// A settled pile of 20 L-brackets in the default cell, as a ray-casting scene.
struct PileScene {
  io::CellConfig cell = default_cell();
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
  render::DepthCameraParams params = p.cell.sensor.camera;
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

}  // namespace

BENCHMARK_MAIN();
