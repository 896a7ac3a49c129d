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

namespace binpick::cli {

namespace fs = std::filesystem;

/// A subcommand and what runs it when it was given.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

void progress(const std::string& line);

/// Segmentation, Algorithm 1 and reuse settings from the cell's recognition block (and --segmenter);
/// the ViewCoverage cell from the sensor's focal length.
perception::IncrementalParams recognition_params(const io::CellConfig& cell, const std::optional<std::string>& segmenter);

perception::EstimatorParams estimator_params(const io::CellConfig& cell, int threads);

/// The view database from `views`, or rendered from the cell's object.
perception::ViewDatabase load_or_build_views(const io::CellConfig& cell, const std::optional<fs::path>& views, int threads);

/// The capture's points (camera frame).
/// @throws InputError when the coordinates look like millimetres
std::vector<Eigen::Vector3f> capture_points(const io::CapturedCloud& capture, const fs::path& path);

/// Adds --segmenter (euclidean or region_growing).
void add_segmenter_option(CLI::App* cmd, std::optional<std::string>& segmenter);

}  // namespace binpick::cli
