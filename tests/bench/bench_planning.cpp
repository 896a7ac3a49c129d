// Benchmark of view planning (paper Sec. 3): 20 faces x 5 distances = 100 candidates with IK,
// collision checks and first-trial scoring, the project arm beside the default bin.
// Run: build/tests/bench/bench_planning --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "binpick/planning/view_planner.hpp"
#include "test_paths.hpp"

namespace {

using namespace binpick;

void BM_PlanFirstTrial(benchmark::State& state) {
  planning::RobotPlacement arm{robot::RobotModel::load(test::kDataDir / "robots" / "binpick_arm.urdf"), Pose::Identity(),
                               "camera_link", {}};
  arm.T_world_base.translation() = Vec3(-0.55, 0, 0);
  geometry::Bin bin;
  bin.T_world_bin.translation() = Vec3(0, 0, 0.01);
  render::DepthCameraParams camera;
  camera.max_range = 2.0;
  planning::ViewPlannerParams params;
  params.faces = 20;
  params.distances = {0.45, 0.55, 0.65, 0.75, 0.85};
  params.num_threads = static_cast<int>(state.range(0));
  const planning::ViewPlanner planner(arm, bin, geometry::Table{}, camera, params);
  int kept = 0;
  for (auto _ : state) {
    const auto plan = planner.plan_first_trial();
    kept = 0;
    for (const auto& c : plan.candidates) kept += c.rejection == planning::Rejection::None;
    benchmark::DoNotOptimize(plan);
  }
  state.counters["kept"] = kept;
}
BENCHMARK(BM_PlanFirstTrial)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
