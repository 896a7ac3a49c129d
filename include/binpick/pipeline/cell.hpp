#pragma once
/// @file
/// A loaded cell: the cell file's contents and the parameters of the algorithms it sets, each
/// read through its Params' schema (binpick/params.hpp). The rest of the library takes this.

#include <filesystem>
#include <vector>

#include "binpick/io/cell_config.hpp"
#include "binpick/perception/cvfh_crh_icp_estimator.hpp"
#include "binpick/perception/incremental_recognizer.hpp"
#include "binpick/planning/grasp_selection.hpp"
#include "binpick/planning/occupancy_map.hpp"
#include "binpick/planning/view_planner.hpp"

namespace binpick::pipeline {

/// io::CellConfig's fields (bin, table, sensor, object, robot, gripper, limits) and the blocks
/// the layers above io define, starting from the cell defaults of their schemas.
struct Cell : io::CellConfig {
  /// `recognition`: segmentation, Algorithm 1, reuse. The derived fields (voxel size,
  /// clustering distance) are recognition_params()'s unless the file sets them (`given`).
  perception::IncrementalParams recognition;
  perception::EstimatorParams estimator;            ///< `recognition`: hypotheses, acceptance
  planning::ViewPlannerParams view_planning;        ///< `view_planning`
  planning::OccupancyMapParams occupancy;           ///< `view_planning.occupancy_resolution`
  planning::GraspSelectionParams grasp_selection;   ///< `grasp_selection`

  Cell();

  /// The blocks above, bound to this cell's members (what io reads and writes).
  std::vector<io::CellSection> sections();
};

/// Reads a cell file: io::load_cell_config with the sections of Cell, nothing resolved.
/// @throws InputError as load_cell_config() does
Cell read_cell(const std::filesystem::path& path, bool with_robot = true);

/// Reads a cell file (read_cell) and, when its robot's
/// URDF has fingers that move below the tool link (robot::find_urdf_gripper), takes the
/// gripper from them: the finger dimensions, the opening range and the finger joints, so that
/// grasp planning, the swept volume and the simulated fingers match the URDF. The file's
/// gripper block, where it gives dimensions, must agree with the URDF's within `tolerance`.
/// `with_robot` false: the robot block is left out (a command that needs no robot).
/// @throws InputError naming the field: a tool frame that does not fit the fingers
///         (robot.tool_link), a gripper dimension that disagrees (gripper.FIELD), or any error
///         of load_cell_config() and robot_placement()
Cell load_cell(const std::filesystem::path& path, bool with_robot = true, double tolerance = 0.003);

/// Writes the cell (io::save_cell_config with its sections), atomically.
void save_cell(const Cell& cell, const std::filesystem::path& path);

/// The cell file as save_cell() writes it: every field, the defaults included.
std::string cell_text(const Cell& cell);

/// The reference of the cell file's blocks whose fields come from the Params' schemas
/// (sensor.noise, recognition, view_planning, grasp_selection): a markdown table each, the
/// defaults a cell starts from. docs/cell.md holds it (`binpick cell --reference`).
std::string cell_reference();

}  // namespace binpick::pipeline
