#pragma once
/// @file
/// View planning for a cell (paper Sec. 3): the cell's robot placed in it, its ViewPlanner,
/// and the plan written as VIEW.json and drawn like the paper's Figs. 4 and 8.

#include <filesystem>
#include <optional>

#include "binpick/io/cell_config.hpp"
#include "binpick/pipeline/cell.hpp"
#include "binpick/planning/occupancy_map.hpp"
#include "binpick/planning/view_planner.hpp"

namespace binpick::pipeline {

/// The cell's robot (its URDF loaded with the package map), base pose, sensor link and start
/// configuration.
/// @throws InputError when the cell has no robot block, or for a bad URDF, an unknown link or a
///         start configuration of the wrong size or outside the joint limits
planning::RobotPlacement robot_placement(const Cell& cell);

/// The cell's ViewPlanner: its robot, bin, table, sensor and view_planning block.
planning::ViewPlanner view_planner(const Cell& cell, int num_threads = 2);

/// VIEW.json: the chosen T_world_camera, its joints (by name), its score, and every candidate
/// (face, distance, roll, T_world_camera, score or rejection and reason). Written atomically.
void save_view_plan(const planning::ViewPlan& plan, const planning::RobotPlacement& robot, bool first_trial,
                    const std::filesystem::path& path);

/// A top view of the bin: occupied cells above the bottom grey, occluded cells red and those the
/// chosen view is predicted to reveal green (when a map is given), the
/// bin bottom's outline, and each candidate's position as a dot coloured from blue (low score)
/// to yellow (the best, ringed); rejected candidates as small grey crosses; a scale bar, the
/// bin frame's axes and a legend band with the plan's numbers below. PNG, atomically.
void save_view_picture(const planning::ViewPlan& plan, const geometry::Bin& bin, const planning::OccupancyMap* map,
                       const std::filesystem::path& path);

}  // namespace binpick::pipeline
