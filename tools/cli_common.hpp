#pragma once
// Helpers shared by the CLI commands: settings from the cell, view databases, captures.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Core>

#include "binpick/io/cell_config.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/perception/incremental_recognizer.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/pipeline/picker.hpp"

namespace binpick::cli {

namespace fs = std::filesystem;
using pipeline::estimator_params;
using pipeline::recognition_params;

/// A subcommand and what runs it when it was given.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

void progress(const std::string& line);

/// The view database from `views`, or rendered from the cell's object.
/// The discriminator at `path` (none without one), with a warning when it was trained with
/// another gripper than the cell's.
std::optional<planning::SweptVolumeDiscriminator> load_model(const std::optional<fs::path>& path, const pipeline::Cell& cell);

perception::ViewDatabase load_or_build_views(const pipeline::Cell& cell, const std::optional<fs::path>& views, int threads);

/// The view database of a state folder (binpick step, binpick serve): `views`, else the one
/// cached in the folder, else rendered from the cell's object and cached there.
perception::ViewDatabase state_views(const pipeline::Cell& cell, const std::optional<fs::path>& views, const fs::path& state,
                                     bool reset, int threads);

/// The options of a command that keeps a Picker's state in a folder (step, serve).
struct StateFolderOptions {
  fs::path cell;
  fs::path state;
  std::optional<fs::path> views;
  std::optional<fs::path> model;
  std::optional<perception::SegmenterType> segmenter;
  bool reset = false;
  int threads = 2;
  double wait = 0;  ///< [s] for another process's lock on the state folder
};

/// Adds --cell, --state (with `state_help`), --views, --model, --reset, --segmenter, --threads,
/// --wait.
void add_state_folder_options(CLI::App* cmd, StateFolderOptions& o, const std::string& state_help);

/// Each on its own line, "binpick: warning: " first (stderr).
void print_warnings(const std::vector<std::string>& warnings);

/// The cell file (pipeline::load_cell, or without its robot block for a command that needs
/// none), its object's warnings printed (io::load_object_model: units, a mesh that is not
/// watertight, convex-hull physics of a concave mesh).
pipeline::Cell load_cell(const fs::path& path, bool with_robot = true);

/// The cell's Picker with the state in the folder (none with --reset, or at the first step).
/// @throws InputError when --state is a file, or for a bad model, view database or state
pipeline::Picker state_folder_picker(const pipeline::Cell& cell, const StateFolderOptions& o);

/// The capture's points (camera frame), checked to be in metres.
/// @throws InputError when the coordinates look like millimetres
const std::vector<Eigen::Vector3f>& capture_points(const io::CapturedCloud& capture, const fs::path& path);

/// Adds --segmenter (euclidean or region_growing).
void add_segmenter_option(CLI::App* cmd, std::optional<perception::SegmenterType>& segmenter);

/// Adds --hypotheses (cvfh, ppf or cvfh+ppf), which replaces the cell's recognition.hypotheses.
void add_hypotheses_option(CLI::App* cmd, std::optional<perception::HypothesisSource>& hypotheses);

}  // namespace binpick::cli
