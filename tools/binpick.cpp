// binpick command line: parses arguments, builds Params, calls the library, prints results.
// Exit codes: 0 success, 2 bad input (message names the file and field), 1 any other failure.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

#include <CLI/CLI.hpp>

#include "binpick/error.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/io/detections_io.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/perception/cvfh_crh_icp_estimator.hpp"
#include "binpick/pipeline/sequence_evaluation.hpp"
#include "binpick/io/scan_list.hpp"
#include "binpick/perception/view_database.hpp"
#include "binpick/version.hpp"
#ifdef BINPICK_WITH_SIM
#include "binpick/sim/sequence.hpp"
#endif

namespace {

namespace fs = std::filesystem;

void progress(const std::string& line) { std::cerr << "binpick: " << line << std::endl; }

struct PartsOptions {
  fs::path out;
  std::vector<std::string> names;
};

void add_parts(CLI::App& app, PartsOptions& o) {
  CLI::App* cmd = app.add_subcommand("parts", "Write the procedural industrial parts as binary STL files (metres)");
  cmd->add_option("--out", o.out, "output folder (created if missing)")->required();
  cmd->add_option("--name", o.names, "parts to write (default: all)")->check(CLI::IsMember(binpick::geometry::part_names()));
}

int run_parts(const PartsOptions& o) {
  fs::create_directories(o.out);
  const auto names = o.names.empty() ? binpick::geometry::part_names() : o.names;
  for (const auto& name : names) {
    const auto part = binpick::geometry::make_part(name);
    const fs::path path = o.out / (name + ".stl");
    binpick::io::save_stl(part.mesh, path);
    std::cout << "wrote " << path.string() << ": " << part.mesh.triangles.size() << " triangles, diameter "
              << part.mesh.diameter() << " m, " << part.primitives.size() << " collision primitives\n";
  }
  return 0;
}

struct ViewsOptions {
  fs::path cell;
  fs::path out;
  std::optional<fs::path> object;
  double object_scale = 1.0;
  std::optional<fs::path> scans;
  double distance = 0.6;
  bool our_cvfh = false;
  bool noise = false;
  int threads = 2;
};

void add_views(CLI::App& app, ViewsOptions& o) {
  CLI::App* cmd = app.add_subcommand("views", "Build the ViewDatabase: partial views of the object with CVFH and CRH descriptors");
  cmd->add_option("--cell", o.cell, "cell configuration (YAML): object, sensor intrinsics and noise")->required();
  cmd->add_option("--out", o.out, "output file (.views)")->required();
  cmd->add_option("--object", o.object, "object mesh file instead of the cell's object");
  cmd->add_option("--object-scale", o.object_scale, "unit scale of --object (0.001 for millimetres)")->check(CLI::PositiveNumber);
  cmd->add_option("--scans", o.scans, "recorded views (JSON list of PCD files with T_camera_object) instead of rendering");
  cmd->add_option("--distance", o.distance, "camera distance to the object centre [m] for rendered views")->check(CLI::PositiveNumber);
  cmd->add_flag("--our-cvfh", o.our_cvfh, "OUR-CVFH descriptors instead of CVFH");
  cmd->add_flag("--noise", o.noise, "render the views with the cell's sensor noise");
  cmd->add_option("--threads", o.threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
}

int run_views(const ViewsOptions& o) {
  const auto cell = binpick::io::load_cell_config(o.cell);
  binpick::perception::ViewDatabaseParams params;
  params.distance = o.distance;
  params.intrinsics = cell.sensor.camera.intrinsics;
  params.noise = o.noise;
  params.noise_model = cell.sensor.camera.noise;
  params.descriptors.our_cvfh = o.our_cvfh;
  params.num_threads = o.threads;
  binpick::perception::ViewDatabase db;
  if (o.scans) {
    std::vector<binpick::perception::RecordedView> views;
    for (const auto& scan : binpick::io::load_scan_list(*o.scans)) {
      binpick::perception::RecordedView view;
      view.T_camera_object = scan.T_camera_object;
      for (const auto& p : scan.capture.cloud) view.points.push_back(p.getVector3fMap());
      views.push_back(std::move(view));
    }
    db = binpick::perception::ViewDatabase::from_recorded(views, params);
  } else {
    binpick::io::ObjectConfig object = cell.object;
    if (o.object) {
      if (!fs::is_regular_file(*o.object)) throw binpick::InputError(o.object->string(), "--object", "mesh file not found");
      object = binpick::io::ObjectConfig{};
      object.mesh = fs::absolute(*o.object);
      object.scale = o.object_scale;
    }
    db = binpick::perception::ViewDatabase::from_mesh(binpick::io::load_object_model(object).mesh, params);
  }
  db.save(o.out);
  std::size_t descriptors = 0;
  for (const auto& v : db.views()) descriptors += v.descriptors.size();
  std::cout << "wrote " << o.out.string() << ": " << db.views().size() << " views, " << descriptors
            << " descriptors, " << db.model_points().size() << " model points, object diameter "
            << db.object_diameter() << " m\n";
  return 0;
}

struct RecognizeOptions {
  fs::path cell;
  fs::path views;
  fs::path cloud;
  std::optional<fs::path> out;
  std::optional<fs::path> labels;
  std::optional<fs::path> camera_pose;
  std::optional<std::string> segmenter;
  int threads = 2;
};

void add_recognize(CLI::App& app, RecognizeOptions& o) {
  CLI::App* cmd = app.add_subcommand("recognize", "First-trial recognition of one capture: segmentation, CVFH + CRH, ICP");
  cmd->add_option("--cell", o.cell, "cell configuration (YAML): the bin")->required();
  cmd->add_option("--views", o.views, "view database (from binpick views)")->required();
  cmd->add_option("--cloud", o.cloud, "capture (PCD, camera frame, T_world_camera in VIEWPOINT)")->required();
  cmd->add_option("--out", o.out, "detections (JSON); printed to stdout without it");
  cmd->add_option("--labels", o.labels, "segment id per point (organized PCD of uint32 label, 2^32-1: none)");
  cmd->add_option("--camera-pose", o.camera_pose, "JSON file with T_world_camera (e.g. frame_NNN.json), instead of VIEWPOINT");
  cmd->add_option("--segmenter", o.segmenter, "euclidean (the paper's) or region_growing; default: the cell's")
      ->check(CLI::IsMember({"euclidean", "region_growing"}));
  cmd->add_option("--threads", o.threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
}

// Segmentation and estimator settings from the cell's recognition block (and --segmenter).
binpick::perception::SegmentationParams segmentation_params(const binpick::io::RecognitionConfig& r,
                                                            const std::optional<std::string>& segmenter) {
  binpick::perception::SegmentationParams p;
  p.type = binpick::perception::segmenter_from_string(segmenter.value_or(r.segmenter));
  p.voxel_size = r.voxel_size;
  p.cluster_tolerance = r.cluster_tolerance;
  return p;
}

int run_recognize(const RecognizeOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto cell = binpick::io::load_cell_config(o.cell);
  auto capture = binpick::io::load_capture(o.cloud);
  if (o.camera_pose) capture.T_world_camera = binpick::io::load_camera_pose(*o.camera_pose);
  binpick::io::DetectionsFile result;
  result.cloud = o.cloud.string();
  result.T_world_camera = capture.T_world_camera;
  // Units: a depth sensor sees at most a few metres; larger coordinates mean millimetres.
  float extent = 0.0f;
  std::vector<Eigen::Vector3f> points_world;
  for (const auto& p : capture.cloud) {
    if (std::isfinite(p.z)) extent = std::max(extent, p.getVector3fMap().cwiseAbs().maxCoeff());
    points_world.push_back(capture.T_world_camera.cast<float>() * p.getVector3fMap());
  }
  if (extent > 20.0f)
    throw binpick::InputError(o.cloud.string(), "x/y/z", "coordinates reach " + std::to_string(extent) +
                                                            ": the cloud looks like millimetres, binpick expects metres");
  binpick::perception::EstimatorParams estimator_params;
  estimator_params.num_threads = o.threads;
  estimator_params.min_inlier_ratio = cell.recognition.min_inlier_ratio;
  const binpick::perception::CvfhCrhIcpEstimator estimator(binpick::perception::ViewDatabase::load(o.views),
                                                           estimator_params);
  auto segmentation = segmentation_params(cell.recognition, o.segmenter);
  segmentation.object_diameter = estimator.database().object_diameter();
  const auto t0 = Clock::now();
  const auto segments = binpick::perception::segment_cloud(points_world, cell.bin, segmentation);
  result.segmentation_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  if (segments.points_in_bin == 0)
    result.warnings.push_back("no point of the cloud lies inside the bin: check T_world_camera and the cell");
  binpick::perception::Scene scene{segments.floor_world, {}};
  for (const auto& p : capture.cloud) scene.points_camera.push_back(p.getVector3fMap());
  const auto estimation = estimator.estimate(segments.segments, capture.T_world_camera, scene);
  result.segments = static_cast<int>(segments.segments.size());
  result.descriptor_seconds = estimation.descriptor_seconds;
  result.icp_seconds = estimation.icp_seconds;
  for (const auto& d : estimation.detections)
    result.detections.push_back({d.segment_id, d.T_world_object, d.score, d.inlier_ratio, d.rmse, d.view});
  for (const auto& w : result.warnings) std::cerr << "binpick: warning: " << w << "\n";
  if (o.labels)
    binpick::io::save_labels(segments.labels, static_cast<int>(capture.cloud.width), static_cast<int>(capture.cloud.height),
                             *o.labels);
  if (o.out) {
    binpick::io::save_detections(result, *o.out);
    std::cout << "wrote " << o.out->string() << ": ";
  }
  std::cout << result.detections.size() << " detections in " << result.segments << " segments (segmentation "
            << result.segmentation_seconds << " s, descriptors " << result.descriptor_seconds << " s, ICP "
            << result.icp_seconds << " s)\n";
  return 0;
}

struct EvalOptions {
  fs::path sequence;
  std::optional<fs::path> views;
  std::optional<fs::path> out;
  std::optional<std::string> segmenter;
  int threads = 2;
};

void add_eval(CLI::App& app, EvalOptions& o) {
  CLI::App* cmd = app.add_subcommand("eval", "Recognize every frame of a recorded sequence and compare with its ground truth");
  cmd->add_option("--sequence", o.sequence, "sequence folder (from binpick simulate)")->required();
  cmd->add_option("--views", o.views, "view database; default: built from the sequence's object.stl");
  cmd->add_option("--out", o.out, "evaluation (JSON)");
  cmd->add_option("--segmenter", o.segmenter, "euclidean (the paper's) or region_growing; default: the cell's")
      ->check(CLI::IsMember({"euclidean", "region_growing"}));
  cmd->add_option("--threads", o.threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
}

int run_eval(const EvalOptions& o) {
  const auto info = binpick::io::load_sequence_info(o.sequence / "sequence.json");
  const auto cell = binpick::io::load_cell_config(o.sequence / info.cell);
  binpick::perception::ViewDatabase db;
  if (o.views) {
    db = binpick::perception::ViewDatabase::load(*o.views);
  } else {
    binpick::perception::ViewDatabaseParams params;
    params.intrinsics = cell.sensor.camera.intrinsics;
    params.num_threads = o.threads;
    db = binpick::perception::ViewDatabase::from_mesh(binpick::io::load_object_model(cell.object).mesh, params);
  }
  binpick::perception::EstimatorParams estimator_params;
  estimator_params.num_threads = o.threads;
  estimator_params.min_inlier_ratio = cell.recognition.min_inlier_ratio;
  const binpick::perception::CvfhCrhIcpEstimator estimator(std::move(db), estimator_params);
  binpick::pipeline::EvaluationParams params;
  params.segmentation = segmentation_params(cell.recognition, o.segmenter);
  const auto e = binpick::pipeline::evaluate_sequence(o.sequence, estimator, params);
  for (const auto& f : e.frames)
    std::cerr << "binpick: frame " << f.frame << ": " << f.found_visible << "/" << f.visible_objects
              << " visible objects found, " << f.correct << "/" << f.detections << " detections correct, "
              << f.segments << " segments (" << f.well_segmented_visible << " visible objects well segmented, "
              << f.impure_segments << " impure)\n";
  if (o.out) binpick::pipeline::save_evaluation(e, *o.out);
  const auto& t = e.total;
  const double frames = static_cast<double>(std::max<std::size_t>(1, e.frames.size()));
  char rotation[32] = "n/a (symmetric)";
  if (!e.symmetric) std::snprintf(rotation, sizeof rotation, "%.2f deg", e.mean_rotation_error() * 180 / M_PI);
  std::printf("%s: %zu frames, recall %.3f (visible >= 0.5) %.3f (all), precision %.3f, error %.1f mm %s; "
              "well segmented %.3f; per frame: segmentation %.3f s, descriptors %.3f s, ICP %.3f s\n",
              o.sequence.string().c_str(), e.frames.size(), e.recall_visible(), e.recall_all(), e.precision(),
              1000 * e.mean_translation_error(), rotation,
              t.visible_objects ? static_cast<double>(t.well_segmented_visible) / t.visible_objects : 1.0,
              t.segmentation_seconds / frames, t.descriptor_seconds / frames, t.icp_seconds / frames);
  return 0;
}

#ifdef BINPICK_WITH_SIM
struct SimulateOptions {
  fs::path cell;
  std::optional<fs::path> object;
  double object_scale = 1.0;
  int count = 9;
  int picks = 2;
  std::uint64_t seed = 1;
  fs::path out;
  bool no_noise = false;
  bool symmetric = false;
  bool force = false;
  int threads = 2;
};

void add_simulate(CLI::App& app, SimulateOptions& o) {
  CLI::App* cmd = app.add_subcommand("simulate", "Drop a pile in the simulated cell, then capture and pick, recording a sequence");
  cmd->add_option("--cell", o.cell, "cell configuration (YAML)")->required();
  cmd->add_option("--object", o.object, "object mesh file (STL, OBJ, PLY, DAE); replaces the cell's object");
  cmd->add_option("--object-scale", o.object_scale, "unit scale of --object (0.001 for millimetres)")->check(CLI::PositiveNumber);
  cmd->add_option("--count", o.count, "objects to drop")->check(CLI::Range(1, 1000));
  cmd->add_option("--picks", o.picks, "picks; the sequence has picks + 1 frames")->check(CLI::Range(0, 1000));
  cmd->add_option("--seed", o.seed, "seed of the drop and the sensor noise");
  cmd->add_option("--out", o.out, "output folder (must not exist unless --force)")->required();
  cmd->add_flag("--no-noise", o.no_noise, "ideal sensor: exact depths, no shadows");
  cmd->add_flag("--symmetric", o.symmetric, "the object is rotationally symmetric: evaluate poses by ADD-S");
  cmd->add_flag("--force", o.force, "replace an existing output folder");
  cmd->add_option("--threads", o.threads, "rendering threads (0: all cores)")->check(CLI::Range(0, 256));
}

int run_simulate(const SimulateOptions& o) {
  binpick::io::CellConfig cell = binpick::io::load_cell_config(o.cell);
  if (o.object) {
    if (!fs::is_regular_file(*o.object)) throw binpick::InputError(o.object->string(), "--object", "mesh file not found");
    cell.object = binpick::io::ObjectConfig{};
    cell.object.mesh = fs::absolute(*o.object);
    cell.object.scale = o.object_scale;
  }
  if (o.symmetric) cell.object.symmetric = true;
  binpick::sim::SequenceParams params;
  params.count = o.count;
  params.picks = o.picks;
  params.seed = o.seed;
  params.noise = !o.no_noise;
  params.overwrite = o.force;
  params.num_threads = o.threads;
  params.progress = progress;
  const auto result = binpick::sim::simulate_sequence(cell, params, o.out);
  std::cout << "wrote " << result.frames << " frames to " << result.folder.string() << " (" << result.picks_held << "/"
            << o.picks << " picks held)\n";
  return 0;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"binpick: iterative visual recognition for learning-based randomized bin-picking"};
  app.set_version_flag("--version", std::string("binpick ") + binpick::kVersion);
  app.require_subcommand(1);
  PartsOptions parts;
  add_parts(app, parts);
  ViewsOptions views;
  add_views(app, views);
  RecognizeOptions recognize;
  add_recognize(app, recognize);
  EvalOptions eval;
  add_eval(app, eval);
#ifdef BINPICK_WITH_SIM
  SimulateOptions simulate;
  add_simulate(app, simulate);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    if (app.got_subcommand("parts")) return run_parts(parts);
    if (app.got_subcommand("views")) return run_views(views);
    if (app.got_subcommand("recognize")) return run_recognize(recognize);
    if (app.got_subcommand("eval")) return run_eval(eval);
#ifdef BINPICK_WITH_SIM
    if (app.got_subcommand("simulate")) return run_simulate(simulate);
#endif
  } catch (const binpick::InputError& e) {
    std::cerr << "binpick: error: " << e.what() << std::endl;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "binpick: error: " << e.what() << std::endl;
    return 1;
  }
  return 1;
}
