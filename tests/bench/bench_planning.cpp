// Benchmark of view planning (paper Sec. 3) in the default cell (the project arm beside the
// bin): the cell's sensor pose and 20 faces x 5 distances, 101 candidates with IK, collision
// checks and scoring, for the first trial (visible bin bottom) and a later one (occupancy map
// of the demo's first capture, its 9 objects' meshes in the scene model the candidates are
// rendered against).
// The filters (IK, collision) run when the planner is built: the first trial's time includes
// them (a planner built for one plan, as binpick plan-view does), a later trial's only with
// its second argument 1 (else the planner is built once, as in the closed loop). Then the
// shipped cell's 61 candidates against 181 with neighbouring directions.
// Run: build/tests/bench/bench_planning --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "binpick/io/cell_config.hpp"
#include "binpick/pipeline/cell.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/pipeline/view_planning.hpp"
#include "test_paths.hpp"

namespace {

using namespace binpick;

planning::ViewPlanner planner(const pipeline::Cell& cell, int threads) {
  pipeline::Cell c = cell;
  c.view_planning.faces = 20;
  c.view_planning.distances = {0.45, 0.55, 0.65, 0.75, 0.85};
  return pipeline::view_planner(c, threads);
}

void count_kept(benchmark::State& state, const planning::ViewPlan& plan) {
  int kept = 0;
  for (const auto& c : plan.candidates) kept += c.rejection == planning::Rejection::None;
  state.counters["kept"] = kept;
}

void BM_PlanFirstTrial(benchmark::State& state) {
  const auto cell = pipeline::read_cell(test::kDataDir / "cells" / "default.yaml");
  planning::ViewPlan plan;
  for (auto _ : state) benchmark::DoNotOptimize(plan = planner(cell, static_cast<int>(state.range(0))).plan_first_trial());
  count_kept(state, plan);
}
BENCHMARK(BM_PlanFirstTrial)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

/// The demo's first capture in an occupancy map, and its objects' meshes.
struct LaterTrialScene {
  planning::OccupancyMap map;
  std::vector<geometry::TriangleMesh> objects;
};

LaterTrialScene later_trial_scene(const pipeline::Cell& cell) {
  const auto capture = io::load_capture(test::kDataDir / "sequences" / "demo" / "frame_000.pcd");
  planning::OccupancyMap map(cell.bin, cell.occupancy);
  std::vector<Eigen::Vector3f> points;
  for (const auto& p : capture.points) points.push_back(capture.T_world_camera.cast<float>() * p);
  map.insert(points, capture.T_world_camera.translation());
  const auto mesh = io::load_mesh(test::kDataDir / "sequences" / "demo" / "object.stl");
  std::vector<geometry::TriangleMesh> objects;
  for (const auto& o : io::load_frame_truth(test::kDataDir / "sequences" / "demo" / "frame_000.json").objects)
    objects.push_back(mesh.transformed(o.T_world_object));
  return {std::move(map), std::move(objects)};
}

void BM_PlanLaterTrial(benchmark::State& state) {
  const auto cell = pipeline::read_cell(test::kDataDir / "cells" / "default.yaml");  // the demo's bin
  const auto [map, objects] = later_trial_scene(cell);
  const int threads = static_cast<int>(state.range(0));
  const bool fresh = state.range(1) != 0;
  const auto built = planner(cell, threads);
  planning::ViewPlan plan;
  for (auto _ : state) benchmark::DoNotOptimize(plan = fresh ? planner(cell, threads).plan_later_trial(map, objects)
                                                                : built.plan_later_trial(map, objects));
  count_kept(state, plan);
  state.counters["occluded"] = plan.occluded_cells;
}
BENCHMARK(BM_PlanLaterTrial)->ArgsProduct({{1, 2}, {0, 1}})->ArgNames({"threads", "fresh"})->Unit(benchmark::kMillisecond)->UseRealTime();

// The default cell as shipped (61 candidates), and with 2 tilted directions around each face
// normal (181): a fresh planner and a later trial on 2 threads, as one binpick step plans.
void BM_PlanLaterTrialNeighbours(benchmark::State& state) {
  auto cell = pipeline::read_cell(test::kDataDir / "cells" / "default.yaml");
  cell.view_planning.neighbours = static_cast<int>(state.range(0));
  const auto [map, objects] = later_trial_scene(cell);
  planning::ViewPlan plan;
  for (auto _ : state) benchmark::DoNotOptimize(plan = pipeline::view_planner(cell, 2).plan_later_trial(map, objects));
  count_kept(state, plan);
  state.counters["candidates"] = static_cast<double>(plan.candidates.size());
}
BENCHMARK(BM_PlanLaterTrialNeighbours)->Arg(0)->Arg(2)->ArgName("neighbours")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
