#include "binpick/pipeline/serve.hpp"

#include <cmath>
#include <limits>

#include "binpick/error.hpp"
#include "internal/json.hpp"

namespace binpick::pipeline {

using internal::Json;

StepRequest parse_step_request(const std::string& line, const std::string& source, const io::InputLimits& limits) {
  Json j;
  try {
    j = Json::parse(line);
  } catch (const Json::exception& e) {
    throw InputError(source, "", std::string("malformed JSON: ") + e.what());
  }
  if (!j.is_object()) throw InputError(source, "", "a request is a JSON object");
  for (const auto& [key, value] : j.items())
    if (key != "cloud" && key != "points" && key != "T_world_camera" && key != "picked" && key != "last_pick" && key != "id")
      throw InputError(source, key, "unknown field (cloud, points, T_world_camera, picked, last_pick, id)");
  StepRequest r;
  if (j.contains("id")) r.id = j["id"].dump();
  if (j.contains("cloud") == j.contains("points")) throw InputError(source, "cloud", "give either a cloud (PCD file) or points");
  if (j.contains("cloud")) {
    if (!j["cloud"].is_string()) throw InputError(source, "cloud", "expected a file name");
    r.cloud = j["cloud"].get<std::string>();
  } else {
    const auto& points = j["points"];
    if (!points.is_array()) throw InputError(source, "points", "expected an array of [x, y, z]");
    if (points.size() > limits.max_points) throw InputError(source, "points", "more than limits.max_points points");
    const float nan = std::numeric_limits<float>::quiet_NaN();
    r.points_camera.reserve(points.size());
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto& p = points[i];
      if (p.is_null()) {
        r.points_camera.emplace_back(nan, nan, nan);
        continue;
      }
      if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
        throw InputError(source, "points[" + std::to_string(i) + "]", "expected [x, y, z] or null");
      const Eigen::Vector3f q(p[0].get<float>(), p[1].get<float>(), p[2].get<float>());
      if (!q.allFinite()) throw InputError(source, "points[" + std::to_string(i) + "]", "not finite (null for no return)");
      r.points_camera.push_back(q);
    }
    if (!j.contains("T_world_camera")) throw InputError(source, "T_world_camera", "missing: inline points need their camera pose");
  }
  if (j.contains("T_world_camera")) {
    // Checked here (the error names the request); re-orthonormalized, and the correction
    // reported, by the step.
    const Mat4 m = internal::matrix_from_json(j["T_world_camera"], source, "T_world_camera");
    rigid_transform(m, source, "T_world_camera");
    r.T_world_camera = Pose(m);
  }
  if (j.contains("last_pick")) {
    if (!j["last_pick"].is_string() || (j["last_pick"] != "held" && j["last_pick"] != "failed"))
      throw InputError(source, "last_pick", "expected \"held\" or \"failed\"");
    r.last_pick_held = j["last_pick"] == "held";
  }
  if (j.contains("picked")) {
    if (!j["picked"].is_array()) throw InputError(source, "picked", "expected an array of object ids");
    for (const auto& id : j["picked"]) {
      if (!id.is_number_integer() || !internal::fits_integer<int>(id)) throw InputError(source, "picked", "expected integer ids");
      r.picked.push_back(id.get<int>());
    }
  }
  return r;
}

std::string step_answer(const PickStepResult& result, const StepRequest& request) {
  Json j = Json::parse(step_report(result));
  j["id"] = Json::parse(request.id);
  return j.dump();
}

std::string error_answer(const std::string& message, const std::string& kind, const std::string& line) {
  Json j = {{"error", message}, {"kind", kind}, {"id", nullptr}};
  const Json request = Json::parse(line, nullptr, false);
  if (request.is_object() && request.contains("id")) j["id"] = request["id"];
  return j.dump();
}

}  // namespace binpick::pipeline
