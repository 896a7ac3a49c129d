#include "binpick/io/scan_list.hpp"

#include "internal/json.hpp"

namespace binpick::io {

std::vector<RecordedScan> load_scan_list(const std::filesystem::path& path, const InputLimits& limits) {
  const std::string s = path.string();
  const internal::Json j = internal::read_json_file(path);
  internal::check_version(j, kScanListFormatVersion, s);
  if (!j.contains("views") || !j["views"].is_array() || j["views"].empty())
    throw InputError(s, "views", "expected a non-empty list");
  std::vector<RecordedScan> scans;
  for (std::size_t i = 0; i < j["views"].size(); ++i) {
    const auto& v = j["views"][i];
    const std::string name = "views[" + std::to_string(i) + "]";
    RecordedScan scan;
    scan.cloud_path = path.parent_path() / internal::field<std::string>(v, "cloud", s, name);
    scan.T_camera_object = internal::pose_field(v, "T_camera_object", s, name);
    scan.capture = load_capture(scan.cloud_path, limits);
    scans.push_back(std::move(scan));
  }
  return scans;
}

}  // namespace binpick::io
