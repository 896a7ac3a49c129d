#pragma once
/// @file
/// The protocol of `binpick serve`: one JSON request per line, one JSON answer per line.
///
/// A request: {"cloud": "FRAME.pcd"} (camera frame, T_world_camera in its VIEWPOINT), or
/// {"points": [[x, y, z], ...], "T_world_camera": [[4 x 4]]} (camera frame [m]; null for a
/// point without a return); optional "T_world_camera" (overrides the PCD's), "picked" (ids of
/// the objects taken since the last step), "last_pick" ("held" or "failed": what the robot's
/// try of the last step's chosen grasp did, Picker::report_last_pick) and "id" (any JSON
/// value, echoed in the answer).
/// An answer: the step's report (STEP.json's document) with "id", or
/// {"error": MESSAGE, "kind": "input" | "io" | "failure", "id": ...}.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "binpick/io/input_limits.hpp"
#include "binpick/pipeline/pick_step.hpp"

namespace binpick::pipeline {

struct StepRequest {
  std::optional<std::filesystem::path> cloud;  ///< a PCD capture to load, or ...
  std::vector<Eigen::Vector3f> points_camera;  ///< ... the points given inline
  std::optional<Pose> T_world_camera;          ///< required with inline points
  std::vector<int> picked;
  std::optional<bool> last_pick_held;          ///< "last_pick": true for "held", false for "failed"
  std::string id = "null";                     ///< the request's "id" as JSON text
};

/// @param source names the request in errors (e.g. "request 12")
/// @throws InputError for a malformed line, unknown or missing fields, a pose that is not
///         rigid, non-finite or too many points (limits.max_points)
StepRequest parse_step_request(const std::string& line, const std::string& source, const io::InputLimits& limits = {});

/// The answer to a request: the step's report with the request's id.
std::string step_answer(const PickStepResult& result, const StepRequest& request);
/// An error answer; the id is read from `line` when it parses.
std::string error_answer(const std::string& message, const std::string& kind, const std::string& line);

}  // namespace binpick::pipeline
