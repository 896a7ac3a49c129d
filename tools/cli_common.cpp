#include "cli_common.hpp"

#include <algorithm>
#include <cmath>
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/io/atomic_file.hpp"

namespace binpick::cli {

void progress(const std::string& line) { std::cerr << "binpick: " << line << std::endl; }

void print_warnings(const std::vector<std::string>& warnings) {
  for (const auto& warning : warnings) std::cerr << "binpick: warning: " << warning << "\n";
}

pipeline::Cell load_cell(const fs::path& path, bool with_robot) {
  auto cell = pipeline::load_cell(path, with_robot);
  print_warnings(io::load_object_model(cell.object, cell.limits).warnings);
  return cell;
}

perception::ViewDatabase load_or_build_views(const pipeline::Cell& cell, const std::optional<fs::path>& views, int threads) {
  return views ? perception::ViewDatabase::load(*views) : pipeline::cell_views(cell, threads);
}

perception::ViewDatabase state_views(const pipeline::Cell& cell, const std::optional<fs::path>& views, const fs::path& state,
                                     bool reset, int threads) {
  if (views) return perception::ViewDatabase::load(*views);
  const fs::path cached = state / "views.views";
  if (fs::exists(cached) && !reset) {
    auto db = perception::ViewDatabase::load(cached);
    const auto object = geometry::identity_of(io::load_object_model(cell.object, cell.limits));
    if (db.object().known() && db.object().hash != object.hash)
      throw InputError(cached.string(), "object",
                       "the state folder was made for " + db.object().describe() + ", the cell's object is " + object.describe() +
                           "; --reset starts afresh");
    return db;
  }
  progress("rendering the view database of the cell's object into " + cached.string());
  auto db = load_or_build_views(cell, std::nullopt, threads);
  io::create_folder(state);
  db.save(cached);
  return db;
}

void add_state_folder_options(CLI::App* cmd, StateFolderOptions& o, const std::string& state_help) {
  cmd->add_option("--cell", o.cell, "cell configuration (YAML)")->required();
  cmd->add_option("--state", o.state, state_help)->required();
  cmd->add_option("--views", o.views, "view database; default: rendered from the cell's object, cached in the state folder");
  cmd->add_option("--model", o.model, "grasp discriminator (binpick train); default: the baseline choice (highest object)");
  cmd->add_flag("--reset", o.reset, "start over: ignore the state in the folder");
  add_segmenter_option(cmd, o.segmenter);
  cmd->add_option("--threads", o.threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
  cmd->add_option("--wait", o.wait, "seconds to wait for another binpick step or serve on the state folder (default: exit 2)")
      ->check(CLI::Range(0.0, 86400.0));
}

std::optional<planning::SweptVolumeDiscriminator> load_model(const std::optional<fs::path>& path, const pipeline::Cell& cell) {
  if (!path) return std::nullopt;
  auto model = planning::SweptVolumeDiscriminator::load(*path);
  if (model.gripper()) {
    const std::string difference = planning::gripper_difference(*model.gripper(), cell.gripper.geometry);
    if (!difference.empty())
      std::cerr << "binpick: warning: " << path->string() << " was trained with another gripper (" << difference
                << "): its probabilities may not hold for this one; train a model on trials with it (binpick train)\n";
  }
  return model;
}

pipeline::Picker state_folder_picker(const pipeline::Cell& cell, const StateFolderOptions& o) {
  if (fs::exists(o.state) && !fs::is_directory(o.state)) throw InputError(o.state.string(), "--state", "is not a folder");
  auto model = load_model(o.model, cell);
  pipeline::PickerParams params;
  params.num_threads = o.threads;
  params.segmenter = o.segmenter;
  pipeline::Picker picker(cell, state_views(cell, o.views, o.state, o.reset, o.threads), std::move(model), params);
  if (!o.reset) picker.load(o.state);
  return picker;
}

const std::vector<Eigen::Vector3f>& capture_points(const io::CapturedCloud& capture, const fs::path& path) {
  pipeline::check_capture_units(capture.points, path.string(), "x/y/z");
  return capture.points;
}

namespace {

// An enum option by the names the cell file takes for it ("--segmenter region_growing").
template <class E>
void add_enum_option(CLI::App* cmd, const std::string& name, std::optional<E>& value,
                     const std::vector<std::pair<std::string, E>>& names, const std::string& help) {
  std::vector<std::string> keys;
  for (const auto& n : names) keys.push_back(n.first);
  cmd->add_option_function<std::string>(
         name,
         [&value, names](const std::string& text) {
           for (const auto& [key, e] : names)
             if (key == text) value = e;
         },
         help + "; default: the cell's")
      ->check(CLI::IsMember(keys));
}

}  // namespace

void add_segmenter_option(CLI::App* cmd, std::optional<perception::SegmenterType>& segmenter) {
  add_enum_option(cmd, "--segmenter", segmenter, perception::segmenter_names(), "segmenter: euclidean is the paper's");
}

void add_hypotheses_option(CLI::App* cmd, std::optional<perception::HypothesisSource>& hypotheses) {
  add_enum_option(cmd, "--hypotheses", hypotheses, perception::hypothesis_names(), "pose hypotheses: cvfh is the paper's");
}

}  // namespace binpick::cli
