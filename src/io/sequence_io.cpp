#include "binpick/io/sequence_io.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include "internal/json.hpp"

namespace binpick::io {

using internal::field;
using internal::Json;

std::string frame_stem(int frame) {
  char name[32];
  std::snprintf(name, sizeof(name), "frame_%03d", frame);
  return name;
}

void save_frame_truth(const FrameTruth& t, const std::filesystem::path& path) {
  Json j;
  j["format_version"] = kSequenceFormatVersion;
  j["frame"] = t.frame;
  j["cloud"] = t.cloud;
  j["labels"] = t.labels;
  j["T_world_camera"] = internal::pose_to_json(t.T_world_camera);
  const auto& k = t.intrinsics;
  j["intrinsics"] = {{"width", k.width}, {"height", k.height}, {"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}};
  j["picked_before"] = t.picked_before ? Json(*t.picked_before) : Json(nullptr);
  if (t.pick_held) j["pick"] = {{"held", *t.pick_held}, {"touched", t.pick_touched}};
  if (t.view) {
    const auto& v = *t.view;
    j["view"] = {{"planned", v.planned}, {"occluded_cells", v.occluded_cells}, {"revealed", v.revealed},
                 {"revealed_by_fixed", v.revealed_by_fixed}, {"predicted", v.predicted}};
    if (v.oracle) j["view"]["oracle"] = *v.oracle;
    // NaN (constant predictions) is no JSON number: null
    if (v.rank_correlation) j["view"]["rank_correlation"] = std::isfinite(*v.rank_correlation) ? Json(*v.rank_correlation) : Json(nullptr);
    for (const auto& c : v.candidates)
      j["view"]["candidates"].push_back(
          {{"candidate", c.candidate}, {"predicted", c.predicted}, {"revealed", c.revealed}, {"object_cells", c.object_cells}});
  }
  j["objects"] = Json::array();
  for (const auto& o : t.objects)
    j["objects"].push_back({{"id", o.id},
                            {"T_world_object", internal::pose_to_json(o.T_world_object)},
                            {"visible_fraction", o.visible_fraction},
                            {"visible_pixels", o.visible_pixels}});
  internal::write_json_file(j, path);
}

FrameTruth load_frame_truth(const std::filesystem::path& path) {
  const std::string s = path.string();
  const Json j = internal::read_json_file(path);
  internal::check_version(j, kSequenceFormatVersion, s);
  FrameTruth t;
  t.frame = field<int>(j, "frame", s);
  t.cloud = field<std::string>(j, "cloud", s);
  t.labels = field<std::string>(j, "labels", s);
  t.T_world_camera = internal::pose_field(j, "T_world_camera", s);
  const Json& k = j.contains("intrinsics") ? j["intrinsics"] : Json();
  t.intrinsics.width = field<int>(k, "width", s, "intrinsics");
  t.intrinsics.height = field<int>(k, "height", s, "intrinsics");
  t.intrinsics.fx = field<double>(k, "fx", s, "intrinsics");
  t.intrinsics.fy = field<double>(k, "fy", s, "intrinsics");
  t.intrinsics.cx = field<double>(k, "cx", s, "intrinsics");
  t.intrinsics.cy = field<double>(k, "cy", s, "intrinsics");
  if (!j.contains("picked_before")) throw InputError(s, "picked_before", "missing field");
  if (!j["picked_before"].is_null()) t.picked_before = field<int>(j, "picked_before", s);
  if (j.contains("pick")) {
    t.pick_held = field<bool>(j["pick"], "held", s, "pick");
    t.pick_touched = field<std::vector<int>>(j["pick"], "touched", s, "pick");
  }
  if (j.contains("view")) {
    ViewStats v;
    v.planned = field<bool>(j["view"], "planned", s, "view");
    v.occluded_cells = field<int>(j["view"], "occluded_cells", s, "view");
    v.revealed = field<int>(j["view"], "revealed", s, "view");
    v.revealed_by_fixed = field<int>(j["view"], "revealed_by_fixed", s, "view");
    if (j["view"].contains("predicted")) v.predicted = field<int>(j["view"], "predicted", s, "view");
    if (j["view"].contains("oracle")) v.oracle = field<int>(j["view"], "oracle", s, "view");
    if (j["view"].contains("rank_correlation"))
      v.rank_correlation = j["view"]["rank_correlation"].is_null() ? std::numeric_limits<double>::quiet_NaN()
                                                                   : field<double>(j["view"], "rank_correlation", s, "view");
    if (j["view"].contains("candidates")) {
      const Json& list = j["view"]["candidates"];
      if (!list.is_array()) throw InputError(s, "view.candidates", "expected a list");
      for (std::size_t i = 0; i < list.size(); ++i) {
        const std::string at = "view.candidates[" + std::to_string(i) + "]";
        v.candidates.push_back({field<int>(list[i], "candidate", s, at), field<int>(list[i], "predicted", s, at),
                                field<int>(list[i], "revealed", s, at), field<int>(list[i], "object_cells", s, at)});
      }
    }
    t.view = v;
  }
  if (!j.contains("objects") || !j["objects"].is_array()) throw InputError(s, "objects", "expected a list");
  for (std::size_t i = 0; i < j["objects"].size(); ++i) {
    const Json& o = j["objects"][i];
    const std::string name = "objects[" + std::to_string(i) + "]";
    ObjectTruth truth;
    truth.id = field<int>(o, "id", s, name);
    truth.T_world_object = internal::pose_field(o, "T_world_object", s, name);
    truth.visible_fraction = field<double>(o, "visible_fraction", s, name);
    truth.visible_pixels = field<int>(o, "visible_pixels", s, name);
    t.objects.push_back(truth);
  }
  return t;
}

Pose load_camera_pose(const std::filesystem::path& path) {
  const Json j = internal::read_json_file(path);
  return internal::pose_field(j, "T_world_camera", path.string());
}

void save_sequence_info(const SequenceInfo& info, const std::filesystem::path& path) {
  Json j;
  j["format_version"] = kSequenceFormatVersion;
  j["cell"] = info.cell;
  j["object"] = {{"name", info.object_name},
                 {"mesh", info.object_mesh},
                 {"symmetric", info.symmetric},
                 {"diameter", info.object_diameter}};
  j["seed"] = info.seed;
  j["count"] = info.count;
  j["picks"] = info.picks;
  j["noise"] = info.noise;
  j["frames"] = info.frames;
  j["created_by"] = info.created_by;
  internal::write_json_file(j, path);
}

SequenceInfo load_sequence_info(const std::filesystem::path& path) {
  const std::string s = path.string();
  const Json j = internal::read_json_file(path);
  internal::check_version(j, kSequenceFormatVersion, s);
  SequenceInfo info;
  info.cell = field<std::string>(j, "cell", s);
  const Json& o = j.contains("object") ? j["object"] : Json();
  info.object_name = field<std::string>(o, "name", s, "object");
  info.object_mesh = field<std::string>(o, "mesh", s, "object");
  info.symmetric = field<bool>(o, "symmetric", s, "object");
  info.object_diameter = field<double>(o, "diameter", s, "object");
  info.seed = field<std::uint64_t>(j, "seed", s);
  info.count = field<int>(j, "count", s);
  info.picks = field<int>(j, "picks", s);
  info.noise = field<bool>(j, "noise", s);
  info.frames = field<std::vector<std::string>>(j, "frames", s);
  info.created_by = internal::optional_field<std::string>(j, "created_by", "", s);
  return info;
}

}  // namespace binpick::io
