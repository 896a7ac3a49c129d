// The binpick executable: exit codes and messages for good and bad input.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/pipeline/cell.hpp"
#include "binpick/io/detections_io.hpp"
#include "binpick/io/folder_lock.hpp"
#include "binpick/perception/view_database.hpp"
#include "binpick/pipeline/serve.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/pipeline/step_state.hpp"
#include "binpick/render/depth_camera.hpp"
#include "binpick/render/ray_caster.hpp"
#include "../tools/command_table.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace {

struct CliRun {
  int code;
  std::string output;  // stdout and stderr
};

// `program args`, as a shell runs it.
CliRun run_program(const std::string& program, const std::string& args) {
  const std::string command = program + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string output;
  std::array<char, 4096> buffer{};
  while (pipe && fgets(buffer.data(), buffer.size(), pipe)) output += buffer.data();
  const int status = pipe ? pclose(pipe) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

CliRun run(const std::string& args) { return run_program(BINPICK_CLI, args); }

const std::string kCell = (binpick::test::kDataDir / "cells" / "default.yaml").string();

std::string cell_with(const binpick::test::TempDir& dir, const std::string& from, const std::string& to) {
  std::ifstream in(kCell);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.replace(text.find(from), from.size(), to);
  const auto path = dir.path() / "cell.yaml";
  std::ofstream(path) << text;
  return path.string();
}

// Bad input: exit code 2, a message naming `what`, and no output folder.
void expect_bad_input(const binpick::test::TempDir& dir, const std::string& args, const std::string& what) {
  const auto out = dir.path() / "out";
  const CliRun r = run("simulate " + args + " --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find(what), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(out));
  for (const auto& entry : std::filesystem::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().filename().string().find(".out.tmp"), std::string::npos) << "left " << entry.path();
}

// Every field name of a report (but the joint names under `joints`) is documented in
// docs/step_json.md (written there as `name`).
void expect_documented(const nlohmann::json& report) {
  std::ifstream in(binpick::test::kSourceDir / "docs" / "step_json.md");
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(doc.empty());
  const std::function<void(const nlohmann::json&, const std::string&)> walk = [&](const nlohmann::json& j, const std::string& at) {
    if (j.is_array())
      for (const auto& e : j) walk(e, at + "[]");
    if (!j.is_object()) return;
    for (const auto& [key, value] : j.items()) {
      EXPECT_NE(doc.find("`" + key + "`"), std::string::npos) << at << "." << key << " is not in docs/step_json.md";
      if (key != "joints") walk(value, at + "." + key);
    }
  };
  walk(report, "");
}

}  // namespace

TEST(Cli, VersionAndHelp) {
  const CliRun version = run("--version");
  EXPECT_EQ(version.code, 0);
  EXPECT_NE(version.output.find("binpick 0."), std::string::npos) << version.output;
  const CliRun help = run("simulate --help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.output.find("--count"), std::string::npos);
  // Every option's default is shown (CLI11 writes it after "=").
  const CliRun views_help = run("views --help");
  EXPECT_NE(views_help.output.find("--distance FLOAT:POSITIVE=0.6"), std::string::npos) << views_help.output;
  // A malformed argument is an error like every other: prefixed, exit 2.
  const CliRun malformed = run("simulate --cell " + kCell + " --count many --out x");
  EXPECT_EQ(malformed.code, 2);
  EXPECT_EQ(malformed.output.rfind("binpick: error: ", 0), 0u) << malformed.output;
  EXPECT_NE(malformed.output.find("--count"), std::string::npos) << malformed.output;
  EXPECT_EQ(run("").code, 2);
  const CliRun unknown = run("frobnicate");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.output.find("'frobnicate' is not a binpick command"), std::string::npos) << unknown.output;
}

// The entry point lists every command of the table, and the program the table names runs it.
TEST(Cli, EveryCommandRunsInItsProgram) {
  const CliRun help = run("--help");
  EXPECT_EQ(help.code, 0);
  for (const auto& c : binpick::cli::kCommands) {
    EXPECT_NE(help.output.find(std::string("  ") + c.name), std::string::npos) << c.name;
    const CliRun command_help = run(std::string(c.name) + " --help");
    EXPECT_EQ(command_help.code, 0) << c.name << ": " << command_help.output;
    EXPECT_NE(command_help.output.find(std::string("binpick ") + c.name), std::string::npos) << command_help.output;
    EXPECT_NE(command_help.output.find(c.summary), std::string::npos) << command_help.output;
  }
  // `binpick` copied without its programs: exit 1, naming the program it looked for.
  const binpick::test::TempDir dir;
  std::filesystem::copy_file(BINPICK_CLI, dir.path() / "binpick");
  const CliRun alone = run_program((dir.path() / "binpick").string(), "step --help");
  EXPECT_EQ(alone.code, 1) << alone.output;
  EXPECT_NE(alone.output.find("binpick-vision"), std::string::npos) << alone.output;
}

TEST(Cli, SimulateFromPlannedViews) {
  const binpick::test::TempDir dir;
  const auto out = dir.path() / "seq";
  const CliRun r = run("simulate --cell " + kCell + " --count 4 --picks 1 --seed 5 --view-oracle --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in0(out / "frame_000.json"), in1(out / "frame_001.json");
  const auto first = nlohmann::json::parse(in0), second = nlohmann::json::parse(in1);
  // The first trial's plan: the cell's sensor pose (straight down, 0.70 m above the table), of
  // the candidates that see the whole bin bottom the first.
  EXPECT_NEAR(first["T_world_camera"][2][3].get<double>(), 0.70, 1e-9);
  EXPECT_NEAR(first["T_world_camera"][2][2].get<double>(), -1.0, 1e-9);
  EXPECT_FALSE(first.contains("view"));
  ASSERT_TRUE(second.contains("view")) << second.dump();
  EXPECT_TRUE(second["view"]["planned"].get<bool>());
  EXPECT_GT(second["view"]["occluded_cells"].get<int>(), 0);
  EXPECT_LE(second["view"]["revealed"].get<int>(), second["view"]["occluded_cells"].get<int>());
  // The oracle: the best of the kept candidates' captures, the chosen one's among them.
  EXPECT_GE(second["view"]["oracle"].get<int>(), second["view"]["revealed"].get<int>());
  EXPECT_LE(second["view"]["oracle"].get<int>(), second["view"]["occluded_cells"].get<int>());
  EXPECT_GE(second["view"]["predicted"].get<int>(), 0);
  EXPECT_TRUE(second["view"].contains("rank_correlation"));
  // Every kept candidate's capture: the oracle is their best, the chosen view's among them.
  ASSERT_GT(second["view"]["candidates"].size(), 1u);
  int best = 0, chosen = 0;
  for (const auto& c : second["view"]["candidates"]) {
    best = std::max(best, c["revealed"].get<int>());
    chosen += c["predicted"] == second["view"]["predicted"] && c["revealed"] == second["view"]["revealed"];
  }
  EXPECT_EQ(best, second["view"]["oracle"].get<int>());
  EXPECT_GE(chosen, 1);
  EXPECT_NE(r.output.find("planned view revealed"), std::string::npos) << r.output;
}

TEST(Cli, SimulateWritesASequence) {
  const binpick::test::TempDir dir;
  const auto out = dir.path() / "seq";
  const CliRun r = run("simulate --cell " + kCell + " --count 3 --picks 1 --seed 4 --no-noise --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("wrote 2 frames"), std::string::npos) << r.output;
  for (const char* f : {"sequence.json", "cell.yaml", "object.stl", "frame_000.pcd", "frame_000.json",
                        "frame_000_gt.pcd", "frame_001.pcd", "frame_001.json", "frame_001_gt.pcd"})
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  // Rerunning into the same folder needs --force.
  EXPECT_EQ(run("simulate --cell " + kCell + " --count 3 --picks 1 --out " + out.string()).code, 2);
  EXPECT_EQ(run("simulate --cell " + kCell + " --count 3 --picks 0 --force --out " + out.string()).code, 0);
  EXPECT_FALSE(std::filesystem::exists(out / "frame_001.pcd"));
}

TEST(Cli, BadInputGivesAClearMessageAndNoOutput) {
  const binpick::test::TempDir dir;
  expect_bad_input(dir, "--cell " + (dir.path() / "nope.yaml").string(), "nope.yaml");
  expect_bad_input(dir, "--cell " + cell_with(dir, "bin:", "bin: [oops"), "malformed YAML");
  expect_bad_input(dir, "--cell " + cell_with(dir, "  wall_thickness: 0.01", "  colour: red"), "bin.colour: unknown field");
  expect_bad_input(dir, "--cell " + cell_with(dir, "  wall_thickness: 0.01\n", ""), "bin.wall_thickness: missing field");
  expect_bad_input(dir, "--cell " + cell_with(dir, "fy: 525.0", "fy: .nan"), "sensor.intrinsics.fy");
  expect_bad_input(dir, "--cell " + cell_with(dir, "[0.40, 0.30, 0.15]", "[0.40, -0.30, 0.15]"), "bin.inner_size[1]");
  expect_bad_input(dir, "--cell " + kCell + " --count 400", "do not fit the bin");
  expect_bad_input(dir, "--cell " + kCell + " --count 0", "--count");
  expect_bad_input(dir, "--cell " + kCell + " --count 3 --picks 4", "picks");
  expect_bad_input(dir, "--cell " + kCell + " --object " + (dir.path() / "none.stl").string(), "none.stl");
  std::ofstream(dir.path() / "empty.obj") << "# vertices, no faces\nv 0 0 0\nv 1 0 0\nv 0 1 0\n";
  expect_bad_input(dir, "--cell " + kCell + " --object " + (dir.path() / "empty.obj").string(), "no triangles");
  expect_bad_input(dir, "--cell " + kCell + " --object-scale -1", "--object-scale");
}

TEST(Cli, PartsWritesStlFiles) {
  const binpick::test::TempDir dir;
  const CliRun r = run("parts --out " + (dir.path() / "parts").string() + " --name hex_bolt --name l_bracket");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "parts" / "hex_bolt.stl"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "parts" / "l_bracket.stl"));
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "parts" / "pipe_elbow.stl"));
  EXPECT_EQ(run("parts --out " + (dir.path() / "parts").string() + " --name teapot").code, 2);
}

// binpick cell writes the cell as the commands read it: every field, defaults included, and
// reads back to the same values; a missing or malformed file is exit 2 naming it.
TEST(Cli, CellWritesTheWholeCellThatReadsBackTheSame) {
  binpick::test::TempDir dir;
  const auto out = dir.path() / "whole.yaml";
  const CliRun whole = run("cell " + kCell + " --out " + out.string());
  ASSERT_EQ(whole.code, 0) << whole.output;
  const auto original = binpick::pipeline::load_cell(kCell), back = binpick::pipeline::read_cell(out);
  EXPECT_EQ(back.view_planning.distances, original.view_planning.distances);
  EXPECT_EQ(back.view_planning.switch_cells, original.view_planning.switch_cells);
  EXPECT_EQ(back.grasp_selection.max_approach_deg, original.grasp_selection.max_approach_deg);
  EXPECT_EQ(back.recognition.segmentation.type, original.recognition.segmentation.type);
  EXPECT_EQ(back.estimator.hypotheses, original.estimator.hypotheses);
  EXPECT_EQ(back.occupancy.resolution, original.occupancy.resolution);
  EXPECT_EQ(back.sensor.camera.noise.axial_b, original.sensor.camera.noise.axial_b);
  EXPECT_EQ(back.gripper.geometry.max_opening, original.gripper.geometry.max_opening);
  EXPECT_EQ(back.given, original.given);
  std::ifstream in(out);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& f : binpick::planning::ViewPlannerParams::schema().fields())
    EXPECT_NE(text.find("  " + f.info.name + ": "), std::string::npos) << f.info.name << " not written";
  const CliRun missing = run("cell " + (dir.path() / "nowhere.yaml").string());
  EXPECT_EQ(missing.code, 2) << missing.output;
  EXPECT_NE(missing.output.find("nowhere.yaml"), std::string::npos) << missing.output;
  EXPECT_EQ(run("cell").code, 2);
}

TEST(Cli, ViewsBuildsADatabaseFromTheCellObject) {
  const binpick::test::TempDir dir;
  const auto out = dir.path() / "bracket.views";
  const CliRun r = run("views --cell " + kCell + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("42 views"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(out));
  // Bad input: exit 2, the file named, nothing written.
  const auto bad_out = dir.path() / "bad.views";
  const std::vector<std::pair<std::string, std::string>> cases{
      {"--cell " + (dir.path() / "none.yaml").string(), "none.yaml"},
      {"--cell " + kCell + " --object " + (dir.path() / "none.stl").string(), "none.stl"},
      {"--cell " + kCell + " --scans " + (dir.path() / "none.json").string(), "none.json"},
      {"--cell " + kCell + " --distance -1", "--distance"}};
  for (const auto& [args, what] : cases) {
    const CliRun bad = run("views " + args + " --out " + bad_out.string());
    EXPECT_EQ(bad.code, 2) << args << ": " << bad.output;
    EXPECT_NE(bad.output.find(what), std::string::npos) << bad.output;
    EXPECT_FALSE(std::filesystem::exists(bad_out));
  }
}

TEST(Cli, ViewsFromRecordedScans) {
  BINPICK_REQUIRE_REAL_DATA("pcl/milk.pcd");
  const binpick::test::TempDir dir;
  std::ofstream(dir.path() / "scans.json")
      << R"({"format_version": 1, "views": [{"cloud": ")" << external_path.string()
      << R"(", "T_camera_object": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})";
  const CliRun r = run("views --cell " + kCell + " --scans " + (dir.path() / "scans.json").string() + " --out " +
                       (dir.path() / "milk.views").string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1 views"), std::string::npos) << r.output;
  std::ofstream(dir.path() / "bad.json") << R"({"format_version": 1, "views": [{"cloud": "x.pcd"}]})";  // no pose
  const CliRun bad = run("views --cell " + kCell + " --scans " + (dir.path() / "bad.json").string() + " --out " +
                         (dir.path() / "bad.views").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.output.find("views[0].T_camera_object: missing field"), std::string::npos) << bad.output;
}

TEST(Cli, RecognizeTheDemoFrameAndHandleBadInput) {
  const binpick::test::TempDir dir;
  const auto demo = binpick::test::kDataDir / "sequences" / "demo";
  const std::string cell = (demo / "cell.yaml").string(), views = (dir.path() / "demo.views").string();
  ASSERT_EQ(run("views --cell " + cell + " --out " + views).code, 0);
  const auto out = dir.path() / "det.json";
  const CliRun r = run("recognize --cell " + cell + " --views " + views + " --cloud " + (demo / "frame_000.pcd").string() +
                       " --out " + out.string() + " --labels " + (dir.path() / "seg.pcd").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto detections = binpick::io::load_detections(out);
  EXPECT_GE(detections.detections.size(), 4u);
  EXPECT_EQ(binpick::io::load_labels(dir.path() / "seg.pcd").size(), 640u * 480u);

  // A cloud of NaN only: no detection, exit 0.
  binpick::io::CapturedCloud nan;
  nan.points.assign(4, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  nan.width = 4;
  nan.points[0] = Eigen::Vector3f(5.f, 5.f, 5.f);  // one finite point, far outside the bin
  binpick::io::save_capture(nan, dir.path() / "empty.pcd");
  const CliRun empty = run("recognize --cell " + cell + " --views " + views + " --cloud " + (dir.path() / "empty.pcd").string());
  EXPECT_EQ(empty.code, 0) << empty.output;
  EXPECT_NE(empty.output.find("0 detections"), std::string::npos) << empty.output;
  EXPECT_NE(empty.output.find("no point of the cloud lies inside the bin"), std::string::npos) << empty.output;
  // Every point NaN (nothing seen): no detection, exit 0, also for a step.
  nan.points[0].x() = nan.points[0].y() = nan.points[0].z() = std::numeric_limits<float>::quiet_NaN();
  binpick::io::save_capture(nan, dir.path() / "nan.pcd");
  const CliRun all_nan = run("recognize --cell " + cell + " --views " + views + " --cloud " + (dir.path() / "nan.pcd").string());
  EXPECT_EQ(all_nan.code, 0) << all_nan.output;
  EXPECT_NE(all_nan.output.find("0 detections"), std::string::npos) << all_nan.output;
  const CliRun nan_step = run("step --cell " + cell + " --views " + views + " --state " + (dir.path() / "state").string() +
                              " --cloud " + (dir.path() / "nan.pcd").string());
  EXPECT_EQ(nan_step.code, 0) << nan_step.output;
  EXPECT_NE(nan_step.output.find("0 detections"), std::string::npos) << nan_step.output;
  // Millimetres instead of metres.
  binpick::io::CapturedCloud mm;
  mm.points = {Eigen::Vector3f(10.f, 20.f, 700.f), Eigen::Vector3f(11.f, 21.f, 690.f)};
  mm.width = 2;
  binpick::io::save_capture(mm, dir.path() / "mm.pcd");
  const CliRun millimetres = run("recognize --cell " + cell + " --views " + views + " --cloud " + (dir.path() / "mm.pcd").string());
  EXPECT_EQ(millimetres.code, 2);
  EXPECT_NE(millimetres.output.find("millimetres"), std::string::npos) << millimetres.output;
  // Missing or foreign views file.
  EXPECT_EQ(run("recognize --cell " + cell + " --views " + (dir.path() / "none.views").string() + " --cloud " +
                (demo / "frame_000.pcd").string()).code, 2);
  const CliRun foreign = run("recognize --cell " + cell + " --views " + cell + " --cloud " + (demo / "frame_000.pcd").string());
  EXPECT_EQ(foreign.code, 2);
  EXPECT_NE(foreign.output.find("not a binpick view database"), std::string::npos) << foreign.output;
}

TEST(Cli, EvalReportsConsistentTotals) {
  const binpick::test::TempDir dir;
  const auto demo = binpick::test::kDataDir / "sequences" / "demo";
  const auto out = dir.path() / "eval.json";
  const CliRun r = run("eval --sequence " + demo.string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("recall"), std::string::npos);
  std::ifstream in(out);
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j["frames"].size(), 4u);
  int objects = 0, found = 0, detections = 0, correct = 0;
  for (const auto& f : j["frames"]) {
    EXPECT_LE(f["found"].get<int>(), f["objects"].get<int>());
    EXPECT_LE(f["correct"].get<int>(), f["detections"].get<int>());
    EXPECT_LE(f["detections"].get<int>(), f["segments"].get<int>());
    // Per-object and per-detection records agree with the counts.
    ASSERT_EQ(f["per_object"].size(), f["objects"].get<std::size_t>());
    ASSERT_EQ(f["per_detection"].size(), f["detections"].get<std::size_t>());
    int matched = 0, well_segmented = 0;
    for (const auto& o : f["per_object"]) {
      const int d = o["detection"].get<int>();
      if (d >= 0) {
        ++matched;
        EXPECT_EQ(f["per_detection"][static_cast<std::size_t>(d)]["object"], o["id"]);
        EXPECT_LT(o["error_m"].get<double>(), 0.1 * j["diameter_m"].get<double>());
      }
      well_segmented += o["visible_fraction"].get<double>() >= 0.5 && o["segment_share"].get<double>() >= 0.5 &&
                        o["segment_purity"].get<double>() >= 0.8;
    }
    EXPECT_EQ(matched, f["found"].get<int>());
    EXPECT_EQ(well_segmented, f["well_segmented_visible"].get<int>());
    objects += f["objects"].get<int>();
    found += f["found"].get<int>();
    detections += f["detections"].get<int>();
    correct += f["correct"].get<int>();
  }
  EXPECT_EQ(objects, 9 + 8 + 7 + 6);  // frame k after k picks
  EXPECT_EQ(j["total"]["found"].get<int>(), found);
  EXPECT_EQ(j["total"]["correct"].get<int>(), correct);
  EXPECT_EQ(j["total"]["detections"].get<int>(), detections);
  EXPECT_GT(correct, 0);
  EXPECT_EQ(run("eval --sequence " + (dir.path() / "none").string()).code, 2);
}

// The PCL reference pipeline on the demo, against binpick's estimator on the same frames: the
// reference verifies few poses but right ones; binpick's AR is well ahead (0.91 against 0.26
// when written).
TEST(Cli, EvalOfThePclReferenceOnTheDemo) {
  const binpick::test::TempDir dir;
  const auto demo = binpick::test::kDataDir / "sequences" / "demo";
  const auto ours = dir.path() / "binpick.json", reference = dir.path() / "pcl.json";
  ASSERT_EQ(run("eval --sequence " + demo.string() + " --out " + ours.string()).code, 0);
  const CliRun r = run("eval --sequence " + demo.string() + " --pipeline pcl --out " + reference.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("(pcl, full)"), std::string::npos) << r.output;
  std::ifstream in_ours(ours), in_reference(reference);
  const auto a = nlohmann::json::parse(in_ours)["total"], b = nlohmann::json::parse(in_reference)["total"];
  EXPECT_GT(b["correct"].get<int>(), 0);
  EXPECT_GE(b["correct"].get<double>(), 0.8 * b["detections"].get<double>());
  EXPECT_GT(b["timings_s"]["verification"].get<double>(), 0.0);
  EXPECT_GT(a["ar"].get<double>(), b["ar"].get<double>() + 0.3);
  EXPECT_EQ(run("eval --sequence " + demo.string() + " --pipeline pcl --mode incremental").code, 2);
}

// binpick step over the demo: full first, then incremental with reused poses; the report and
// the picture are written; a corrupt state is an error (exit 2) and --reset starts over.
TEST(Cli, StepKeepsItsStateAndReusesPoses) {
  binpick::test::TempDir dir;
  const auto demo = binpick::test::kDataDir / "sequences" / "demo";
  const std::string base = "step --cell " + (demo / "cell.yaml").string() + " --state " + (dir.path() / "state").string();
  const auto frame = [&demo](int k) { return " --cloud " + (demo / ("frame_00" + std::to_string(k) + ".pcd")).string(); };
  const CliRun first = run(base + frame(0) + " --out " + (dir.path() / "step0.json").string());
  ASSERT_EQ(first.code, 0) << first.output;
  const CliRun second = run(base + frame(1) + " --out " + (dir.path() / "step1.json").string() + " --picture " +
                            (dir.path() / "step1.png").string());
  ASSERT_EQ(second.code, 0) << second.output;
  std::ifstream in(dir.path() / "step1.json");
  const auto report = nlohmann::json::parse(in);
  EXPECT_EQ(report["mode"], "incremental");
  int reused = 0;
  for (const auto& d : report["detections"]) reused += d["reused"].get<bool>();
  EXPECT_GE(reused, 3) << report.dump();
  EXPECT_GT(std::filesystem::file_size(dir.path() / "step1.png"), 100u);
  // An object the robot took is forgotten: the next step does not reuse its pose (the
  // recorded frame still shows it, so it is found again under a new id).
  const int taken = report["detections"][0]["id"].get<int>();
  const auto ids_of = [](const nlohmann::json& r) {
    std::vector<int> ids;
    for (const auto& d : r["detections"]) ids.push_back(d["id"].get<int>());
    return ids;
  };
  const auto before = dir.path() / "before";
  std::filesystem::copy(dir.path() / "state", before, std::filesystem::copy_options::recursive);
  const CliRun unknown = run(base + frame(2) + " --picked 999");
  EXPECT_EQ(unknown.code, 2) << unknown.output;
  EXPECT_NE(unknown.output.find("picked: holds no object 999"), std::string::npos) << unknown.output;
  const CliRun picked = run(base + frame(2) + " --picked " + std::to_string(taken) + " --out " + (dir.path() / "step2.json").string());
  ASSERT_EQ(picked.code, 0) << picked.output;
  std::ifstream in2(dir.path() / "step2.json");
  const auto ids = ids_of(nlohmann::json::parse(in2));
  EXPECT_EQ(std::count(ids.begin(), ids.end(), taken), 0);
  std::filesystem::remove_all(dir.path() / "state");
  std::filesystem::rename(before, dir.path() / "state");
  ASSERT_EQ(run(base + frame(2) + " --out " + (dir.path() / "step2.json").string()).code, 0);
  std::ifstream in3(dir.path() / "step2.json");
  const auto kept = ids_of(nlohmann::json::parse(in3));
  EXPECT_EQ(std::count(kept.begin(), kept.end(), taken), 1) << "not picked: reused";
  std::ofstream(dir.path() / "state" / "state.bin") << "garbage";
  const CliRun corrupt = run(base + frame(2));
  EXPECT_EQ(corrupt.code, 2) << corrupt.output;
  EXPECT_NE(corrupt.output.find("state.bin"), std::string::npos) << corrupt.output;
  const CliRun reset = run(base + frame(2) + " --reset");
  EXPECT_EQ(reset.code, 0) << reset.output;
  EXPECT_NE(reset.output.find("step 0 (full)"), std::string::npos) << reset.output;
  // A report that cannot be written (its path is a folder) is a failure, not bad input: exit
  // 1 naming it, and the state is not advanced (it is written last).
  const auto folder = dir.path() / "a_folder";
  std::filesystem::create_directories(folder / "inside");
  const auto state_before = binpick::pipeline::load_step_state(dir.path() / "state")->steps;
  const CliRun unwritable = run(base + frame(3) + " --out " + folder.string());
  EXPECT_EQ(unwritable.code, 1) << unwritable.output;
  EXPECT_NE(unwritable.output.find(folder.string() + ": "), std::string::npos) << unwritable.output;
  EXPECT_EQ(binpick::pipeline::load_step_state(dir.path() / "state")->steps, state_before);
}

TEST(Cli, AStateFolderIsBoundToItsCellsObjectAndBin) {
  binpick::test::TempDir dir;
  const auto demo = binpick::test::kDataDir / "sequences" / "demo";
  std::ifstream in(demo / "cell.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto variant = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string t = text;
    t.replace(t.find("mesh: object.stl"), 16, "mesh: " + (demo / "object.stl").string());
    t.replace(t.find("object_collision.obj"), 20, (demo / "object_collision.obj").string());
    if (!from.empty()) t.replace(t.find(from), from.size(), to);
    const auto path = dir.path() / name;
    std::ofstream(path) << t;
    return path.string();
  };
  const std::string state = " --state " + (dir.path() / "state").string(), cloud = " --cloud " + (demo / "frame_000.pcd").string();
  ASSERT_EQ(run("step --cell " + variant("same.yaml", "", "") + state + cloud).code, 0);
  const CliRun moved = run("step --cell " + variant("moved.yaml", "xyz: [0, 0, 0.01]", "xyz: [0.02, 0, 0.01]") + state + cloud);
  EXPECT_EQ(moved.code, 2) << moved.output;
  EXPECT_NE(moved.output.find("state.bin: bin: the state was made in another bin"), std::string::npos) << moved.output;
  const CliRun other = run("step --cell " + variant("nut.yaml", "mesh: " + (demo / "object.stl").string(), "part: hex_nut") + state + cloud);
  EXPECT_EQ(other.code, 2) << other.output;
  EXPECT_NE(other.output.find("views.views: object: the state folder was made for object"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("the cell's object is hex_nut"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("--reset"), std::string::npos) << other.output;
  const CliRun reset = run("step --cell " + (dir.path() / "nut.yaml").string() + state + cloud + " --reset");
  EXPECT_EQ(reset.code, 0) << reset.output;
  EXPECT_EQ(binpick::perception::ViewDatabase::load(dir.path() / "state" / "views.views").object().name, "hex_nut");
}

// Warnings reach the user (issue 42, item 7): printed by the commands, carried in STEP.json;
// commands that need no robot do not load it.
TEST(Cli, ObjectWarningsArePrintedAndReportedAndViewsNeedNoRobot) {
  binpick::test::TempDir dir;
  binpick::io::save_stl(binpick::geometry::make_part("l_bracket").mesh, dir.path() / "bracket.stl");
  // The default cell copied elsewhere: its URDF (../robots/) is not there.
  const std::string bracket = cell_with(dir, "part: l_bracket", "mesh: bracket.stl");
  const CliRun views = run("views --cell " + bracket + " --out " + (dir.path() / "bracket.views").string());
  EXPECT_EQ(views.code, 0) << views.output;
  EXPECT_NE(views.output.find("binpick: warning: " + (dir.path() / "bracket.stl").string() + ": concave, but simulated as its convex hull"),
            std::string::npos)
      << views.output;
  const CliRun plan = run("plan-view --cell " + bracket);
  EXPECT_EQ(plan.code, 2) << plan.output;
  EXPECT_NE(plan.output.find("binpick_arm.urdf"), std::string::npos) << plan.output;
  // A mesh in millimetres: the warning names object.scale, whatever fails after it.
  const CliRun millimetres = run("views --cell " + cell_with(dir, "part: l_bracket", "mesh: bracket.stl\n  scale: 1000") + " --out " + (dir.path() / "mm.views").string());
  EXPECT_NE(millimetres.output.find("binpick: warning: object.scale: the part measures"), std::string::npos) << millimetres.output;
  // The demo's object with a hole in it: the step says so, in its report too.
  const auto demo = binpick::test::kDataDir / "sequences" / "demo";
  auto open = binpick::io::load_mesh(demo / "object.stl");
  open.triangles.pop_back();
  binpick::io::save_stl(open, dir.path() / "open.stl");
  std::ifstream in(demo / "cell.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text.replace(text.find("mesh: object.stl"), 16, "mesh: open.stl");
  text.replace(text.find("object_collision.obj"), 20, (demo / "object_collision.obj").string());
  std::ofstream(dir.path() / "open.yaml") << text;
  const CliRun step = run("step --cell " + (dir.path() / "open.yaml").string() + " --state " + (dir.path() / "state").string() +
                          " --cloud " + (demo / "frame_000.pcd").string() + " --out " + (dir.path() / "step.json").string());
  ASSERT_EQ(step.code, 0) << step.output;
  const std::string open_warning = (dir.path() / "open.stl").string() + ": the mesh is not watertight";
  EXPECT_NE(step.output.find("binpick: warning: " + open_warning), std::string::npos) << step.output;
  std::ifstream report_file(dir.path() / "step.json");
  const auto report = nlohmann::json::parse(report_file);
  ASSERT_FALSE(report["warnings"].empty()) << report.dump();
  EXPECT_EQ(report["warnings"][0].get<std::string>().find(open_warning), 0u) << report["warnings"];
}

// binpick show takes the step's inputs from the report binpick step wrote, or from its
// options; a report without them (serve's, the library's) names what is missing.
TEST(Cli, ShowWritesAPageOfAStepAndNamesWhatItLacks) {
  binpick::test::TempDir dir;
  const auto demo = binpick::test::kDataDir / "sequences" / "demo";
  const std::string cloud = (demo / "frame_000.pcd").string(), report = (dir.path() / "STEP.json").string();
  ASSERT_EQ(run("step --cell " + kCell + " --cloud " + cloud + " --state " + (dir.path() / "state").string() + " --out " + report).code, 0);
  const CliRun shown = run("show " + report + " --out " + (dir.path() / "step.html").string());
  ASSERT_EQ(shown.code, 0) << shown.output;
  EXPECT_NE(shown.output.find("objects, the grasp, the next view"), std::string::npos) << shown.output;
  std::ifstream page_file(dir.path() / "step.html");
  const std::string page((std::istreambuf_iterator<char>(page_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("Copyright 2010-2023 Three.js Authors"), std::string::npos) << "three.js inlined with its licence header";
  EXPECT_EQ(page.find("@SCENE@"), std::string::npos);
  std::ifstream in(report);
  auto j = nlohmann::json::parse(in);
  j.erase("inputs");  // as serve answers
  const auto bare = dir.path() / "bare.json";
  std::ofstream(bare) << j.dump();
  const CliRun lacking = run("show " + bare.string() + " --out " + (dir.path() / "bare.html").string());
  EXPECT_EQ(lacking.code, 2) << lacking.output;
  EXPECT_NE(lacking.output.find("bare.json: inputs.cell: not recorded"), std::string::npos) << lacking.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "bare.html"));
  EXPECT_EQ(run("show " + bare.string() + " --cell " + kCell + " --cloud " + cloud + " --out " + (dir.path() / "bare.html").string()).code, 0);
  EXPECT_EQ(run("show " + (dir.path() / "none.json").string() + " --out " + (dir.path() / "none.html").string()).code, 2);
}

TEST(Cli, OneStepAtATimePerStateFolder) {
  binpick::test::TempDir dir;
  const auto demo = binpick::test::kDataDir / "sequences" / "demo";
  const auto state = dir.path() / "state";
  const std::string step = std::string(BINPICK_CLI) + " step --cell " + (demo / "cell.yaml").string() + " --state " + state.string() +
                           " --cloud " + (demo / "frame_000.pcd").string();
  // Held by another process (this one): exit 2 naming it, at once or after --wait.
  {
    const binpick::io::FolderLock held(state);
    const CliRun refused = run_program(step, "");
    EXPECT_EQ(refused.code, 2) << refused.output;
    EXPECT_NE(refused.output.find(state.string() + ": lock: in use by process " + std::to_string(::getpid())), std::string::npos)
        << refused.output;
    EXPECT_EQ(run_program(step, "--wait 0.3").code, 2);
    EXPECT_THROW(binpick::io::FolderLock(state, 0.05), binpick::InputError);
  }
  // Four steps started at once, waiting for each other: four steps, none lost.
  std::string four = "sh -c '";
  for (int k = 0; k < 4; ++k) four += step + " --wait 300 --out " + (dir.path() / ("step" + std::to_string(k) + ".json")).string() + " & ";
  four += "wait'";
  const CliRun all = run_program(four, "");
  EXPECT_EQ(all.code, 0) << all.output;
  ASSERT_TRUE(binpick::pipeline::load_step_state(state));
  EXPECT_EQ(binpick::pipeline::load_step_state(state)->steps, 4);
  std::vector<int> numbers;
  for (int k = 0; k < 4; ++k) {
    std::ifstream in(dir.path() / ("step" + std::to_string(k) + ".json"));
    numbers.push_back(nlohmann::json::parse(in)["step"].get<int>());
  }
  std::sort(numbers.begin(), numbers.end());
  EXPECT_EQ(numbers, (std::vector<int>{0, 1, 2, 3}));
}

TEST(Cli, ServeAnswersAHundredStepsAndEveryMalformedRequest) {
  // 100 steps over the demo's four frames (from files and inline), with malformed requests
  // among them: an answer per request, in order, each with its id; errors do not stop the
  // service or advance the state, and the state saved after each step holds all 100.
  binpick::test::TempDir dir;
  const auto demo = binpick::test::kDataDir / "sequences" / "demo";
  const auto frame = [&demo](int k) { return (demo / ("frame_00" + std::to_string(k) + ".pcd")).string(); };
  const auto inline_frame = [&](int k) {
    const auto capture = binpick::io::load_capture(frame(k));
    nlohmann::json points = nlohmann::json::array(), pose = nlohmann::json::array();
    for (const auto& p : capture.points)
      points.push_back(std::isfinite(p.x()) ? nlohmann::json{p.x(), p.y(), p.z()} : nlohmann::json(nullptr));
    for (int r = 0; r < 4; ++r) pose.push_back({capture.T_world_camera(r, 0), capture.T_world_camera(r, 1), capture.T_world_camera(r, 2), capture.T_world_camera(r, 3)});
    return nlohmann::json{{"points", points}, {"T_world_camera", pose}};
  };
  const std::vector<std::string> malformed = {"{not json", R"({"cloud": "missing.pcd", "id": "m1"})",
                                              R"({"cloud": 3, "points": [], "id": "m2"})", R"({"picked": [1], "id": "m3"})"};
  std::ofstream requests(dir.path() / "requests.jsonl");
  std::vector<std::string> ids;
  for (int k = 0; k < 100; ++k) {
    nlohmann::json request = k % 50 == 5 ? inline_frame(k % 4) : nlohmann::json{{"cloud", frame(k % 4)}};
    request["id"] = k;
    requests << request.dump() << "\n";
    ids.push_back(std::to_string(k));
    if (k % 30 == 10) {
      requests << malformed[static_cast<std::size_t>(k / 30)] << "\n";
      ids.push_back("error");
    }
  }
  requests.close();
  const auto state = dir.path() / "state";
  const CliRun served = run("serve --cell " + (demo / "cell.yaml").string() + " --state " + state.string() + " < " +
                            (dir.path() / "requests.jsonl").string() + " > " + (dir.path() / "answers.jsonl").string());
  ASSERT_EQ(served.code, 0) << served.output;
  std::ifstream in(dir.path() / "answers.jsonl");
  std::vector<nlohmann::json> answers;
  for (std::string line; std::getline(in, line);)
    if (line.rfind("binpick: ", 0) != 0) answers.push_back(nlohmann::json::parse(line));  // stderr's progress lines too
  ASSERT_EQ(answers.size(), ids.size());
  int steps = 0;
  for (std::size_t i = 0; i < answers.size(); ++i) {
    if (ids[i] == "error") {
      EXPECT_EQ(answers[i]["kind"], "input") << answers[i].dump();
      continue;
    }
    ASSERT_FALSE(answers[i].contains("error")) << answers[i].dump();
    EXPECT_EQ(answers[i]["id"].dump(), ids[i]);
    EXPECT_EQ(answers[i]["step"].get<int>(), steps++);
    EXPECT_GE(answers[i]["detections"].size(), 3u) << "step " << steps;
  }
  EXPECT_EQ(answers[ids.size() - 1]["mode"], "incremental");
  EXPECT_EQ(answers[11]["kind"], "input");
  EXPECT_TRUE(answers[11]["id"].is_null()) << "the unparsable request has no id";
  EXPECT_EQ(binpick::pipeline::load_step_state(state)->steps, 100);
}

TEST(Serve, ARequestTellsWhatTheLastPickDid) {
  using binpick::pipeline::parse_step_request;
  EXPECT_FALSE(parse_step_request(R"({"cloud": "a.pcd"})", "request 1").last_pick_held);
  EXPECT_EQ(parse_step_request(R"({"cloud": "a.pcd", "last_pick": "held"})", "request 1").last_pick_held, true);
  EXPECT_EQ(parse_step_request(R"({"cloud": "a.pcd", "last_pick": "failed"})", "request 1").last_pick_held, false);
  for (const char* bad : {R"({"cloud": "a.pcd", "last_pick": "maybe"})", R"({"cloud": "a.pcd", "last_pick": true})"}) {
    try {
      parse_step_request(bad, "request 2");
      ADD_FAILURE() << bad;
    } catch (const binpick::InputError& e) {
      EXPECT_EQ(e.field(), "last_pick") << e.what();
    }
  }
}

TEST(Serve, AControllersRoundedPoseIsKeptForTheStepToCorrectAScaledOneRefused) {
  using binpick::pipeline::parse_step_request;
  const auto rounded = parse_step_request(
      R"({"cloud": "a.pcd", "T_world_camera": [[1, 0.0000017, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 0.9], [0, 0, 0, 1]]})", "request 1");
  ASSERT_TRUE(rounded.T_world_camera);
  EXPECT_EQ(rounded.T_world_camera->matrix()(0, 1), 0.0000017) << "as given: Picker::step re-orthonormalizes and tells";
  try {
    parse_step_request(R"({"cloud": "a.pcd", "T_world_camera": [[2, 0, 0, 0], [0, 2, 0, 0], [0, 0, 2, 0], [0, 0, 0, 1]]})", "request 2");
    ADD_FAILURE() << "a scaled pose was taken";
  } catch (const binpick::InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("request 2: T_world_camera: is not a rigid transform: its rotation part is 5.2 from orthonormal", 0), 0u)
        << e.what();
  }
}

TEST(Cli, ServeOnAUnixSocketAnswersClientsOneAfterAnother) {
  // Two clients in turn on one service: each gets its answers in order, the second continues
  // the first's state, and a stopped service has saved every step.
  binpick::test::TempDir dir;
  const auto demo = binpick::test::kDataDir / "sequences" / "demo";
  const auto socket_path = dir.path() / "binpick.sock", state = dir.path() / "state";
  const std::string command = std::string(BINPICK_CLI) + " serve --cell " + (demo / "cell.yaml").string() + " --state " +
                              state.string() + " --socket " + socket_path.string() + " 2>/dev/null";
  const pid_t server = fork();
  ASSERT_GE(server, 0);
  if (server == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + command).c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  const auto request = [&](const std::vector<std::string>& lines) {
    const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strcpy(address.sun_path, socket_path.c_str());
    for (int tries = 0; connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0 && tries < 600; ++tries)
      usleep(100000);  // the service renders its view database first
    std::string out;
    for (const auto& l : lines) out += l + "\n";
    EXPECT_EQ(write(fd, out.data(), out.size()), static_cast<ssize_t>(out.size()));
    shutdown(fd, SHUT_WR);
    std::string in;
    char buffer[65536];
    for (ssize_t n; (n = read(fd, buffer, sizeof(buffer))) > 0;) in.append(buffer, static_cast<std::size_t>(n));
    close(fd);
    std::vector<nlohmann::json> answers;
    std::istringstream stream(in);
    for (std::string line; std::getline(stream, line);) answers.push_back(nlohmann::json::parse(line));
    return answers;
  };
  const auto frame = [&demo](int k) { return "{\"cloud\": \"" + (demo / ("frame_00" + std::to_string(k) + ".pcd")).string() + "\"}"; };
  const auto first = request({frame(0), "[1, 2]", frame(1)});
  const auto second = request({frame(2)});
  kill(server, SIGTERM);
  int status = 0;
  waitpid(server, &status, 0);
  ASSERT_EQ(first.size(), 3u);
  EXPECT_EQ(first[0]["step"], 0);
  EXPECT_EQ(first[1]["kind"], "input");
  EXPECT_EQ(first[2]["step"], 1);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0]["step"], 2);
  EXPECT_EQ(second[0]["mode"], "incremental");
  EXPECT_EQ(binpick::pipeline::load_step_state(state)->steps, 3);
}

TEST(Cli, StepToldThatTheLastPickFailedChoosesAnotherGrasp) {
  // The same capture twice: told that the first step's grasp failed, the second step does not
  // choose it again; the state remembers it (the report is for the last step's grasp only).
  binpick::test::TempDir dir;
  const auto frame = binpick::test::kDataDir / "sequences" / "demo" / "frame_000.pcd";
  const std::string base = "step --cell " + kCell + " --cloud " + frame.string() + " --state " + (dir.path() / "state").string();
  const auto chosen = [&](const std::string& name) {
    std::ifstream in(dir.path() / name);
    const auto g = nlohmann::json::parse(in)["grasp"]["chosen"];
    return std::make_pair(g["object_id"].get<int>(), g["grasp"].get<int>());
  };
  const CliRun early = run(base + " --last-pick failed");
  EXPECT_EQ(early.code, 2) << early.output;
  EXPECT_NE(early.output.find("last_pick"), std::string::npos) << early.output;
  ASSERT_EQ(run(base + " --out " + (dir.path() / "a.json").string()).code, 0);
  const CliRun failed = run(base + " --last-pick failed --out " + (dir.path() / "b.json").string());
  ASSERT_EQ(failed.code, 0) << failed.output;
  EXPECT_NE(chosen("a.json"), chosen("b.json"));
  EXPECT_NE(run(base + " --last-pick maybe").code, 0);
  const CliRun held = run(base + " --last-pick held --out " + (dir.path() / "c.json").string());
  ASSERT_EQ(held.code, 0) << held.output;
  std::ifstream in(dir.path() / "c.json");
  const auto report = nlohmann::json::parse(in);
  for (const auto& d : report["detections"])
    EXPECT_NE(d["id"].get<int>(), chosen("b.json").first) << "the object held is forgotten, found again under a new id";
  // Telling the same pick both ways, --last-pick held and --picked its object: no contradiction.
  const CliRun both = run(base + " --last-pick held --picked " + std::to_string(chosen("c.json").first));
  EXPECT_EQ(both.code, 0) << both.output;
}

TEST(Cli, PlanViewFirstAndLaterTrialsAndStepReportsTheNextView) {
  binpick::test::TempDir dir;
  const auto read = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return nlohmann::json::parse(in);
  };
  const CliRun first = run("plan-view --cell " + kCell + " --out " + (dir.path() / "view.json").string() + " --picture " +
                           (dir.path() / "view.png").string());
  ASSERT_EQ(first.code, 0) << first.output;
  const auto view = read(dir.path() / "view.json");
  EXPECT_EQ(view["trial"], "first");
  ASSERT_TRUE(view["found"].get<bool>());
  ASSERT_EQ(view["candidates"].size(), 61u);  // the cell's sensor pose, then 20 faces x 3 distances
  EXPECT_EQ(view["candidates"][0]["face"], -1);
  EXPECT_NEAR(view["candidates"][0]["distance"].get<double>(), 0.69, 1e-9);  // 0.70 m above the table, the bottom at 0.01
  for (const auto& c : view["candidates"]) EXPECT_TRUE(c.contains("score") != c.contains("reason")) << c.dump();
  EXPECT_GT(view["chosen"]["T_world_camera"][2][3].get<double>(), 0.4);
  EXPECT_EQ(view["chosen"]["joints"].size(), 8u);  // the arm and the two fingers
  EXPECT_GT(std::filesystem::file_size(dir.path() / "view.png"), 100u);

  // A step leaves an occupancy map: STEP.json has the next view, plan-view plans from it.
  const auto frame = binpick::test::kDataDir / "sequences" / "demo" / "frame_000.pcd";
  const std::string state = (dir.path() / "state").string();
  const CliRun step = run("step --cell " + kCell + " --cloud " + frame.string() + " --state " + state + " --out " +
                          (dir.path() / "step.json").string());
  ASSERT_EQ(step.code, 0) << step.output;
  const auto report = read(dir.path() / "step.json");
  ASSERT_TRUE(report.contains("grasp")) << report.dump();
  ASSERT_TRUE(report["grasp"]["found"].get<bool>()) << report["grasp"].dump();
  EXPECT_EQ(report["grasp"]["chosen"]["joints"].size(), 8u);
  EXPECT_FALSE(report["grasp"]["chosen"].contains("probability")) << "no model: the baseline";
  EXPECT_GT(report["grasp"]["alternatives"].size(), 0u);
  for (const auto& a : report["grasp"]["alternatives"]) EXPECT_TRUE(a.contains("joints") != a.contains("rejection")) << a.dump();
  ASSERT_TRUE(report.contains("next_view")) << report.dump();
  EXPECT_TRUE(report["next_view"]["found"].get<bool>());
  expect_documented(report);
  EXPECT_GT(report["next_view"]["occluded_cells"].get<int>(), 0);
  // The quick start's step: the shipped part-agnostic model chooses the grasp.
  const CliRun shipped = run("step --cell " + kCell + " --cloud " + frame.string() + " --state " + state + "_shipped --model " +
                             (binpick::test::kDataDir / "models" / "part_agnostic.json").string() + " --out " +
                             (dir.path() / "shipped.json").string());
  ASSERT_EQ(shipped.code, 0) << shipped.output;
  const auto with_model = read(dir.path() / "shipped.json");
  ASSERT_TRUE(with_model["grasp"]["found"].get<bool>()) << with_model["grasp"].dump();
  EXPECT_GE(with_model["grasp"]["chosen"]["probability"].get<double>(), 0.5);
  const CliRun later = run("plan-view --cell " + kCell + " --state " + state + " --out " + (dir.path() / "view2.json").string());
  ASSERT_EQ(later.code, 0) << later.output;
  const auto view2 = read(dir.path() / "view2.json");
  EXPECT_EQ(view2["trial"], "later");
  EXPECT_NE(later.output.find("predicted to reveal"), std::string::npos) << later.output;
  EXPECT_LE(view2["chosen"]["score"].get<double>(), view2["occluded_cells"].get<double>());
  // The switch margin of the default cell (0.2, 5 cells) against the candidates' scores: the
  // cell's sensor pose (candidate 0) unless the most revealing one beats it.
  double most = 0;
  for (const auto& c : view2["candidates"])
    if (c["rejection"] == "none") most = std::max(most, c["score"].get<double>());
  ASSERT_EQ(view2["candidates"][0]["rejection"], "none");
  const double pose = view2["candidates"][0]["score"].get<double>();
  if (most > 1.2 * pose + 5) {
    EXPECT_EQ(view2["chosen"]["score"].get<double>(), most);
  } else {
    EXPECT_EQ(view2["chosen"]["candidate"], 0);
    EXPECT_EQ(later.output.find("within the switch margin") != std::string::npos, most > pose) << later.output;
  }
  // The step's plan has the object to be picked cleared from the map: fewer occluded cells.
  EXPECT_LE(report["next_view"]["occluded_cells"].get<int>(), view2["occluded_cells"].get<int>());
  EXPECT_GT(report["next_view"]["occluded_cells"].get<int>(), view2["occluded_cells"].get<int>() / 2);

  // A cell without a robot, a robot that cannot see into the bin, a state folder without a state.
  const std::string urdf = (binpick::test::kDataDir / "robots" / "binpick_arm.urdf").string();
  std::ifstream in(kCell);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto no_robot = dir.path() / "no_robot.yaml";
  std::ofstream(no_robot) << text.substr(0, text.find("\nrobot:")) << "\n";
  const CliRun missing = run("plan-view --cell " + no_robot.string());
  EXPECT_EQ(missing.code, 2) << missing.output;
  EXPECT_NE(missing.output.find("robot"), std::string::npos) << missing.output;
  std::string far = text;
  far.replace(far.find("../robots/binpick_arm.urdf"), std::string("../robots/binpick_arm.urdf").size(), urdf);
  far.replace(far.find("xyz: [0, -0.40, 0]"), std::string("xyz: [0, -0.40, 0]").size(), "xyz: [0, -5, 0]");
  const auto far_cell = dir.path() / "far.yaml";
  std::ofstream(far_cell) << far;
  const CliRun unreachable = run("plan-view --cell " + far_cell.string());
  EXPECT_EQ(unreachable.code, 2) << unreachable.output;
  EXPECT_NE(unreachable.output.find("unreachable"), std::string::npos) << unreachable.output;
  std::filesystem::create_directories(dir.path() / "empty");
  EXPECT_EQ(run("plan-view --cell " + kCell + " --state " + (dir.path() / "empty").string()).code, 2);
  // A state made with another occupancy resolution than the cell's; nothing written.
  std::string coarse = far;
  coarse.replace(coarse.find("xyz: [0, -5, 0]"), std::string("xyz: [0, -5, 0]").size(), "xyz: [0, -0.40, 0]");
  coarse.replace(coarse.find("occupancy_resolution: 0.01"), std::string("occupancy_resolution: 0.01").size(), "occupancy_resolution: 0.02");
  const auto coarse_cell = dir.path() / "coarse.yaml";
  std::ofstream(coarse_cell) << coarse;
  const CliRun other = run("plan-view --cell " + coarse_cell.string() + " --state " + state + " --out " + (dir.path() / "view3.json").string());
  EXPECT_EQ(other.code, 2) << other.output;
  EXPECT_NE(other.output.find("occupancy_resolution"), std::string::npos) << other.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "view3.json"));
}

TEST(Cli, StepReportsADragWhenAPartInACornerHasNoGrasp) {
  // The default cell's L-bracket alone, 2 mm from both walls of the corner nearest the robot,
  // captured from the cell's sensor: no grasp reaches it, STEP.json says how to drag it.
  const binpick::test::TempDir dir;
  const auto cell = binpick::pipeline::read_cell(kCell);
  const auto object = binpick::io::load_object_model(cell.object);
  const auto box = object.mesh.bounds();
  const double r = 0.5 * std::hypot(box.sizes().x(), box.sizes().y());
  binpick::Pose T(Eigen::Translation3d(cell.bin.T_world_bin * binpick::Vec3(-cell.bin.inner_size.x() / 2 + r + 0.002,
                                                                         -cell.bin.inner_size.y() / 2 + r + 0.002, -box.min().z() + 0.001)));
  T.rotate(Eigen::AngleAxisd(M_PI / 2, binpick::Vec3::UnitZ()));
  binpick::render::RayCaster scene;
  scene.add(cell.bin.mesh(), binpick::Pose::Identity(), 1);
  scene.add(object.mesh, T, 2);
  scene.commit();
  const auto depth = binpick::render::DepthCamera(cell.sensor.camera).render(scene, cell.sensor.T_world_camera, 3);
  binpick::io::CapturedCloud capture;
  capture.T_world_camera = cell.sensor.T_world_camera;
  capture.points = depth.points;
  capture.width = static_cast<std::uint32_t>(depth.width);
  capture.height = static_cast<std::uint32_t>(depth.height);
  const auto frame = dir.path() / "corner.pcd";
  binpick::io::save_capture(capture, frame);
  const CliRun step = run("step --cell " + kCell + " --cloud " + frame.string() + " --state " + (dir.path() / "state").string() +
                          " --out " + (dir.path() / "step.json").string());
  ASSERT_EQ(step.code, 0) << step.output;
  EXPECT_NE(step.output.find("no grasp is pickable, drag object"), std::string::npos) << step.output;
  std::ifstream in(dir.path() / "step.json");
  const auto report = nlohmann::json::parse(in);
  ASSERT_EQ(report["detections"].size(), 1u) << report.dump();
  EXPECT_FALSE(report["grasp"]["found"].get<bool>());
  const auto& drag = report["drag"];
  ASSERT_TRUE(drag["found"].get<bool>()) << drag.dump();
  EXPECT_EQ(drag["object_id"], report["detections"][0]["id"]);
  ASSERT_EQ(drag["T_world_tool_path"].size(), 2u);
  ASSERT_EQ(drag["joints"].size(), 2u);
  EXPECT_EQ(drag["joints"][0].size(), 8u);
  // Out of the corner: along the diagonal towards the bin's centre.
  const auto direction = drag["direction"];
  EXPECT_NEAR(direction[0].get<double>(), std::sqrt(0.5), 1e-6);
  EXPECT_NEAR(direction[1].get<double>(), std::sqrt(0.5), 1e-6);
  EXPECT_GT(drag["distance"].get<double>(), 0.02);
  expect_documented(report);
}

TEST(Cli, TrainAndRunRejectBadTrainingSetsAndModels) {
  binpick::test::TempDir dir;
  // A training set of one class: no classifier; the message says so.
  const auto trials = dir.path() / "trials.jsonl";
  {
    std::ofstream out(trials);
    std::string zeros = "[0";
    for (int i = 1; i < 55; ++i) zeros += ",0";
    zeros += "]";
    for (int i = 0; i < 6; ++i)
      out << "{\"format_version\": 3, \"feature\": " << zeros << ", \"success\": true, \"provenance\": \"t" << i << "\"}\n";
  }
  const auto model = (dir.path() / "model.json").string();
  const CliRun one_class = run("train --cell " + kCell + " --no-simulation --trials-file " + trials.string() + " --out " + model);
  EXPECT_EQ(one_class.code, 2) << one_class.output;
  EXPECT_NE(one_class.output.find("one class"), std::string::npos) << one_class.output;
  EXPECT_FALSE(std::filesystem::exists(model));
  // A smaller class smaller than the folds (a part nearly always held): as many folds as it
  // allows, or none below 2; the model is saved either way.
  for (const int failed : {3, 1}) {
    const auto few = dir.path() / ("few_" + std::to_string(failed) + ".jsonl");
    {
      std::ofstream out(few);
      for (int i = 0; i < 12; ++i) {
        std::string feature = "[" + std::to_string(i % 4);
        for (int k = 1; k < 55; ++k) feature += "," + std::to_string((i * k) % 7);
        out << "{\"format_version\": 3, \"feature\": " << feature << "], \"success\": " << (i < failed ? "false" : "true")
            << ", \"provenance\": \"t" << i << "\"}\n";
      }
    }
    const auto saved = dir.path() / ("few_" + std::to_string(failed) + ".json");
    const CliRun r = run("train --cell " + kCell + " --no-simulation --trials-file " + few.string() + " --out " + saved.string());
    EXPECT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find(failed == 3 ? "3 folds instead of 5" : "no cross-validation"), std::string::npos) << r.output;
    EXPECT_TRUE(std::filesystem::exists(saved));
    if (failed == 3) {  // trials without their part: leave-one-part-out names the file and trial
      const CliRun lopo = run("train --cell " + kCell + " --no-simulation --leave-one-part-out --trials-file " + few.string() +
                              " --out " + (dir.path() / "lopo.json").string());
      EXPECT_EQ(lopo.code, 2) << lopo.output;
      EXPECT_NE(lopo.output.find(few.string() + ": trial 1 (t0): part"), std::string::npos) << lopo.output;
      EXPECT_FALSE(std::filesystem::exists(dir.path() / "lopo.json"));
    }
  }
  // Collecting again with a seed whose trials the file holds would append duplicates: refused
  // before any simulation.
  const auto seeded = dir.path() / "seeded.jsonl";
  std::ofstream(seeded) << "{\"format_version\": 3, \"feature\": [0, 1], \"success\": true, \"provenance\": \"sim seed 7 pile 0 trial 0 "
                           "object 1 grasp 2\"}\n";
  const CliRun rerun = run("train --cell " + kCell + " --seed 7 --trials-file " + seeded.string() + " --out " + model);
  EXPECT_EQ(rerun.code, 2) << rerun.output;
  EXPECT_NE(rerun.output.find("already holds the trials of seed 7"), std::string::npos) << rerun.output;
  // Shard specs that name no shard, and a shard without the piles it divides.
  for (const std::string spec : {"5/4", "0/0", "1", "a/b"}) {
    const CliRun bad = run("train --cell " + kCell + " --collect-only --piles 4 --shard " + spec + " --out " + model);
    EXPECT_EQ(bad.code, 2) << spec << ": " << bad.output;
    EXPECT_NE(bad.output.find("--shard"), std::string::npos) << bad.output;
  }
  EXPECT_EQ(run("train --cell " + kCell + " --collect-only --shard 0/2 --out " + model).code, 2);
  // Trials and a model of the feature layout before contact quality, opening and object size
  // (50 values), and neither --model nor --no-model: the file and line named.
  const auto old_trials = dir.path() / "old.jsonl";
  std::ofstream(old_trials) << "{\"format_version\": 1, \"feature\": [0, 1], \"success\": true, \"provenance\": \"t\"}\n";
  const CliRun old_set = run("train --cell " + kCell + " --no-simulation --trials-file " + old_trials.string() + " --out " + model);
  EXPECT_EQ(old_set.code, 2) << old_set.output;
  EXPECT_NE(old_set.output.find(old_trials.string() + ":1"), std::string::npos) << old_set.output;
  EXPECT_NE(old_set.output.find("another layout"), std::string::npos) << old_set.output;
  std::ofstream(dir.path() / "old.json") << "{\"format\": \"binpick swept-volume discriminator\", \"format_version\": 2}";
  const CliRun old = run("run --cell " + kCell + " --model " + (dir.path() / "old.json").string() + " --count 2");
  EXPECT_EQ(old.code, 2) << old.output;
  EXPECT_NE(old.output.find("format_version"), std::string::npos) << old.output;
  EXPECT_NE(old.output.find("another layout"), std::string::npos) << old.output;
  EXPECT_EQ(run("run --cell " + kCell + " --count 2").code, 2);
}
