// binpick bench: full against incremental recognition of the same frames, in one process.
#include <algorithm>
#include <cstdio>

#include "binpick/error.hpp"
#include "binpick/io/sequence_io.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

struct BenchOptions {
  fs::path sequence;
  std::optional<fs::path> views;
  std::optional<perception::SegmenterType> segmenter;
  std::optional<perception::HypothesisSource> hypotheses;
  int repeat = 3;
  int threads = 2;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

int run_bench(const BenchOptions& o) {
  const auto info = io::load_sequence_info(o.sequence / "sequence.json");
  auto cell = load_cell(o.sequence / info.cell, false);
  if (o.hypotheses) cell.estimator.hypotheses = *o.hypotheses;
  if (info.frames.size() < 2) throw InputError((o.sequence / "sequence.json").string(), "frames", "needs at least 2 frames");
  auto views = load_or_build_views(cell, o.views, o.threads);
  const double diameter = views.object_diameter();
  const perception::CvfhCrhIcpEstimator estimator(std::move(views), estimator_params(cell, diameter, o.threads));
  const perception::IncrementalRecognizer recognizer(estimator, cell.bin, recognition_params(cell, estimator.database(), o.segmenter));
  struct Frame {
    std::vector<Eigen::Vector3f> points;
    Pose T_world_camera;
  };
  std::vector<Frame> frames;
  for (const auto& name : info.frames) {
    const auto truth = io::load_frame_truth(o.sequence / name);
    const auto capture = io::load_capture(o.sequence / truth.cloud, cell.limits);
    frames.push_back({capture_points(capture, o.sequence / truth.cloud), capture.T_world_camera});
  }
  // The state each frame starts from: one incremental pass.
  std::vector<perception::RecognitionMemory> before(frames.size());
  for (std::size_t k = 0; k + 1 < frames.size(); ++k)
    before[k + 1] = recognizer.recognize(frames[k].points, frames[k].T_world_camera, before[k]).memory;
  // Frames 1.. recognized in full and incrementally, interleaved, `repeat` times.
  std::vector<double> full, incremental;
  for (int r = 0; r < o.repeat; ++r)
    for (std::size_t k = 1; k < frames.size(); ++k) {
      full.push_back(recognizer.recognize(frames[k].points, frames[k].T_world_camera, {}).total_seconds);
      incremental.push_back(recognizer.recognize(frames[k].points, frames[k].T_world_camera, before[k]).total_seconds);
    }
  const double f = median(full), i = median(incremental);
  std::printf("%s: frames 1-%zu x %d, %d threads, %s hypotheses: full %.1f ms, incremental %.1f ms (medians), ratio %.3f\n",
              o.sequence.string().c_str(), frames.size() - 1, o.repeat, o.threads,
              perception::to_string(estimator.params().hypotheses).c_str(), 1000 * f, 1000 * i, f > 0 ? i / f : 0.0);
  return 0;
}

}  // namespace

Command add_bench(CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand("bench", summary_of("bench"));
  cmd->add_option("--sequence", o->sequence, "sequence folder (from binpick simulate)")->required();
  cmd->add_option("--views", o->views, "view database; default: built from the sequence's object");
  cmd->add_option("--repeat", o->repeat, "repetitions of every frame")->check(CLI::Range(1, 1000));
  add_segmenter_option(cmd, o->segmenter);
  add_hypotheses_option(cmd, o->hypotheses);
  cmd->add_option("--threads", o->threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
  return {cmd, [o] { return run_bench(*o); }};
}

}  // namespace binpick::cli
