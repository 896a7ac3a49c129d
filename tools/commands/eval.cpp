// binpick eval: recognition of a recorded sequence against its ground truth.
#include <cstdio>
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/eval/sequence_evaluation.hpp"
#include "binpick/io/sequence_io.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

struct EvalOptions {
  fs::path sequence;
  std::optional<fs::path> views;
  std::optional<fs::path> out;
  std::optional<perception::SegmenterType> segmenter;
  std::optional<perception::HypothesisSource> hypotheses;
  std::string mode = "full";
  std::string pipeline = "binpick";
  int threads = 2;
};

int run_eval(const EvalOptions& o) {
  const auto info = io::load_sequence_info(o.sequence / "sequence.json");
  auto cell = load_cell(o.sequence / info.cell, false);
  if (o.hypotheses) cell.estimator.hypotheses = *o.hypotheses;
  auto views = load_or_build_views(cell, o.views, o.threads);
  const double diameter = views.object_diameter();
  const perception::CvfhCrhIcpEstimator estimator(std::move(views), estimator_params(cell, diameter, o.threads));
  print_warnings(estimator.warnings());
  eval::EvaluationParams params;
  // The reference pipeline segments as PCL's framework does (Euclidean clusters) unless told otherwise.
  const bool reference = o.pipeline == "pcl";
  params.recognition = recognition_params(cell, estimator.database(), reference && !o.segmenter ? perception::SegmenterType::Euclidean : o.segmenter);
  params.incremental = o.mode == "incremental";
  if (reference && params.incremental) throw InputError("--mode", "incremental", "the pcl pipeline recognizes every frame in full");
  if (reference) params.reference = eval::reference_params_like(estimator.params(), estimator.database());
  const auto e = eval::evaluate_sequence(o.sequence, estimator, params);
  for (const auto& f : e.frames) {
    std::cerr << "binpick: frame " << f.frame << ": " << f.found_visible << "/" << f.visible_objects
              << " visible objects found, " << f.correct << "/" << f.detections << " detections correct, "
              << f.segments << " segments (" << f.well_segmented_visible << " visible objects well segmented, "
              << f.impure_segments << " impure)";
    if (e.incremental) std::cerr << ", " << f.reused << " reused (" << f.wrong_reuses << " of moved objects)";
    std::cerr << ", " << f.recognition_seconds << " s\n";
  }
  if (o.out) eval::save_evaluation(e, *o.out);
  const auto& t = e.total;
  const double frames = static_cast<double>(std::max<std::size_t>(1, e.frames.size()));
  std::printf("%s: %zu frames (%s), recall %.3f (visible >= 0.5) %.3f (all), precision %.3f, "
              "ambiguous %d, confidently wrong %d (%.3f), error %.1f mm %.2f deg; "
              "BOP AR %.3f (MSSD %.3f, MSPD %.3f; %d symmetries); "
              "well segmented %.3f; per frame: segmentation %.3f s, descriptors %.3f s, ICP %.3f s, verification %.3f s, "
              "total %.3f s\n",
              o.sequence.string().c_str(), e.frames.size(), (o.pipeline + ", " + o.mode).c_str(), e.recall_visible(), e.recall_all(),
              e.precision(), t.ambiguous, t.confidently_wrong, e.confidently_wrong_share(), 1000 * e.mean_translation_error(), e.mean_rotation_error() * 180 / M_PI, e.ar(), e.ar_mssd(),
              e.ar_mspd(), e.symmetries,
              t.visible_objects ? static_cast<double>(t.well_segmented_visible) / t.visible_objects : 1.0,
              t.segmentation_seconds / frames, t.descriptor_seconds / frames, t.icp_seconds / frames,
              t.verification_seconds / frames, t.recognition_seconds / frames);
  if (e.incremental)
    std::printf("reuse: %d of %d detections reused, %d of objects that moved > %.0f mm; reused static poses %.2f mm\n",
                t.reused, t.detections, t.wrong_reuses, 1000 * params.moved_threshold,
                t.static_reuses ? 1000 * t.static_reuse_error_sum / t.static_reuses : 0.0);
  return 0;
}

}  // namespace

Command add_eval(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  CLI::App* cmd = app.add_subcommand("eval", summary_of("eval"));
  cmd->add_option("--sequence", o->sequence, "sequence folder (from binpick simulate)")->required();
  cmd->add_option("--views", o->views, "view database; default: built from the sequence's object");
  cmd->add_option("--out", o->out, "evaluation (JSON)");
  cmd->add_option("--mode", o->mode, "full: every frame from scratch; incremental: frames after the first by Algorithm 1 and pose reuse")
      ->check(CLI::IsMember({"full", "incremental"}));
  cmd->add_option("--pipeline", o->pipeline,
                  "binpick: CvfhCrhIcpEstimator; pcl: the reference built of PCL's classes (CVFH, CRH, PCL ICP, "
                  "PapazovHV; Euclidean segments unless --segmenter)")
      ->check(CLI::IsMember({"binpick", "pcl"}));
  add_segmenter_option(cmd, o->segmenter);
  add_hypotheses_option(cmd, o->hypotheses);
  cmd->add_option("--threads", o->threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
  return {cmd, [o] { return run_eval(*o); }};
}

}  // namespace binpick::cli
