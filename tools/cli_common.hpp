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
perception::ViewDatabase load_or_build_views(const io::CellConfig& cell, const std::optional<fs::path>& views, int threads);

/// The view database of a state folder (binpick step, binpick serve): `views`, else the one
/// cached in the folder, else rendered from the cell's object and cached there.
perception::ViewDatabase state_views(const io::CellConfig& cell, const std::optional<fs::path>& views, const fs::path& state,
                                     bool reset, int threads);

/// The capture's points (camera frame).
/// @throws InputError when the coordinates look like millimetres
std::vector<Eigen::Vector3f> capture_points(const io::CapturedCloud& capture, const fs::path& path);

/// Adds --segmenter (euclidean or region_growing).
void add_segmenter_option(CLI::App* cmd, std::optional<std::string>& segmenter);

}  // namespace binpick::cli
