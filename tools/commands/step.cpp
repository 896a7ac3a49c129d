// binpick step: one picking step on a PCD file, with the state kept in a folder.
#include <chrono>
#include <cmath>
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/io/folder_lock.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/pipeline/picker.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

struct StepOptions : StateFolderOptions {
  fs::path cloud;
  std::optional<fs::path> out;
  std::optional<fs::path> picture;
  std::optional<fs::path> camera_pose;
  std::vector<int> picked;
  std::optional<std::string> last_pick;  // held | failed
};

int run_step(const StepOptions& o) {
  const auto cell = pipeline::load_cell(o.cell);
  auto capture = io::load_capture(o.cloud, cell.limits);
  if (o.camera_pose) capture.T_world_camera = io::load_camera_pose(*o.camera_pose);
  const auto& points = capture_points(capture, o.cloud);
  const io::FolderLock lock(o.state, o.wait);  // one step at a time per state folder
  auto picker = state_folder_picker(cell, o);
  if (o.last_pick) picker.report_last_pick(*o.last_pick == "held");
  const auto result = picker.step(points, capture.T_world_camera, o.picked);
  print_warnings(result.warnings);
  const auto t_files = std::chrono::steady_clock::now();
  if (o.out) pipeline::save_step_report(result, *o.out, {fs::absolute(o.cell), fs::absolute(o.cloud)});
  if (o.picture) picker.save_picture(result, *o.picture);
  picker.save(o.state);  // last: killed before this, the step reruns the same
  const double files_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_files).count();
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
            << " previous segments merged; " << result.total_seconds << " s";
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
  std::cout << " (files and state " << files_seconds << " s)\n";
  return 0;
}

}  // namespace

Command add_step(CLI::App& app) {
  auto o = std::make_shared<StepOptions>();
  CLI::App* cmd = app.add_subcommand("step", summary_of("step"));
  add_state_folder_options(cmd, *o, "state folder (created at the first step)");
  cmd->add_option("--cloud", o->cloud, "capture (PCD, camera frame, T_world_camera in VIEWPOINT)")->required();
  cmd->add_option("--out", o->out, "step report (JSON)");
  cmd->add_option("--picture", o->picture, "top view of the bin (PNG) at the sensor's resolution, with a legend: points, detections, grasp, drag, next view");
  cmd->add_option("--camera-pose", o->camera_pose, "JSON file with T_world_camera, instead of VIEWPOINT");
  cmd->add_option("--picked", o->picked,
                  "ids (from the last step's report) of the objects the robot took since: forgotten, so that a thin part's "
                  "points are not taken for unchanged");
  cmd->add_option("--last-pick", o->last_pick,
                  "what the robot's try of the last step's chosen grasp did: held (the object is forgotten, as --picked, "
                  "and the failures around it) or failed (that grasp is not tried again on it; three failures give it up)")
      ->check(CLI::IsMember({"held", "failed"}));
  return {cmd, [o] { return run_step(*o); }};
}

}  // namespace binpick::cli
