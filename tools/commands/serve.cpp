// binpick serve: picking steps for a robot controller, one JSON request per line on stdin,
// one JSON answer per line on stdout (pipeline/serve.hpp), the state in memory.
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/pipeline/picker.hpp"
#include "binpick/pipeline/serve.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

struct ServeOptions {
  fs::path cell;
  fs::path state;
  std::optional<fs::path> views;
  std::optional<fs::path> model;
  std::optional<std::string> segmenter;
  bool reset = false;
  int threads = 2;
};

int run_serve(const ServeOptions& o) {
  const auto cell = io::load_cell_config(o.cell);
  if (fs::exists(o.state) && !fs::is_directory(o.state)) throw InputError(o.state.string(), "--state", "is not a folder");
  std::optional<planning::SweptVolumeDiscriminator> model;
  if (o.model) model = planning::SweptVolumeDiscriminator::load(*o.model);
  pipeline::PickerParams params;
  params.num_threads = o.threads;
  params.segmenter = o.segmenter;
  pipeline::Picker picker(cell, state_views(cell, o.views, o.state, o.reset, o.threads), std::move(model), params);
  if (!o.reset) picker.load(o.state);
  progress("serving: one JSON request per line on stdin (state in " + o.state.string() + ")");
  std::string line;
  for (int number = 1; std::getline(std::cin, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::string answer;
    try {
      const auto request = pipeline::parse_step_request(line, "request " + std::to_string(number), cell.limits);
      std::vector<Eigen::Vector3f> points = request.points_camera;
      Pose T_world_camera = request.T_world_camera.value_or(Pose::Identity());
      if (request.cloud) {
        const auto capture = io::load_capture(*request.cloud, cell.limits);
        points = capture_points(capture, *request.cloud);
        if (!request.T_world_camera) T_world_camera = capture.T_world_camera;
      }
      const auto result = picker.step(points, T_world_camera, request.picked);
      picker.save(o.state);  // before the answer: an answered step is never lost
      answer = pipeline::step_answer(result, request);
    } catch (const InputError& e) {
      answer = pipeline::error_answer(e.what(), "input", line);
    } catch (const IoError& e) {
      answer = pipeline::error_answer(e.what(), "io", line);
    } catch (const std::exception& e) {
      answer = pipeline::error_answer(e.what(), "failure", line);
    }
    std::cout << answer << std::endl;
  }
  return 0;
}

}  // namespace

Command add_serve(CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  CLI::App* cmd = app.add_subcommand("serve", "Picking steps for a robot controller: JSON requests on stdin, answers on stdout");
  cmd->add_option("--cell", o->cell, "cell configuration (YAML)")->required();
  cmd->add_option("--state", o->state, "state folder: loaded at the start, saved after every step")->required();
  cmd->add_option("--views", o->views, "view database; default: rendered from the cell's object, cached in the state folder");
  cmd->add_option("--model", o->model, "grasp discriminator (binpick train); default: the baseline choice (highest object)");
  cmd->add_flag("--reset", o->reset, "start over: ignore the state in the folder");
  add_segmenter_option(cmd, o->segmenter);
  cmd->add_option("--threads", o->threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
  return {cmd, [o] { return run_serve(*o); }};
}

}  // namespace binpick::cli
