// binpick plan-view: the next sensor pose (paper Sec. 3), from the step state's occupancy map
// or, without one, for the first trial.
#include <cstdio>
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/pipeline/pick_step.hpp"
#include "binpick/pipeline/view_planning.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

struct PlanViewOptions {
  fs::path cell;
  std::optional<fs::path> state;
  std::optional<fs::path> out;
  std::optional<fs::path> picture;
  int threads = 2;
};

int run_plan_view(const PlanViewOptions& o) {
  const auto cell = load_cell(o.cell);
  const auto planner = pipeline::view_planner(cell, o.threads);
  std::optional<pipeline::StepState> state;
  if (o.state) {
    if (!fs::is_directory(*o.state)) throw InputError(o.state->string(), "--state", "is not a folder");
    state = pipeline::load_step_state(*o.state);
    if (!state) throw InputError(o.state->string(), "--state", "holds no step state (run binpick step first)");
  }
  const bool first = !state || state->occupancy.empty();
  std::optional<planning::OccupancyMap> map;
  std::vector<geometry::TriangleMesh> objects_world;  // what the last step recognized, in the scene model
  if (!first) {
    if (state->occupancy_resolution != cell.occupancy.resolution)
      throw InputError(o.state->string(), "occupancy_resolution",
                       "the state's occupancy map has " + std::to_string(state->occupancy_resolution) + " m cells, the cell's view_planning " +
                           std::to_string(cell.occupancy.resolution) + " m");
    map = pipeline::occupancy_map(*state, cell.bin);
    const auto mesh = io::load_object_model(cell.object, cell.limits).mesh;
    for (const auto& object : state->memory.objects) objects_world.push_back(mesh.transformed(object.detection.T_world_object));
  }
  const auto plan = first ? planner.plan_first_trial() : planner.plan_later_trial(*map, objects_world);
  if (o.out) pipeline::save_view_plan(plan, planner.robot(), first, *o.out);
  if (o.picture) pipeline::save_view_picture(plan, cell.bin, map ? &*map : nullptr, *o.picture);
  const auto name = [](const planning::ViewCandidate& c) {
    return c.face < 0 ? std::string("the cell's sensor pose") : "face " + std::to_string(c.face);
  };
  if (!plan.found()) {
    std::string reasons;
    for (const auto& c : plan.candidates)
      reasons += "\n  " + name(c) + " at " + std::to_string(c.distance) + " m: " +
                 planning::to_string(c.rejection) + " (" + c.reason + ")";
    throw InputError(o.cell.string(), "robot", "no candidate view is reachable and collision-free:" + reasons);
  }
  const auto& best = plan.candidates[static_cast<std::size_t>(plan.best)];
  int kept = 0;
  for (const auto& c : plan.candidates) kept += c.rejection == planning::Rejection::None;
  const Vec3 eye = best.T_world_camera.translation();
  char line[320];
  if (first)
    std::snprintf(line, sizeof(line), "first trial: %d of %zu candidates kept; chosen %s at %.2f m, score %.3f m^2 of %.3f m^2 bin bottom",
                  kept, plan.candidates.size(), name(best).c_str(), best.distance, best.score, plan.bottom_area);
  else
    std::snprintf(line, sizeof(line), "later trial: %d of %zu candidates kept; chosen %s at %.2f m, predicted to reveal %.0f of %d occluded cells", kept,
                  plan.candidates.size(), name(best).c_str(), best.distance, best.score, plan.occluded_cells);
  std::cout << line;
  if (!first && best.face < 0) {  // kept by the switch margin: say what it was kept over
    const planning::ViewCandidate* most = &best;
    for (const auto& c : plan.candidates)
      if (c.rejection == planning::Rejection::None && c.score > most->score) most = &c;
    if (most != &best) {
      std::snprintf(line, sizeof(line), " (the most revealing, %s at %.2f m, predicts %.0f: within the switch margin)", name(*most).c_str(),
                    most->distance, most->score);
      std::cout << line;
    }
  }
  std::snprintf(line, sizeof(line), "; camera at [%.3f %.3f %.3f]", eye.x(), eye.y(), eye.z());
  std::cout << line;
  if (o.out) std::cout << "; wrote " << o.out->string();
  std::cout << "\n";
  return 0;
}

}  // namespace

Command add_plan_view(CLI::App& app) {
  auto o = std::make_shared<PlanViewOptions>();
  CLI::App* cmd = app.add_subcommand("plan-view", summary_of("plan-view"));
  cmd->add_option("--cell", o->cell, "cell configuration (YAML) with a robot block")->required();
  cmd->add_option("--state", o->state, "step state folder: plan from its occupancy map (later trials)");
  cmd->add_option("--out", o->out, "the plan (JSON): chosen pose, joints, score, every candidate");
  cmd->add_option("--picture", o->picture, "top view (PNG): occupied and occluded cells, those the chosen view would reveal, candidates by score");
  cmd->add_option("--threads", o->threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
  return {cmd, [o] { return run_plan_view(*o); }};
}

}  // namespace binpick::cli
