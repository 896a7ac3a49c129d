// binpick simulate: a pile dropped in the simulated cell, captured and picked, as a sequence.
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/harness/sequence.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

struct SimulateOptions {
  fs::path cell;
  std::optional<fs::path> object;
  double object_scale = 1.0;
  int count = 9;
  int picks = 2;
  int captures = 1;
  std::uint64_t seed = 1;
  fs::path out;
  bool no_noise = false;
  bool force = false;
  bool planned_views = false;
  bool view_oracle = false;
  int threads = 2;
};

int run_simulate(const SimulateOptions& o) {
  pipeline::Cell cell = load_cell(o.cell);
  if (o.object) {
    if (!fs::is_regular_file(*o.object)) throw InputError(o.object->string(), "--object", "mesh file not found");
    cell.object = io::ObjectConfig{};
    cell.object.mesh = fs::absolute(*o.object);
    cell.object.scale = o.object_scale;
  }
  harness::SequenceParams params;
  params.count = o.count;
  params.picks = o.picks;
  params.captures = o.captures;
  params.seed = o.seed;
  params.noise = !o.no_noise;
  params.overwrite = o.force;
  params.planned_views = o.planned_views || o.view_oracle;
  params.view_oracle = o.view_oracle;
  params.num_threads = o.threads;
  params.progress = progress;
  const auto result = harness::simulate_sequence(cell, params, o.out);
  std::cout << "wrote " << result.frames << " frames to " << result.folder.string() << " (" << result.picks_held << "/"
            << o.picks << " picks held)\n";
  return 0;
}

}  // namespace

Command add_simulate(CLI::App& app) {
  auto o = std::make_shared<SimulateOptions>();
  CLI::App* cmd = app.add_subcommand("simulate", summary_of("simulate"));
  cmd->add_option("--cell", o->cell, "cell configuration (YAML)")->required();
  cmd->add_option("--object", o->object, "object mesh file (STL, OBJ, PLY, DAE); replaces the cell's object");
  cmd->add_option("--object-scale", o->object_scale, "unit scale of --object (0.001 for millimetres)")->check(CLI::PositiveNumber);
  cmd->add_option("--count", o->count, "objects to drop")->check(CLI::Range(1, 1000));
  cmd->add_option("--picks", o->picks, "picks; the sequence has (picks + 1) x captures frames")->check(CLI::Range(0, 1000));
  cmd->add_option("--captures", o->captures, "frames of each pile before the next pick, each with its own noise")
      ->check(CLI::Range(1, 1000));
  cmd->add_option("--seed", o->seed, "seed of the drop and the sensor noise");
  cmd->add_option("--out", o->out, "output folder (must not exist unless --force)")->required();
  cmd->add_flag("--no-noise", o->no_noise, "ideal sensor: exact depths, no shadows");
  cmd->add_flag("--planned-views", o->planned_views,
                "capture each frame from the view planner's pose (needs the cell's robot block)");
  cmd->add_flag("--view-oracle", o->view_oracle,
                "with planned views, also capture from every kept candidate: the best one's reveal and the ranking's correlation (slow)");
  cmd->add_flag("--force", o->force, "replace an existing output folder");
  cmd->add_option("--threads", o->threads, "rendering threads (0: all cores)")->check(CLI::Range(0, 256));
  return {cmd, [o] { return run_simulate(*o); }};
}

}  // namespace binpick::cli
