// binpick step: one picking step on a PCD file, with the state kept in a folder.
#include <cmath>
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/pipeline/picker.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

struct StepOptions {
  fs::path cell;
  fs::path cloud;
  fs::path state;
  std::optional<fs::path> views;
  std::optional<fs::path> out;
  std::optional<fs::path> picture;
  std::optional<fs::path> camera_pose;
  std::optional<std::string> segmenter;
  std::optional<fs::path> model;
  bool reset = false;
  std::vector<int> picked;
  int threads = 2;
};

int run_step(const StepOptions& o) {
  const auto cell = io::load_cell_config(o.cell);
  auto capture = io::load_capture(o.cloud, cell.limits);
  if (o.camera_pose) capture.T_world_camera = io::load_camera_pose(*o.camera_pose);
  const auto points = capture_points(capture, o.cloud);
  if (fs::exists(o.state) && !fs::is_directory(o.state)) throw InputError(o.state.string(), "--state", "is not a folder");
  std::optional<planning::SweptVolumeDiscriminator> model;
  if (o.model) model = planning::SweptVolumeDiscriminator::load(*o.model);
  pipeline::PickerParams params;
  params.num_threads = o.threads;
  params.segmenter = o.segmenter;
  pipeline::Picker picker(cell, state_views(cell, o.views, o.state, o.reset, o.threads), std::move(model), params);
  if (!o.reset) picker.load(o.state);
  const auto result = picker.step(points, capture.T_world_camera, o.picked);
  if (o.out) pipeline::save_step_report(result, *o.out);
  if (o.picture) picker.save_picture(result, *o.picture);
  picker.save(o.state);  // last: killed before this, the step reruns the same
  const auto& grasp = result.grasp;
  const auto& drag = result.drag;
  const auto& next = result.next_view;
  const auto& r = result.recognition;
  int reused = 0, merged = 0;
  for (const auto& t : r.objects) reused += t.reused;
  for (const auto& c : r.merged.segments) merged += c.merged;
  std::cout << "step " << result.step << " (" << (result.incremental ? "incremental" : "full") << "): "
            << r.objects.size() << " detections (" << reused << " reused, " << r.objects.size() - reused
            << " estimated), " << r.gone.size() << " gone; " << merged << "/" << r.merged.segments.size()
            << " previous segments merged; " << r.total_seconds << " s";
  if (grasp) {
    if (grasp->found()) {
      const auto& g = grasp->candidates.front();
      std::cout << "; grasp " << g.grasp << " of object " << g.object_id;
      if (g.probability >= 0) std::cout << " (p " << g.probability << ")";
    } else {
      std::cout << "; no grasp is pickable";
      if (drag && drag->found())
        std::cout << ", drag object " << drag->object_id << " " << std::lround(drag->distance * 1000) << " mm off the wall";
    }
  }
  if (next && next->plan.found())
    std::cout << "; next view sees " << next->plan.candidates[static_cast<std::size_t>(next->plan.best)].score << " of "
              << next->plan.occluded_cells << " occluded cells";
  if (o.out) std::cout << "; wrote " << o.out->string();
  std::cout << "\n";
  return 0;
}

}  // namespace

Command add_step(CLI::App& app) {
  auto o = std::make_shared<StepOptions>();
  CLI::App* cmd = app.add_subcommand("step", "One picking step: recognition (incremental after the first step), the grasp, the next sensor pose");
  cmd->add_option("--cell", o->cell, "cell configuration (YAML)")->required();
  cmd->add_option("--cloud", o->cloud, "capture (PCD, camera frame, T_world_camera in VIEWPOINT)")->required();
  cmd->add_option("--state", o->state, "state folder (created at the first step)")->required();
  cmd->add_option("--views", o->views, "view database; default: rendered from the cell's object, cached in the state folder");
  cmd->add_option("--out", o->out, "step report (JSON)");
  cmd->add_option("--picture", o->picture, "top view of the bin (PNG): new points red, merged points green, objects outlined");
  cmd->add_option("--camera-pose", o->camera_pose, "JSON file with T_world_camera, instead of VIEWPOINT");
  cmd->add_option("--model", o->model, "grasp discriminator (binpick train); default: the baseline choice (highest object)");
  cmd->add_flag("--reset", o->reset, "start over: ignore the state in the folder");
  cmd->add_option("--picked", o->picked,
                  "ids (from the last step's report) of the objects the robot took since: forgotten, so that a thin part's "
                  "points are not taken for unchanged");
  add_segmenter_option(cmd, o->segmenter);
  cmd->add_option("--threads", o->threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
  return {cmd, [o] { return run_step(*o); }};
}

}  // namespace binpick::cli
