#include "binpick/pipeline/view_planning.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "binpick/error.hpp"
#include "binpick/robot/srdf.hpp"
#include "internal/json.hpp"
#include "write_png.hpp"

namespace binpick::pipeline {

planning::RobotPlacement robot_placement(const io::CellConfig& cell) {
  if (!cell.robot) throw InputError(cell.source.string(), "robot", "view planning needs a robot block in the cell");
  const auto& r = *cell.robot;
  robot::RobotModelParams params;
  for (const auto& [name, dir] : r.packages) params.packages[name] = dir;
  params.disabled_collisions = r.disabled_collisions;
  params.limits = cell.limits;
  params.extra_frames = r.frames;
  robot::Srdf srdf;
  if (!r.srdf.empty()) {
    srdf = robot::load_srdf(r.srdf, cell.limits);
    params.disabled_collisions.insert(params.disabled_collisions.end(), srdf.disabled_collisions.begin(), srdf.disabled_collisions.end());
  }
  const auto load = [&] {
    try {
      return robot::RobotModel::load(r.urdf, params);
    } catch (const InputError& e) {  // a frame or disabled pair naming an unknown link: say which file has it
      const std::string prefix = "disabled_collisions[";
      if (e.field().rfind("frames.", 0) == 0) throw InputError(cell.source.string(), "robot." + e.field(), e.problem());
      if (e.field().rfind(prefix, 0) != 0) throw;
      const std::size_t k = std::stoul(e.field().substr(prefix.size()));
      if (k < r.disabled_collisions.size()) throw InputError(cell.source.string(), "robot." + e.field(), e.problem());
      throw InputError(r.srdf.string(), "disable_collisions[" + std::to_string(k - r.disabled_collisions.size()) + "]", e.problem());
    }
  };
  planning::RobotPlacement placement{load(), r.T_world_base, r.sensor_link, {}, r.tool_link, {}};
  const auto& model = placement.robot;
  for (const auto& [field, link] : {std::pair{"robot.sensor_link", r.sensor_link}, std::pair{"robot.tool_link", r.tool_link}})
    if (!model.has_link(link))
      throw InputError(cell.source.string(), field, "the URDF " + r.urdf.string() + " has no link '" + link + "'");
  robot::UrdfGripperParams gripper;
  gripper.finger_joints = cell.gripper.finger_joints;
  placement.gripper = robot::find_urdf_gripper(model, r.tool_link, gripper, cell.source.string());
  placement.q_current = model.home();
  if (!r.home.empty()) placement.q_current = robot::group_state_configuration(model, srdf, r.home, model.home(), r.srdf.string());
  if (!r.home_deg.empty()) {
    if (r.home_deg.size() != model.joints().size())
      throw InputError(cell.source.string(), "robot.home_deg",
                       "has " + std::to_string(r.home_deg.size()) + " values for " + std::to_string(model.joints().size()) + " joints");
    for (std::size_t i = 0; i < r.home_deg.size(); ++i) {
      const auto& j = model.joints()[i];
      const double v = j.prismatic ? r.home_deg[i] : r.home_deg[i] * M_PI / 180.0;
      if (v < j.lower - 1e-9 || v > j.upper + 1e-9)
        throw InputError(cell.source.string(), "robot.home_deg[" + std::to_string(i) + "]", "outside the limits of joint " + j.name);
      placement.q_current[static_cast<Eigen::Index>(i)] = v;
    }
  }
  return placement;
}

planning::ViewPlanner view_planner(const io::CellConfig& cell, int num_threads) {
  planning::ViewPlannerParams p;
  p.faces = cell.view_planning.faces;
  p.distances = cell.view_planning.distances;
  p.rolls_deg = cell.view_planning.rolls_deg;
  p.neighbours = cell.view_planning.neighbours;
  p.neighbour_deg = cell.view_planning.neighbour_deg;
  p.min_object_share = cell.view_planning.min_object_share;
  p.switch_gain = cell.view_planning.switch_gain;
  p.switch_cells = cell.view_planning.switch_cells;
  p.min_height = cell.view_planning.min_height;
  p.extra_views = {cell.sensor.T_world_camera};
  p.num_threads = num_threads;
  return planning::ViewPlanner(robot_placement(cell), cell.bin, cell.table, cell.sensor.camera, p);
}

void save_view_plan(const planning::ViewPlan& plan, const planning::RobotPlacement& robot, bool first_trial,
                    const std::filesystem::path& path) {
  using internal::Json;
  const auto joints = [&](const Eigen::VectorXd& q) {
    Json j = Json::object();
    for (std::size_t i = 0; i < robot.robot.joints().size() && static_cast<Eigen::Index>(i) < q.size(); ++i)
      j[robot.robot.joints()[i].name] = q[static_cast<Eigen::Index>(i)];
    return j;
  };
  Json j;
  j["format_version"] = 1;
  j["trial"] = first_trial ? "first" : "later";
  j["score_unit"] = first_trial ? "visible bin-bottom area [m^2]" : "occluded cells revealed (predicted by rendering the scene model)";
  j["bottom_area"] = plan.bottom_area;
  if (!first_trial) j["occluded_cells"] = plan.occluded_cells;
  j["found"] = plan.found();
  if (plan.found()) {
    const auto& best = plan.candidates[static_cast<std::size_t>(plan.best)];
    j["chosen"] = {{"candidate", plan.best}, {"T_world_camera", internal::pose_to_json(best.T_world_camera)},
                   {"joints", joints(best.q)}, {"score", best.score}};
  }
  j["candidates"] = Json::array();
  for (const auto& c : plan.candidates) {
    Json k = {{"face", c.face}, {"neighbour", c.neighbour}, {"distance", c.distance}, {"roll_deg", c.roll_deg},
              {"T_world_camera", internal::pose_to_json(c.T_world_camera)}, {"rejection", planning::to_string(c.rejection)}};
    if (c.rejection == planning::Rejection::None) {
      k["score"] = c.score;
      k["visible_bottom"] = c.visible_bottom;
      if (!first_trial) k["object_cells"] = c.object_cells;
      k["joints"] = joints(c.q);
    } else {
      k["reason"] = c.reason;
    }
    j["candidates"].push_back(k);
  }
  internal::write_json_file(j, path);
}

void save_view_picture(const planning::ViewPlan& plan, const geometry::Bin& bin, const planning::OccupancyMap* map,
                       const std::filesystem::path& path) {
  // Bin frame, x right and y up; 500 px per metre over the bin and 0.6 m around it.
  const double scale = 500, margin = 0.6;
  const double width = bin.inner_size.x() + 2 * margin, height = bin.inner_size.y() + 2 * margin;
  cv::Mat image(static_cast<int>(height * scale), static_cast<int>(width * scale), CV_8UC3, cv::Scalar(30, 30, 30));
  const Pose T_bin_world = bin.T_world_bin.inverse();
  const auto pixel = [&](const Vec3& p_world) {
    const Vec3 q = T_bin_world * p_world;
    return cv::Point(static_cast<int>(std::lround((q.x() + width / 2) * scale)), static_cast<int>(std::lround((height / 2 - q.y()) * scale)));
  };
  if (map) {
    const int half = std::max(1, static_cast<int>(map->resolution() * scale / 2));
    for (const auto& c : map->occupied_cells())  // objects: above the bottom's layer of cells
      if ((T_bin_world * c).z() > map->resolution()) cv::circle(image, pixel(c), half, cv::Scalar(150, 150, 150), cv::FILLED);
    for (const auto& c : map->occluded_cells()) cv::circle(image, pixel(c), half, cv::Scalar(40, 40, 200), cv::FILLED);
    for (const auto& c : plan.revealed_cells) cv::circle(image, pixel(c), half, cv::Scalar(60, 200, 60), cv::FILLED);
  }
  const Vec3 h = bin.inner_size / 2;
  std::vector<cv::Point> outline;
  for (const auto& corner : {Vec3(-h.x(), -h.y(), 0), Vec3(h.x(), -h.y(), 0), Vec3(h.x(), h.y(), 0), Vec3(-h.x(), h.y(), 0)})
    outline.push_back(pixel(bin.T_world_bin * corner));
  cv::polylines(image, outline, true, cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
  double top = 0;
  for (const auto& c : plan.candidates)
    if (c.rejection == planning::Rejection::None) top = std::max(top, c.score);
  for (const auto& c : plan.candidates) {
    const cv::Point p = pixel(c.T_world_camera.translation());
    if (c.rejection != planning::Rejection::None) {
      cv::drawMarker(image, p, cv::Scalar(90, 90, 90), cv::MARKER_CROSS, 8, 1);
      continue;
    }
    const double t = top > 0 ? c.score / top : 0;  // blue -> yellow (BGR)
    cv::circle(image, p, 7, cv::Scalar(255 * (1 - t), 220 * t, 255 * t), cv::FILLED, cv::LINE_AA);
  }
  if (plan.found()) cv::circle(image, pixel(plan.candidates[static_cast<std::size_t>(plan.best)].T_world_camera.translation()), 12,
                               cv::Scalar(0, 255, 255), 2, cv::LINE_AA);
  detail::write_png(image, path);
}

}  // namespace binpick::pipeline
