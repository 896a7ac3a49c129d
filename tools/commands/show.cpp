// binpick show: one picking step in 3D, as a self-contained HTML page (three.js inlined): the
// capture, the posed models, the chosen grasp's fingers, a drag and the next view.
#include <cmath>
#include <fstream>
#include <iostream>

#include "../../src/internal/json.hpp"
#include "binpick/error.hpp"
#include "binpick/io/atomic_file.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "commands.hpp"

namespace binpick::cli {

// The page and three.js (tools/show, generated into show_assets.cpp by cmake/embed_files.cmake).
extern const char kStepPage[];
extern const char kThreeJs[];

namespace {

using internal::Json;

struct ShowOptions {
  fs::path step;
  std::optional<fs::path> cell, cloud;
  fs::path out;
  int max_points = 120000;
};

// Numbers rounded to 0.1 mm keep the page small.
double rounded(double v) { return std::round(v * 1e4) / 1e4; }

Json rows(const Pose& T) {
  Json j = Json::array();
  for (int r = 0; r < 4; ++r) {
    Json row = Json::array();
    for (int c = 0; c < 4; ++c) row.push_back(rounded(T.matrix()(r, c)));
    j.push_back(row);
  }
  return j;
}

Json xyz(const Vec3& p) { return {rounded(p.x()), rounded(p.y()), rounded(p.z())}; }

// The report's input file `key`, unless given.
fs::path input(const Json& report, const std::optional<fs::path>& given, const std::string& key, const fs::path& source) {
  if (given) return *given;
  const auto& inputs = report.contains("inputs") ? report["inputs"] : Json();
  if (!inputs.is_object() || !inputs.contains(key) || !inputs[key].is_string() || inputs[key].get<std::string>().empty())
    throw InputError(source.string(), "inputs." + key,
                     "not recorded (binpick step writes it; serve and the library do not): give --" + key);
  return inputs[key].get<std::string>();
}

// The capture (every k-th finite point, at most max_points, in the world) and the bin.
void add_capture(Json& scene, const pipeline::Cell& cell, const io::CapturedCloud& capture, const Pose& T_world_camera, int max_points) {
  // The capture, every k-th finite point (at most max_points).
  std::size_t finite = 0;
  for (const auto& p : capture.points) finite += p.allFinite();
  const std::size_t stride = std::max<std::size_t>(1, (finite + static_cast<std::size_t>(max_points) - 1) / static_cast<std::size_t>(max_points));
  Json points = Json::array();
  double top = -1e9;
  std::size_t k = 0;
  for (const auto& p : capture.points) {
    if (!p.allFinite() || k++ % stride) continue;
    const Vec3 w = T_world_camera * p.cast<double>();
    for (int i = 0; i < 3; ++i) points.push_back(rounded(w[i]));
    if (cell.bin.contains(w, 0.0)) top = std::max(top, w.z());
  }
  scene["points"] = points;
  const Vec3 bottom = cell.bin.T_world_bin.translation();
  scene["points_top_z"] = top > -1e9 ? top : bottom.z() + cell.bin.inner_size.z();
  scene["bin"] = {{"T_world_bin", rows(cell.bin.T_world_bin)},
                  {"inner_size", xyz(cell.bin.inner_size)},
                  {"wall_thickness", cell.bin.wall_thickness},
                  {"bottom_z", bottom.z()},
                  {"centre", xyz(cell.bin.T_world_bin * Vec3(0, 0, cell.bin.inner_size.z() / 2))}};
}

// The object's mesh, once; a pose per detection.
void add_detections(Json& scene, const Json& report, const pipeline::Cell& cell, const std::string& s) {
  const auto model = io::load_object_model(cell.object, cell.limits);
  Json vertices = Json::array(), triangles = Json::array();
  for (const auto& v : model.mesh.vertices)
    for (int i = 0; i < 3; ++i) vertices.push_back(std::round(v[i] * 1e5) / 1e5);
  for (const auto& t : model.mesh.triangles)
    for (int i = 0; i < 3; ++i) triangles.push_back(t[static_cast<std::size_t>(i)]);
  scene["model"] = {{"vertices", vertices}, {"triangles", triangles}};
  scene["detections"] = Json::array();
  const auto& detections = report.contains("detections") ? report["detections"] : Json::array();
  for (std::size_t i = 0; i < detections.size(); ++i) {
    const std::string at = "detections[" + std::to_string(i) + "]";
    const auto& d = detections[i];
    Json alternatives = Json::array();
    if (d.contains("alternatives"))
      for (const auto& T : d["alternatives"]) alternatives.push_back(rows(internal::pose_from_json(T, s, at + ".alternatives")));
    scene["detections"].push_back({{"id", d.value("id", -1)},
                                   {"T_world_object", rows(internal::pose_field(d, "T_world_object", s, at))},
                                   {"reused", d.value("reused", false)},
                                   {"ambiguous", d.value("ambiguous", false)},
                                   {"alternatives", alternatives}});
  }
}

// The chosen grasp's fingers and approach, the drag's path, the next view. Returns what the
// step decided, in words.
std::string add_decision(Json& scene, const Json& report, const pipeline::Cell& cell, const std::string& s) {
  std::string decision = "no robot in the cell";
  scene["fingers"] = Json::array();
  scene["approach"] = nullptr;
  if (report.contains("grasp") && report["grasp"].value("found", false)) {
    const auto& chosen = report["grasp"]["chosen"];
    const Pose T_world_tool = internal::pose_field(chosen, "T_world_tool", s, "grasp.chosen");
    const double opening = chosen.value("opening", cell.gripper.geometry.max_opening);
    for (const auto& finger : cell.gripper.geometry.fingers(opening))
      scene["fingers"].push_back({{"size", xyz(2 * finger.size)}, {"T_world_finger", rows(T_world_tool * finger.T_parent_primitive)}});
    const Vec3 tool = T_world_tool.translation();
    scene["approach"] = {xyz(tool - 0.08 * T_world_tool.linear().col(2)), xyz(tool)};
    decision = "grasp object " + std::to_string(chosen.value("object_id", -1));
    if (chosen.contains("probability")) decision += " (p " + std::to_string(chosen["probability"].get<double>()).substr(0, 4) + ")";
  } else if (report.contains("grasp")) {
    decision = "no grasp found";
  }
  scene["drag"] = Json::array();
  if (report.contains("drag") && report["drag"].value("found", false)) {
    const auto& path = report["drag"]["T_world_tool_path"];
    for (std::size_t i = 0; i < path.size(); ++i)
      scene["drag"].push_back(xyz(internal::pose_from_json(path[i], s, "drag.T_world_tool_path").translation()));
    decision += "; drag object " + std::to_string(report["drag"].value("object_id", -1));
  }
  scene["next_view"] = nullptr;
  if (report.contains("next_view") && report["next_view"].value("found", false)) {
    const auto& intrinsics = cell.sensor.camera.intrinsics;
    scene["next_view"] = {{"T_world_camera", rows(internal::pose_field(report["next_view"], "T_world_camera", s, "next_view"))},
                          {"fy", intrinsics.fy},
                          {"width", intrinsics.width},
                          {"height", intrinsics.height}};
  }
  return decision;
}

Json scene_of(const Json& report, const pipeline::Cell& cell, const io::CapturedCloud& capture, const fs::path& source, int max_points) {
  const std::string s = source.string();
  const Pose T_world_camera = internal::pose_field(report, "T_world_camera", s);
  Json scene;
  add_capture(scene, cell, capture, T_world_camera, max_points);
  add_detections(scene, report, cell, s);
  const std::string decision = add_decision(scene, report, cell, s);
  int reused = 0, ambiguous = 0;
  for (const auto& d : scene["detections"]) reused += d["reused"].get<bool>(), ambiguous += d["ambiguous"].get<bool>();
  scene["title"] = "binpick step " + std::to_string(report.value("step", 0)) + " (" + report.value("mode", std::string("?")) + ")";
  scene["subtitle"] = std::to_string(scene["detections"].size()) + " detections (" + std::to_string(reused) + " reused, " +
                      std::to_string(ambiguous) + " ambiguous); " + decision;
  return scene;
}

// The page with `@NAME@` replaced by each value, in order.
std::string filled(std::string page, const std::vector<std::pair<std::string, std::string>>& values) {
  std::size_t from = 0;
  for (const auto& [name, value] : values) {
    const auto at = page.find("@" + name + "@", from);
    page.replace(at, name.size() + 2, value);
    from = at + value.size();
  }
  return page;
}

int run_show(const ShowOptions& o) {
  const Json report = internal::read_json_file(o.step);
  const auto cell = pipeline::load_cell(input(report, o.cell, "cell", o.step));
  const auto cloud = input(report, o.cloud, "cloud", o.step);
  const auto capture = io::load_capture(cloud, cell.limits);
  const Json scene = scene_of(report, cell, capture, o.step, o.max_points);
  std::string data = scene.dump();
  for (std::size_t at = data.find("</"); at != std::string::npos; at = data.find("</", at + 3)) data.replace(at, 2, "<\\/");
  const std::string page = filled(kStepPage, {{"TITLE", scene["title"].get<std::string>()}, {"THREE", kThreeJs}, {"SCENE", data}});
  io::write_atomically(o.out, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << page;
    out.close();
    if (!out) throw IoError(o.out.string(), "write failed");
  });
  std::cout << "wrote " << o.out.string() << ": " << scene["points"].size() / 3 << " points, " << scene["detections"].size()
            << " objects" << (scene["fingers"].empty() ? "" : ", the grasp") << (scene["next_view"].is_null() ? "" : ", the next view")
            << "\n";
  return 0;
}

}  // namespace

Command add_show(CLI::App& app) {
  auto o = std::make_shared<ShowOptions>();
  CLI::App* cmd = app.add_subcommand("show", summary_of("show"));
  cmd->add_option("step", o->step, "step report (STEP.json)")->required();
  cmd->add_option("--out", o->out, "page to write (HTML, self-contained)")->required();
  cmd->add_option("--cell", o->cell, "cell file (default: the report's inputs.cell)");
  cmd->add_option("--cloud", o->cloud, "capture (PCD; default: the report's inputs.cloud)");
  cmd->add_option("--max-points", o->max_points, "points of the capture drawn at most")->check(CLI::Range(1000, 5000000));
  return {cmd, [o] { return run_show(*o); }};
}

}  // namespace binpick::cli
