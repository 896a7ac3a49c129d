// Benchmark of first-trial recognition on the bundled demo frame (640x480, 9 L-brackets).
// Run: build/tests/bench/bench_recognition --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "binpick/eval/pcl_reference_estimator.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/perception/cvfh_crh_icp_estimator.hpp"
#include "binpick/pipeline/cell.hpp"
#include "test_paths.hpp"

namespace {

using namespace binpick;

struct DemoFrame {
  pipeline::Cell cell = pipeline::read_cell(test::kDataDir / "sequences" / "demo" / "cell.yaml");
  io::CapturedCloud capture = io::load_capture(test::kDataDir / "sequences" / "demo" / "frame_000.pcd");
  perception::ViewDatabase views;
  std::vector<Eigen::Vector3f> points_world;
  DemoFrame() {
    perception::ViewDatabaseParams params;
    params.intrinsics = cell.sensor.camera.intrinsics;
    views = perception::ViewDatabase::from_mesh(io::load_object_model(cell.object).mesh, params);
    for (const auto& p : capture.points) points_world.push_back(capture.T_world_camera.cast<float>() * p);
  }
};

const DemoFrame& demo() {
  static const DemoFrame frame;
  return frame;
}

perception::SegmentationParams segmentation(perception::SegmenterType type) {
  perception::SegmentationParams p;
  p.type = type;
  p.object_diameter = demo().views.object_diameter();
  return p;
}

void BM_Segmentation(benchmark::State& state) {
  const auto type = static_cast<perception::SegmenterType>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(perception::segment_cloud(demo().points_world, demo().cell.bin, segmentation(type)));
  state.SetLabel(perception::to_string(type));
}
BENCHMARK(BM_Segmentation)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// Segmentation + descriptors + matching + ICP of the whole frame, with the floor and free-space
// checks of `binpick recognize`; arg: threads.
void BM_RecognizeFrame(benchmark::State& state) {
  perception::EstimatorParams params;
  params.num_threads = static_cast<int>(state.range(0));
  const perception::CvfhCrhIcpEstimator estimator(demo().views, params);
  double hypotheses = 0;
  perception::Scene scene;
  for (const auto& p : demo().capture.points) scene.points_camera.push_back(p);
  for (auto _ : state) {
    const auto segments = perception::segment_cloud(demo().points_world, demo().cell.bin,
                                                    segmentation(perception::SegmenterType::Euclidean));
    scene.floor_world = segments.floor_world;
    const auto result = estimator.estimate(segments.segments, demo().capture.T_world_camera, scene);
    hypotheses = result.hypotheses;
    benchmark::DoNotOptimize(result);
  }
  state.counters["hypotheses"] = hypotheses;
}
BENCHMARK(BM_RecognizeFrame)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// The PCL reference pipeline (pcl_reference_estimator.hpp) on the same frame and Euclidean
// segments, its distances scaled as binpick's; arg: threads.
void BM_PclReferenceFrame(benchmark::State& state) {
  perception::EstimatorParams params;
  params.num_threads = static_cast<int>(state.range(0));
  const eval::PclReferenceEstimator reference(demo().views, demo().cell.sensor.camera.intrinsics,
                                                    eval::reference_params_like(params, demo().views));
  std::vector<Eigen::Vector3f> capture;
  for (const auto& p : demo().capture.points) capture.push_back(p);
  double hypotheses = 0;
  for (auto _ : state) {
    const auto segments = perception::segment_cloud(demo().points_world, demo().cell.bin,
                                                    segmentation(perception::SegmenterType::Euclidean));
    const auto result = reference.estimate(segments.segments, demo().capture.T_world_camera, capture);
    hypotheses = result.hypotheses;
    benchmark::DoNotOptimize(result);
  }
  state.counters["hypotheses"] = hypotheses;
}
BENCHMARK(BM_PclReferenceFrame)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
