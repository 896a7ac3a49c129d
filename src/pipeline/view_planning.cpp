#include "binpick/pipeline/view_planning.hpp"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "binpick/error.hpp"
#include "binpick/robot/srdf.hpp"
#include "internal/json.hpp"
#include "top_view.hpp"
#include "write_png.hpp"

namespace binpick::pipeline {

planning::RobotPlacement robot_placement(const Cell& cell) {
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

planning::ViewPlanner view_planner(const Cell& cell, int num_threads) {
  planning::ViewPlannerParams p = cell.view_planning;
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
  // 500 px per metre over the bin and 0.6 m around it (where the candidates lie).
  const double scale = 500, margin = 0.6;
  detail::TopView view(bin, static_cast<int>((bin.inner_size.x() + 2 * margin) * scale),
                       static_cast<int>((bin.inner_size.y() + 2 * margin) * scale), margin);
  const cv::Scalar occupied(150, 150, 150), occluded(40, 40, 200), revealed(60, 200, 60), rejected(110, 110, 110),
      chosen(0, 255, 255);
  const auto score_colour = [](double t) { return cv::Scalar(255 * (1 - t), 220 * t, 255 * t); };  // blue -> yellow (BGR)
  const Pose T_bin_world = bin.T_world_bin.inverse();
  if (map) {
    const int side = std::max(1, static_cast<int>(std::lround(map->resolution() * view.pixels_per_metre())));
    const auto cell = [&](const Vec3& c, const cv::Scalar& colour) {
      cv::rectangle(view.image(), cv::Rect(view.point(c) - cv::Point(side / 2, side / 2), cv::Size(side, side)), colour, cv::FILLED);
    };
    for (const auto& c : map->occupied_cells())  // objects: above the bottom's layer of cells
      if ((T_bin_world * c).z() > map->resolution()) cell(c, occupied);
    for (const auto& c : map->occluded_cells()) cell(c, occluded);
    for (const auto& c : plan.revealed_cells) cell(c, revealed);
  }
  double top = 0;
  int kept = 0;
  for (const auto& c : plan.candidates)
    if (c.rejection == planning::Rejection::None) top = std::max(top, c.score), ++kept;
  for (const auto& c : plan.candidates) {
    const cv::Point p = view.point(c.T_world_camera.translation());
    if (c.rejection != planning::Rejection::None) {
      cv::drawMarker(view.image(), p, rejected, cv::MARKER_CROSS, 8, 1);
      continue;
    }
    cv::circle(view.image(), p, 7, score_colour(top > 0 ? c.score / top : 0), cv::FILLED, cv::LINE_AA);
  }
  std::string title = std::to_string(plan.candidates.size()) + " candidate views, " + std::to_string(kept) + " reachable and clear";
  if (plan.found()) {
    const auto& best = plan.candidates[static_cast<std::size_t>(plan.best)];
    cv::circle(view.image(), view.point(best.T_world_camera.translation()), 12, chosen, 2, cv::LINE_AA);
    char text[96];
    if (map) std::snprintf(text, sizeof text, "; chosen: %.0f of %d occluded cells revealed", best.score, plan.occluded_cells);
    else std::snprintf(text, sizeof text, "; chosen: %.0f %% of the bottom visible", 100 * best.score / std::max(1e-12, plan.bottom_area));
    title += text;
  } else {
    title += "; none chosen";
  }
  view.draw_frame();
  using Mark = detail::LegendEntry::Mark;
  std::vector<detail::LegendEntry> legend{{score_colour(0), "candidate, low score"},
                                          {score_colour(1), "candidate, high score"},
                                          {chosen, "chosen", Mark::Ring},
                                          {rejected, "rejected (IK, collision)", Mark::Cross}};
  if (map)
    legend.insert(legend.end(), {{occupied, "objects (occupied)"}, {occluded, "occluded cells"}, {revealed, "revealed by the chosen"}});
  detail::write_png(view.with_legend({title}, legend), path);
}

}  // namespace binpick::pipeline
