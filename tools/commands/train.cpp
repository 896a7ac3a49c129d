// binpick train: labelled grasp trials in the simulated cell, both classifiers cross-validated,
// the better one saved (paper Sec. 4.3).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <tuple>
#include <utility>

#include "binpick/error.hpp"
#include "binpick/eval/curve_picture.hpp"
#include "binpick/eval/discriminator_evaluation.hpp"
#include "binpick/harness/picking.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

struct TrainOptions {
  fs::path cell;
  int trials = 200;
  int count = 9;
  std::uint64_t seed = 1;
  fs::path out;
  std::optional<fs::path> trials_file;
  bool no_simulation = false;
  std::string classifier = "best";
  std::optional<fs::path> learning_curve;
  std::optional<fs::path> loop_curve;
  std::vector<std::uint64_t> loop_seeds{101, 102, 103};
  std::optional<fs::path> views;
  std::optional<perception::SegmenterType> segmenter;
  int folds = 5;
  int threads = 2;
  int piles = 0;
  std::optional<std::string> shard;
  bool collect_only = false;
  bool leave_one_part_out = false;
};

// "K/N" with 0 <= K < N.
std::pair<int, int> parse_shard(const std::string& spec) {
  int k = -1, n = 0;
  char slash = 0, rest = 0;
  if (std::sscanf(spec.c_str(), "%d %c %d %c", &k, &slash, &n, &rest) != 3 || slash != '/' || n < 1 || k < 0 || k >= n)
    throw InputError("option", "--shard", "must be K/N with 0 <= K < N (shard K of N), got '" + spec + "'");
  return {k, n};
}

// Grasp trials in the simulated cell, each appended to `file` as soon as it is labelled (an
// interrupted run keeps what it did).
void collect_trials(const pipeline::Cell& cell, const TrainOptions& o, const fs::path& file) {
  // The same seed gives the same trials of a part: appended again, they would be duplicates.
  if (fs::exists(file)) {
    const std::string own = "sim seed " + std::to_string(o.seed) + " ";
    const std::string part = cell.object.part.empty() ? cell.object.mesh.stem().string() : cell.object.part;
    for (const auto& s : planning::load_training_set(file))
      if (s.provenance.rfind(own, 0) == 0 && (s.part.empty() || s.part == part))
        throw InputError(file.string(), "--seed", "already holds the trials of seed " + std::to_string(o.seed) +
                                                      ": collect with another seed, or train on the file with --no-simulation");
  }
  harness::GraspTrialParams params;
  params.trials = o.trials;
  params.count = o.count;
  params.seed = o.seed;
  params.piles = o.piles;
  if (o.shard) {
    if (o.piles == 0) throw InputError("option", "--shard", "needs --piles (the piles the shards divide)");
    std::tie(params.shard, params.shards) = parse_shard(*o.shard);
  }
  params.num_threads = o.threads;
  params.progress = progress;
  harness::collect_grasp_trials(cell, params, [&](const planning::TrainingSample& s) { planning::append_training_set(file, {s}); });
}

// The classifier: the one named, or (`best`) the kind with the higher cross-validated ROC AUC.
planning::DiscriminatorParams choose_classifier(const std::vector<planning::TrainingSample>& samples, int successes, const TrainOptions& o,
                                                const planning::SweptVolumeParams& grid) {
  planning::DiscriminatorParams params;
  params.seed = o.seed;
  std::vector<planning::ClassifierKind> candidates{planning::ClassifierKind::LinearSvm, planning::ClassifierKind::RandomForest};
  if (o.classifier != "best") candidates = {params.kind = planning::classifier_kind(o.classifier)};
  const auto selection = eval::select_classifier(samples, params, candidates, grid, o.folds, o.seed);
  if (selection.folds < o.folds) {
    const int smaller = std::min<int>(successes, static_cast<int>(samples.size()) - successes);
    std::printf("only %d %s trial%s: %s\n", smaller, successes == smaller ? "held" : "failed", smaller == 1 ? "" : "s",
                selection.folds >= 2 ? ("cross-validation with " + std::to_string(selection.folds) + " folds instead of " + std::to_string(o.folds)).c_str()
                                     : "no cross-validation");
  }
  for (const auto& [kind, cv] : selection.scores)
    std::printf("%-13s %d-fold cross-validation%s: accuracy %.3f, ROC AUC %.3f\n", planning::to_string(kind).c_str(), cv.folds,
                cv.grouped ? " (folds of whole piles)" : "", cv.accuracy, cv.roc_auc);
  return selection.params;
}

void print_leave_one_part_out(const std::vector<planning::TrainingSample>& samples, const planning::DiscriminatorParams& params,
                              const planning::SweptVolumeParams& grid) {
  std::printf("leave-one-part-out (%s trained on the other parts' trials):\n", planning::to_string(params.kind).c_str());
  std::printf("| part | trials | every grasp held | accepted | accepted held | ROC AUC |\n|---|---|---|---|---|---|\n");
  for (const auto& h : eval::leave_one_part_out(samples, params, grid)) {
    const auto& r = h.score;
    if (!h.trained) {
      std::printf("| %s | %d | %.3f | the other parts' trials hold one class | | |\n", h.part.c_str(), r.trials, r.success_rate);
      continue;
    }
    const std::string auc = r.roc_auc < 0 ? "one class" : std::to_string(r.roc_auc).substr(0, 5);
    std::printf("| %s | %d | %.3f | %.2f | %.3f | %s |\n", h.part.c_str(), r.trials, r.success_rate, r.accepted_fraction,
                r.accepted_success_rate, auc.c_str());
  }
}

void learning_curve(const std::vector<planning::TrainingSample>& samples, const planning::DiscriminatorParams& params,
                    const planning::SweptVolumeParams& grid, const fs::path& picture) {
  double base = 0;
  const auto curve = eval::learning_curve(samples, params, grid, 0.3, &base);
  for (const auto& p : curve)
    std::printf("learning curve: %4d trials: accepted grasps held %.3f (accepting %.2f of the held-out trials), accuracy %.3f, "
                "ROC AUC %.3f; every grasp: %.3f\n",
                p.trials, p.accepted_success_rate, p.accepted_fraction, p.accuracy, p.roc_auc, base);
  eval::save_learning_curve_picture(curve, base, picture);
}

void loop_curve(const pipeline::Cell& cell, const std::vector<planning::TrainingSample>& samples, const planning::DiscriminatorParams& params,
                const TrainOptions& o) {
  harness::LoopCurveParams loop;
  loop.seeds = o.loop_seeds;
  loop.classifier = params;
  loop.segmenter = o.segmenter;
  loop.num_threads = o.threads;
  loop.progress = progress;
  const auto curve = harness::closed_loop_learning_curve(cell, load_or_build_views(cell, o.views, o.threads), samples, loop);
  std::vector<eval::LearningCurvePoint> points;
  for (const auto& p : curve.points) {
    std::printf("closed loop: %4d trials: %d/%d picks held (%.3f); baseline %d/%d (%.3f)\n", p.trials, p.successes, p.picks,
                p.success_rate(), curve.baseline.successes, curve.baseline.picks, curve.baseline.success_rate());
    eval::LearningCurvePoint point;
    point.trials = p.trials;
    point.accepted_success_rate = p.success_rate();
    points.push_back(point);
  }
  eval::save_learning_curve_picture(points, curve.baseline.success_rate(), *o.loop_curve,
                                        {"closed loop: success rate of the picks", "baseline"});
}

int run_train(const TrainOptions& o) {
  const auto cell = load_cell(o.cell);
  if (o.out.empty() && !(o.collect_only && o.trials_file))
    throw InputError("option", "--out", "is required (with --collect-only, --trials-file will do)");
  const fs::path file = o.trials_file.value_or(fs::path(o.out).replace_extension(".trials.jsonl"));
  if (!o.no_simulation) collect_trials(cell, o, file);
  if (o.collect_only) {
    std::printf("%zu trials in %s\n", planning::load_training_set(file).size(), file.string().c_str());
    return 0;
  }
  const auto samples = planning::load_training_set(file);
  if (o.leave_one_part_out)  // before minutes of cross-validation
    for (std::size_t i = 0; i < samples.size(); ++i)
      if (samples[i].part.empty())
        throw InputError(file.string(), "trial " + std::to_string(i + 1) + " (" + samples[i].provenance + "): part",
                         "is unknown; --leave-one-part-out needs the part of every trial (trials collected by binpick train have it)");
  int successes = 0;
  for (const auto& s : samples) successes += s.success;
  std::printf("%zu trials in %s: %d held, %zu failed\n", samples.size(), file.string().c_str(), successes, samples.size() - successes);
  const planning::SweptVolumeParams grid;  // the grid collect_grasp_trials() uses
  const planning::DiscriminatorParams params = choose_classifier(samples, successes, o, grid);
  if (o.leave_one_part_out) print_leave_one_part_out(samples, params, grid);
  if (o.learning_curve) learning_curve(samples, params, grid, *o.learning_curve);
  if (o.loop_curve) loop_curve(cell, samples, params, o);
  planning::SweptVolumeDiscriminator::train(samples, params, grid, cell.gripper.geometry).save(o.out);
  std::printf("saved the %s (trained on all %zu trials) to %s\n", planning::to_string(params.kind).c_str(), samples.size(), o.out.string().c_str());
  return 0;
}

}  // namespace

Command add_train(CLI::App& app) {
  auto o = std::make_shared<TrainOptions>();
  CLI::App* cmd = app.add_subcommand("train", summary_of("train"));
  cmd->add_option("--cell", o->cell, "cell configuration (YAML, with a robot block)")->required();
  cmd->add_option("--trials", o->trials, "trials to collect")->check(CLI::Range(1, 1000000));
  cmd->add_option("--piles", o->piles, "instead of --trials: every trial of this many piles")->check(CLI::Range(1, 1000000));
  cmd->add_option("--shard", o->shard,
                  "K/N: only the piles p of --piles with p % N == K (shards concatenate into the whole collection)");
  cmd->add_flag("--collect-only", o->collect_only, "append the trials to the trials file and stop (no training)");
  cmd->add_option("--count", o->count, "objects per pile")->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", o->seed, "seed of the piles, the grasp draws and the classifiers");
  cmd->add_option("--out", o->out, "model file (JSON); with --collect-only and --trials-file, not needed");
  cmd->add_option("--trials-file", o->trials_file,
                  "training set the trials are appended to, and trained on in full; default: the model's name with .trials.jsonl");
  cmd->add_flag("--no-simulation", o->no_simulation, "train on the trials file as it is");
  cmd->add_option("--classifier", o->classifier, "linear_svm, random_forest, or best (by cross-validated ROC AUC)")
      ->check(CLI::IsMember({"linear_svm", "random_forest", "best"}));
  cmd->add_option("--folds", o->folds, "cross-validation folds")->check(CLI::Range(2, 100));
  cmd->add_option("--learning-curve", o->learning_curve,
                  "picture (PNG): success rate of the grasps the model accepts among the last 30 % of the trials, against the "
                  "number of trials it was trained on");
  cmd->add_flag("--leave-one-part-out", o->leave_one_part_out,
                "for each part in the trials, a model trained on the other parts' trials scored on its own: a table");
  cmd->add_option("--loop-curve", o->loop_curve,
                  "picture (PNG): success rate of the closed picking loop (binpick run, 9 and 20 objects) with models trained on "
                  "the first 25, 50, 100, 200 and all trials, and of the baseline");
  cmd->add_option("--loop-seeds", o->loop_seeds, "seeds of the closed-loop runs of --loop-curve")->delimiter(',');
  cmd->add_option("--views", o->views, "view database for --loop-curve; default: rendered from the cell's object");
  add_segmenter_option(cmd, o->segmenter);
  cmd->add_option("--threads", o->threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
  return {cmd, [o] { return run_train(*o); }};
}

}  // namespace binpick::cli
