// Benchmark of the grasp choice (paper Sec. 4.3) on the demo's first capture: the swept-volume
// feature and the discriminator's prediction of one candidate, and the whole choice for 20
// objects x 8 grasps (features, predictions, IK and collision in rank order until one is
// feasible) with the project's arm (cell 0: default.yaml), Baxter's left arm (1:
// baxter_left.yaml: both arms, a head and the SRDF's pairs) and the UR5 with its STL meshes (2:
// ur5.yaml), in the same run. The model: a random forest trained on synthetic trials.
// Run: build/tests/bench/bench_grasping --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "binpick/io/cell_config.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "test_paths.hpp"

namespace {

using namespace binpick;

const char* const kCells[] = {"default", "baxter_left", "ur5"};

struct Fixture {
  pipeline::Cell cell;
  geometry::ObjectModel object;
  std::vector<planning::Grasp> grasps;
  std::vector<Eigen::Vector3f> model_points;
  std::vector<Eigen::Vector3f> scene;
  std::vector<planning::DetectedObject> objects;

  explicit Fixture(int cell_index = 0)
      : cell(pipeline::load_cell(test::kDataDir / "cells" / (std::string(kCells[cell_index]) + ".yaml"))) {
    object = io::load_object_model(cell.object);
    model_points = pipeline::grasp_model_points(object);
    grasps = pipeline::grasp_set(cell, planning::GraspSampler(object.mesh));
    grasps.resize(8);
    const auto capture = io::load_capture(test::kDataDir / "sequences" / "demo" / "frame_000.pcd");
    std::vector<Eigen::Vector3f> world;
    for (const auto& p : capture.points)
      if (std::isfinite(p.z())) world.push_back(capture.T_world_camera.cast<float>() * p);
    scene = pipeline::grasp_scene(world, cell);
    // 20 objects on a 5 x 4 grid over the bin, turned by 0.3 rad each.
    for (int i = 0; i < 20; ++i) {
      Pose T = cell.bin.T_world_bin * Pose(Eigen::Translation3d(-0.14 + 0.07 * (i % 5), -0.09 + 0.06 * (i / 5), 0.015));
      T.rotate(Eigen::AngleAxisd(0.3 * i, Vec3::UnitZ()) * Eigen::AngleAxisd(M_PI / 2, Vec3::UnitX()));
      objects.push_back({i, T});
    }
  }

  // Trained on synthetic trials of this version's feature layout.
  planning::SweptVolumeDiscriminator model() const {
    const int size = planning::SweptVolume(cell.gripper.geometry, cell.bin).feature_size();
    std::vector<planning::TrainingSample> trials;
    for (int i = 0; i < 300; ++i) {
      planning::TrainingSample t;
      t.feature.assign(static_cast<std::size_t>(size), 0.0f);
      for (int k = 0; k < size; ++k) t.feature[static_cast<std::size_t>(k)] = static_cast<float>((i * 31 + k * 17) % 11) / 10.0f * static_cast<float>(i % 2);
      t.success = i % 2 == 0;
      trials.push_back(t);
    }
    return planning::SweptVolumeDiscriminator::train(trials, {}, {});
  }
};

void BM_FeatureAndPrediction(benchmark::State& state) {
  const Fixture f;
  const auto selector = pipeline::grasp_selector(f.cell, f.model(), 1);
  const perception::NearestNeighbors scene(f.scene);
  std::vector<Eigen::Vector3f> posed;
  for (const auto& p : f.model_points) posed.push_back((f.objects[7].T_world_object * p.cast<double>()).cast<float>());
  const auto target = selector.volume().target_points(scene, perception::NearestNeighbors(posed));
  const auto& volume = selector.volume();
  const Pose T_world_tool = f.objects[7].T_world_object * f.grasps[0].T_object_tool;
  planning::SweptVolumeDiscriminator model = f.model();
  for (auto _ : state) {
    const auto feature = volume.feature(scene, target, T_world_tool, f.grasps[0].opening, {f.grasps[0].contact_quality, 0.06, {}});
    benchmark::DoNotOptimize(model.probability(feature.values));
  }
}
BENCHMARK(BM_FeatureAndPrediction)->Unit(benchmark::kMicrosecond);

void BM_GraspChoice(benchmark::State& state) {
  const Fixture f(static_cast<int>(state.range(0)));
  const auto selector = pipeline::grasp_selector(f.cell, f.model(), static_cast<int>(state.range(1)));
  std::size_t candidates = 0;
  for (auto _ : state) {
    const auto choice = selector.choose(f.objects, f.grasps, f.model_points, f.scene);
    candidates = choice.candidates.size();
    benchmark::DoNotOptimize(choice);
  }
  state.counters["candidates"] = static_cast<double>(candidates);
}
BENCHMARK(BM_GraspChoice)->ArgsProduct({{0, 1, 2}, {1, 2}})->ArgNames({"cell", "threads"})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
