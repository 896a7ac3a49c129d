// Benchmark of Algorithm 1 (perception::merge_unchanged_segments) on synthetic piles: a
// height field over the bin sampled twice with noise (previous and current capture), 64
// segments of which 8 moved by 2 cm. Args: points per cloud, threads.
// Run: build/tests/bench/bench_incremental --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <cmath>
#include <random>

#include <benchmark/benchmark.h>
#include <flann/flann.hpp>

#include "binpick/perception/incremental_recognizer.hpp"
#include "binpick/perception/nearest_neighbors.hpp"

namespace {

using namespace binpick;

struct Clouds {
  std::vector<Eigen::Vector3f> previous, current;
  std::vector<int> labels;
};

float height(float x, float y) { return 0.03f + 0.02f * std::sin(40.0f * x) * std::cos(30.0f * y); }

// A capture's points in scan order (rows of a jittered raster, as an organized cloud gives
// them). Segments are the cells of an 8 x 8 grid over a 0.4 x 0.3 m bin; segments 0..7 moved
// 2 cm up.
void sample(int n, std::mt19937& rng, bool moved, std::vector<Eigen::Vector3f>& points, std::vector<int>* labels) {
  const int columns = static_cast<int>(std::sqrt(n * 4.0 / 3.0));
  const int rows = (n + columns - 1) / columns;
  std::uniform_real_distribution<float> jitter(0.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.001f);
  for (int i = 0; i < n; ++i) {
    const float x = -0.2f + 0.4f * (static_cast<float>(i % columns) + jitter(rng)) / static_cast<float>(columns);
    const float y = -0.15f + 0.3f * (static_cast<float>(i / columns) + jitter(rng)) / static_cast<float>(rows);
    const int segment = std::min(7, static_cast<int>((x + 0.2f) / 0.05f)) * 8 + std::min(7, static_cast<int>((y + 0.15f) / 0.0375f));
    points.emplace_back(x, y, height(x, y) + noise(rng) + (moved && segment < 8 ? 0.02f : 0.0f));
    if (labels) labels->push_back(segment);
  }
}

Clouds make_clouds(int n) {
  Clouds c;
  std::mt19937 rng(7);
  sample(n, rng, false, c.previous, &c.labels);
  sample(n, rng, true, c.current, nullptr);
  return c;
}

void BM_Algorithm1(benchmark::State& state) {
  const Clouds clouds = make_clouds(static_cast<int>(state.range(0)));
  perception::MergeParams params;
  params.num_threads = static_cast<int>(state.range(1));
  const Eigen::Vector3f sensor(0, 0, 0.8f);
  int merged = 0;
  for (auto _ : state) {
    const auto result = perception::merge_unchanged_segments(clouds.previous, clouds.labels, clouds.current, params, sensor);
    merged = 0;
    for (const auto& s : result.segments) merged += s.merged;
    benchmark::DoNotOptimize(result);
  }
  state.counters["merged_segments"] = merged;
}
// 300k x 300k (issue goal <= 100 ms with 2 threads) and 20k x 20k, about a pile's object points
// after the pipeline's 2 mm voxel grid (goal <= 15 ms).
BENCHMARK(BM_Algorithm1)
    ->Args({300000, 1})
    ->Args({300000, 2})
    ->Args({20000, 1})
    ->Args({20000, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The nearest-neighbour index Algorithm 1 uses (arg 0: binpick::NearestNeighbors) against
// FLANN's single kd-tree (arg 1: leaves of 15, searched directly, without Index's per-call
// OpenMP region): a build over the previous cloud and one query per current point, 300k x
// 300k, one thread.
void BM_NearestNeighbors(benchmark::State& state) {
  static const Clouds clouds = make_clouds(300000);
  for (auto _ : state) {
    double sum = 0;
    if (state.range(0) == 0) {
      const perception::NearestNeighbors tree(clouds.previous);
      for (const auto& p : clouds.current) sum += tree.nearest(p).squared_distance;
    } else {
      std::vector<float> data;
      for (const auto& p : clouds.previous) data.insert(data.end(), {p.x(), p.y(), p.z()});
      flann::KDTreeSingleIndex<flann::L2_Simple<float>> tree(flann::Matrix<float>(data.data(), clouds.previous.size(), 3),
                                                             flann::KDTreeSingleIndexParams(15));
      tree.buildIndex();
      for (const auto& p : clouds.current) {
        flann::KNNSimpleResultSet<float> result(1);
        tree.findNeighbors(result, p.data(), flann::SearchParams(-1));
        sum += result.worstDist();
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetLabel(state.range(0) == 0 ? "binpick" : "flann");
}
BENCHMARK(BM_NearestNeighbors)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
