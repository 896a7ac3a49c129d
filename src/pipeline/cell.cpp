#include "binpick/pipeline/cell.hpp"

#include <cmath>

#include "binpick/error.hpp"
#include "binpick/pipeline/view_planning.hpp"

namespace binpick::pipeline {

Cell::Cell() {
  perception::IncrementalParams::schema().apply_cell_defaults(recognition);
  perception::EstimatorParams::schema().apply_cell_defaults(estimator);
  planning::ViewPlannerParams::schema().apply_cell_defaults(view_planning);
  planning::OccupancyMapParams::schema().apply_cell_defaults(occupancy);
  planning::GraspSelectionParams::schema().apply_cell_defaults(grasp_selection);
}

std::vector<io::CellSection> Cell::sections() {
  auto recognition_fields = perception::IncrementalParams::schema().bind(recognition);
  for (auto& f : perception::EstimatorParams::schema().bind(estimator)) recognition_fields.push_back(std::move(f));
  auto view_fields = planning::ViewPlannerParams::schema().bind(view_planning);
  for (auto& f : planning::OccupancyMapParams::schema().bind(occupancy)) view_fields.push_back(std::move(f));
  return {{"recognition", std::move(recognition_fields)},
          {"view_planning", std::move(view_fields)},
          {"grasp_selection", planning::GraspSelectionParams::schema().bind(grasp_selection)}};
}

Cell read_cell(const std::filesystem::path& path, bool with_robot) {
  Cell cell;
  static_cast<io::CellConfig&>(cell) = io::load_cell_config(path, with_robot, cell.sections());
  return cell;
}

Cell load_cell(const std::filesystem::path& path, bool with_robot, double tolerance) {
  Cell cell = read_cell(path, with_robot);
  if (!cell.robot) return cell;
  const auto placement = robot_placement(cell);
  const auto& gripper = placement.gripper;
  if (!gripper) return cell;
  auto& g = cell.gripper;
  if (g.geometry_in_file) {
    for (const auto& [field, member, doc] : geometry::kGripperLengths) {
      const double given = g.geometry.*member, measured = gripper->geometry.*member;
      if (std::abs(given - measured) > tolerance)
        throw InputError(cell.source.string(), std::string("gripper.") + field,
                         std::to_string(given) + " m, but the URDF's fingers below " + cell.robot->tool_link + " measure " +
                             std::to_string(measured) + " m (leave the field out to take the URDF's)");
    }
  }
  g.geometry = gripper->geometry;
  g.finger_joints.clear();
  for (int j : gripper->finger_joints) g.finger_joints.push_back(placement.robot.joints()[static_cast<std::size_t>(j)].name);
  return cell;
}

void save_cell(const Cell& cell, const std::filesystem::path& path) {
  Cell copy = cell;  // the sections bind to a cell they may write to
  io::save_cell_config(copy, path, copy.sections());
}

std::string cell_text(const Cell& cell) {
  Cell copy = cell;
  return io::cell_config_text(copy, copy.sections());
}

std::string cell_reference() {
  Cell defaults;
  std::string text = "### `sensor.intrinsics`\n\nThose of `sensor.model: kinect`; another model starts from its own. Without "
                     "`sensor.model`, every field is required.\n\n" +
                     reference_table(geometry::Intrinsics::schema().bind(defaults.sensor.camera.intrinsics));
  text += "\n### `sensor.noise`\n\nThe defaults of `sensor.model: kinect`; another model starts from its own.\n\n" +
          reference_table(geometry::NoiseParams::schema().bind(defaults.sensor.camera.noise));
  text += "\n### `gripper`\n\nThe lengths are measured from the URDF instead where its fingers move below the tool link (then, "
          "if given, they must agree within 3 mm); `finger_joints` (a list of the URDF's joint names) is described above.\n\n" +
          reference_table(io::GripperConfig::schema().bind(defaults.gripper));
  for (const auto& section : defaults.sections()) text += "\n### `" + section.key + "`\n\n" + reference_table(section.fields);
  text += "\n### `limits`\n\nCaps on what is read for the cell, so that a mangled or hostile file is an error instead of "
          "exhausting memory.\n\n" +
          reference_table(io::InputLimits::schema().bind(defaults.limits));
  return text;
}

}  // namespace binpick::pipeline
