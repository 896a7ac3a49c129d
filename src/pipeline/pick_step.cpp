#include "binpick/pipeline/pick_step.hpp"

#include <algorithm>
#include <cmath>

#include "binpick/error.hpp"
#include "internal/json.hpp"

namespace binpick::pipeline {

planning::OccupancyMap occupancy_map(const StepState& state, const geometry::Bin& bin) {
  if (state.occupancy.empty()) return planning::OccupancyMap(bin);
  planning::OccupancyMapParams params;
  params.resolution = state.occupancy_resolution;
  return planning::OccupancyMap::from_bytes(bin, params, state.occupancy);
}

void check_capture_units(const std::vector<Eigen::Vector3f>& points_camera, const std::string& source, const std::string& field) {
  float extent = 0.0f;
  for (const auto& p : points_camera)
    if (p.allFinite()) extent = std::max(extent, p.cwiseAbs().maxCoeff());
  if (extent > 20.0f)
    throw InputError(source, field, "coordinates reach " + std::to_string(extent) +
                                        ": the cloud looks like millimetres, binpick expects metres");
}

namespace {

using internal::Json;

// A configuration by joint name.
Json joints_json(const std::vector<std::string>& names, const Eigen::VectorXd& q) {
  Json joints = Json::object();
  for (std::size_t i = 0; i < names.size() && static_cast<Eigen::Index>(i) < q.size(); ++i) joints[names[i]] = q[static_cast<Eigen::Index>(i)];
  return joints;
}

// The recognition: the detections, Algorithm 1's verdicts, the segments, the timings.
void add_recognition(Json& j, const PickStepResult& r) {
  const auto& rec = r.recognition;
  j["detections"] = Json::array();
  for (const auto& o : rec.objects) {
    Json alternatives = Json::array();
    for (const auto& T : o.detection.alternatives) alternatives.push_back(internal::pose_to_json(T));
    j["detections"].push_back({{"id", o.id},
                               {"segment", o.detection.segment_id},
                               {"T_world_object", internal::pose_to_json(o.detection.T_world_object)},
                               {"score", o.detection.score},
                               {"inlier_ratio", o.detection.inlier_ratio},
                               {"coverage", o.detection.coverage},
                               {"pose_sigma_m", o.detection.pose_sigma},
                               {"ambiguous", o.detection.ambiguous()},
                               {"alternatives", alternatives},
                               {"reused", o.reused}});
  }
  j["gone"] = rec.gone;
  j["memory_points"] = rec.memory.points_world.size();  // the merged cloud the next step starts from
  j["previous_segments"] = Json::array();
  for (const auto& c : rec.merged.segments)
    j["previous_segments"].push_back({{"segment", c.segment}, {"near", c.near}, {"far", c.far}, {"merged", c.merged}});
  j["segments"] = rec.segments.size();
  j["estimated_segments"] = rec.estimated_segments;
  j["merged_cloud"] = {{"points", rec.merged.points.size()}, {"current_points", rec.merged.current_points}};
  j["timings_s"] = {{"segmentation", rec.segmentation_seconds}, {"reuse", rec.reuse_seconds},
                    {"descriptors", rec.descriptor_seconds},    {"icp", rec.icp_seconds},
                    {"recognition", r.recognition_seconds},     {"map_update", r.map_seconds},
                    {"grasp_choice", r.selection_seconds},      {"drag_planning", r.drag_seconds},
                    {"next_view", r.view_seconds},              {"total", r.total_seconds}};
}

// The chosen grasp, then the ranked alternatives with their reasons (at most 50).
Json grasp_json(const planning::GraspChoice& grasp, const std::vector<std::string>& joint_names) {
  const auto candidate_json = [&](const planning::GraspCandidate& c) {
    Json g = {{"object_id", c.object_id}, {"grasp", c.grasp}, {"turn_deg", c.turn_deg}, {"half_turned", c.half_turned}, {"T_world_tool", internal::pose_to_json(c.T_world_tool)},
              {"opening", c.opening}, {"height", c.height}, {"clearance", c.clearance}, {"points_in_swept_volume", c.feature.points_in_volume},
              {"approach_deg", c.feature.approach_angle * 180 / M_PI}, {"holds_for_alternatives", c.holds_for_alternatives}};
    if (c.probability >= 0) g["probability"] = c.probability, g["index"] = c.index;
    if (c.rejection == planning::GraspRejection::None) g["joints"] = joints_json(joint_names, c.q);
    else g["rejection"] = planning::to_string(c.rejection), g["reason"] = c.reason;
    return g;
  };
  Json gj = {{"found", grasp.found()}, {"candidates", grasp.candidates.size()}};
  if (grasp.found()) gj["chosen"] = candidate_json(grasp.candidates.front());
  Json alternatives = Json::array();
  for (std::size_t i = grasp.found() ? 1 : 0; i < grasp.candidates.size() && alternatives.size() < 50; ++i)
    alternatives.push_back(candidate_json(grasp.candidates[i]));
  gj["alternatives"] = alternatives;
  return gj;
}

Json drag_json(const planning::DragPlan& drag, const std::vector<std::string>& joint_names) {
  Json d = {{"found", drag.found()}};
  if (!drag.found()) {
    d["reason"] = drag.reason;
    return d;
  }
  d["object_id"] = drag.object_id;
  d["direction"] = {drag.direction.x(), drag.direction.y(), drag.direction.z()};
  d["distance"] = drag.distance;
  Json poses = Json::array(), joints = Json::array();
  for (const auto& T : drag.T_world_tool_path) poses.push_back(internal::pose_to_json(T));
  for (const auto& q : drag.q_path) joints.push_back(joints_json(joint_names, q));
  d["T_world_tool_path"] = poses;
  d["joints"] = joints;
  return d;
}

Json next_view_json(const NextView& next_view, const std::vector<std::string>& joint_names) {
  const auto& plan = next_view.plan;
  Json v = {{"found", plan.found()}, {"occluded_cells", plan.occluded_cells}};
  if (plan.found()) {
    const auto& best = plan.candidates[static_cast<std::size_t>(plan.best)];
    v["T_world_camera"] = internal::pose_to_json(best.T_world_camera);
    v["score"] = best.score;
    v["joints"] = joints_json(joint_names, best.q);
  }
  return v;
}

Json report_json(const PickStepResult& r) {
  Json j;
  j["format_version"] = 1;
  j["step"] = r.step;
  j["mode"] = r.incremental ? "incremental" : "full";
  j["T_world_camera"] = internal::pose_to_json(r.T_world_camera);
  j["sensor_correction"] = internal::pose_to_json(r.recognition.correction);
  j["warnings"] = r.warnings;
  j["points_in_bin"] = r.points_in_bin;
  add_recognition(j, r);
  if (r.grasp) j["grasp"] = grasp_json(*r.grasp, r.joint_names);
  if (r.drag) j["drag"] = drag_json(*r.drag, r.joint_names);
  if (r.next_view) j["next_view"] = next_view_json(*r.next_view, r.joint_names);
  return j;
}

}  // namespace

std::string step_report(const PickStepResult& result) { return report_json(result).dump(); }

void save_step_report(const PickStepResult& result, const std::filesystem::path& path, const StepInputs& inputs) {
  auto j = report_json(result);
  if (!inputs.cell.empty() || !inputs.cloud.empty()) j["inputs"] = {{"cell", inputs.cell.string()}, {"cloud", inputs.cloud.string()}};
  internal::write_json_file(j, path);
}

}  // namespace binpick::pipeline
