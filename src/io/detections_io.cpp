#include "binpick/io/detections_io.hpp"

#include "internal/json.hpp"

namespace binpick::io {

using internal::field;
using internal::Json;

void save_detections(const DetectionsFile& f, const std::filesystem::path& path) {
  Json j;
  j["format_version"] = kDetectionsFormatVersion;
  j["cloud"] = f.cloud;
  j["T_world_camera"] = internal::pose_to_json(f.T_world_camera);
  j["segments"] = f.segments;
  j["detections"] = Json::array();
  for (const auto& d : f.detections) {
    Json alternatives = Json::array();
    for (const auto& T : d.alternatives) alternatives.push_back(internal::pose_to_json(T));
    j["detections"].push_back({{"segment", d.segment},
                               {"T_world_object", internal::pose_to_json(d.T_world_object)},
                               {"score", d.score},
                               {"inlier_ratio", d.inlier_ratio},
                               {"rmse", d.rmse},
                               {"view", d.view},
                               {"pose_sigma_m", d.pose_sigma},
                               {"ambiguous", !d.alternatives.empty()},
                               {"alternatives", alternatives}});
  }
  j["timings_s"] = {{"segmentation", f.segmentation_seconds}, {"descriptors", f.descriptor_seconds}, {"icp", f.icp_seconds}};
  j["warnings"] = f.warnings;
  internal::write_json_file(j, path);
}

DetectionsFile load_detections(const std::filesystem::path& path) {
  const std::string s = path.string();
  const Json j = internal::read_json_file(path);
  internal::check_version(j, kDetectionsFormatVersion, s);
  DetectionsFile f;
  f.cloud = field<std::string>(j, "cloud", s);
  f.T_world_camera = internal::pose_field(j, "T_world_camera", s);
  f.segments = field<int>(j, "segments", s);
  if (!j.contains("detections") || !j["detections"].is_array()) throw InputError(s, "detections", "expected a list");
  for (std::size_t i = 0; i < j["detections"].size(); ++i) {
    const Json& d = j["detections"][i];
    const std::string name = "detections[" + std::to_string(i) + "]";
    DetectionRecord r;
    r.segment = field<int>(d, "segment", s, name);
    r.T_world_object = internal::pose_field(d, "T_world_object", s, name);
    r.score = field<double>(d, "score", s, name);
    r.inlier_ratio = field<double>(d, "inlier_ratio", s, name);
    r.rmse = field<double>(d, "rmse", s, name);
    r.view = field<int>(d, "view", s, name);
    if (d.contains("pose_sigma_m")) r.pose_sigma = field<double>(d, "pose_sigma_m", s, name);
    if (d.contains("alternatives")) {
      if (!d["alternatives"].is_array()) throw InputError(s, name + ".alternatives", "expected a list of poses");
      for (std::size_t a = 0; a < d["alternatives"].size(); ++a)
        r.alternatives.push_back(
            internal::pose_from_json(d["alternatives"][a], s, name + ".alternatives[" + std::to_string(a) + "]"));
    }
    f.detections.push_back(r);
  }
  if (j.contains("timings_s")) {
    const Json& t = j["timings_s"];
    f.segmentation_seconds = internal::optional_field(t, "segmentation", 0.0, s, "timings_s");
    f.descriptor_seconds = internal::optional_field(t, "descriptors", 0.0, s, "timings_s");
    f.icp_seconds = internal::optional_field(t, "icp", 0.0, s, "timings_s");
  }
  f.warnings = internal::optional_field(j, "warnings", std::vector<std::string>{}, s);
  return f;
}

}  // namespace binpick::io
