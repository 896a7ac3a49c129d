// binpick run: the closed picking loop in the simulated cell.
#include <cstdio>
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/harness/picking.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

struct RunOptions {
  fs::path cell;
  std::optional<fs::path> model;
  bool no_model = false;
  int count = 9;
  std::uint64_t seed = 1;
  bool fixed_view = false;
  int max_steps = 0;
  int refills = 0;
  std::optional<fs::path> views;
  std::optional<fs::path> out;
  std::optional<perception::SegmenterType> segmenter;
  int threads = 2;
};

int run_run(const RunOptions& o) {
  if (o.no_model == o.model.has_value()) throw InputError("parameter", "--model", "give either --model MODEL or --no-model");
  const auto cell = load_cell(o.cell);
  auto model = load_model(o.model, cell);
  const auto views = load_or_build_views(cell, o.views, o.threads);
  harness::PickingRunParams params;
  params.count = o.count;
  params.seed = o.seed;
  params.planned_views = !o.fixed_view && cell.robot.has_value();
  params.max_steps = o.max_steps;
  params.refills = o.refills;
  params.segmenter = o.segmenter;
  params.num_threads = o.threads;
  params.progress = progress;
  const auto r = harness::run_picking(cell, views, std::move(model), params);
  double view = 0, recognition = 0, selection = 0, trial = 0;
  for (const auto& s : r.steps) view += s.view_seconds, recognition += s.recognition_seconds, selection += s.selection_seconds, trial += s.trial_seconds;
  const double n = static_cast<double>(std::max<std::size_t>(1, r.steps.size()));
  int fallbacks = 0;
  for (const auto& s : r.steps) fallbacks += static_cast<int>(s.fallbacks.size());
  const std::string spilled = r.spilled > 0 ? ", " + std::to_string(r.spilled) + " knocked out of it" : "";
  std::printf("%s: %d/%d picks held (success rate %.2f), %d of %d objects left in the bin%s (%s); per step: view %.3f s, "
              "recognition %.3f s, grasp choice %.3f s, simulated trial %.3f s; peak resident memory %.0f MB; bins emptied %d/%d, "
              "fallbacks %d\n",
              o.no_model ? "baseline" : "discriminator", r.successes, r.picks, r.success_rate(), r.remaining, o.count, spilled.c_str(),
              r.stop.c_str(),
              view / n, recognition / n, selection / n, trial / n, static_cast<double>(r.peak_resident_bytes) / (1 << 20),
              r.bins_emptied, r.piles, fallbacks);
  if (o.out) harness::save_picking_run(r, o.no_model ? "baseline" : "discriminator " + o.model->string(), *o.out);
  return 0;
}

}  // namespace

Command add_run(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("run", summary_of("run"));
  cmd->add_option("--cell", o->cell, "cell configuration (YAML, with a robot block)")->required();
  cmd->add_option("--model", o->model, "grasp discriminator (from binpick train)");
  cmd->add_flag("--no-model", o->no_model, "the baseline: the highest object's first feasible grasp");
  cmd->add_option("--count", o->count, "objects to drop")->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", o->seed, "seed of the pile and the sensor noise");
  cmd->add_flag("--fixed-view", o->fixed_view, "capture from the cell's sensor pose instead of the planned one");
  cmd->add_option("--max-steps", o->max_steps, "step limit per pile (0: three per object)")->check(CLI::Range(0, 100000));
  cmd->add_option("--refills", o->refills, "piles after the first: the bin emptied and refilled when a pile ends")
      ->check(CLI::Range(0, 10000));
  cmd->add_option("--views", o->views, "view database; default: rendered from the cell's object");
  cmd->add_option("--out", o->out, "run report (JSON): every step's choice, outcome and timings");
  add_segmenter_option(cmd, o->segmenter);
  cmd->add_option("--threads", o->threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
  return {cmd, [o] { return run_run(*o); }};
}

}  // namespace binpick::cli
