// binpick recognize: first-trial recognition of one capture.
#include <iostream>

#include "binpick/io/detections_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

struct RecognizeOptions {
  fs::path cell;
  fs::path views;
  fs::path cloud;
  std::optional<fs::path> out;
  std::optional<fs::path> labels;
  std::optional<fs::path> camera_pose;
  std::optional<perception::SegmenterType> segmenter;
  int threads = 2;
};

int run_recognize(const RecognizeOptions& o) {
  const auto cell = pipeline::load_cell(o.cell, false);  // recognition needs no robot
  auto capture = io::load_capture(o.cloud, cell.limits);
  if (o.camera_pose) capture.T_world_camera = io::load_camera_pose(*o.camera_pose);
  const auto& points_camera = capture_points(capture, o.cloud);
  auto views = perception::ViewDatabase::load(o.views);
  const double diameter = views.object_diameter();
  const perception::CvfhCrhIcpEstimator estimator(std::move(views), estimator_params(cell, diameter, o.threads));
  const auto params = recognition_params(cell, estimator.database(), o.segmenter);
  const perception::IncrementalRecognizer recognizer(estimator, cell.bin, params);
  const auto step = recognizer.recognize(points_camera, capture.T_world_camera, {});

  io::DetectionsFile result;
  result.cloud = o.cloud.string();
  result.T_world_camera = capture.T_world_camera;
  result.segments = static_cast<int>(step.segments.size());
  result.segmentation_seconds = step.segmentation_seconds;
  result.descriptor_seconds = step.descriptor_seconds;
  result.icp_seconds = step.icp_seconds;
  result.warnings = io::load_object_model(cell.object, cell.limits).warnings;
  result.warnings.insert(result.warnings.end(), estimator.warnings().begin(), estimator.warnings().end());
  if (step.points_in_bin == 0)
    result.warnings.push_back("no point of the cloud lies inside the bin: check T_world_camera and the cell");
  for (const auto& t : step.objects) {
    const auto& d = t.detection;
    result.detections.push_back({d.segment_id, d.T_world_object, d.score, d.inlier_ratio, d.rmse, d.view, d.pose_sigma, d.alternatives});
  }
  print_warnings(result.warnings);
  if (o.labels) {
    std::vector<Eigen::Vector3f> points_world;
    for (const auto& p : points_camera) points_world.push_back(capture.T_world_camera.cast<float>() * p);
    io::save_labels(perception::label_points(points_world, step.segments, 1.5 * params.segmentation.voxel_size),
                    static_cast<int>(capture.width), static_cast<int>(capture.height), *o.labels);
  }
  if (o.out) {
    io::save_detections(result, *o.out);
    std::cout << "wrote " << o.out->string() << ": ";
  }
  std::cout << result.detections.size() << " detections in " << result.segments << " segments (segmentation "
            << result.segmentation_seconds << " s, descriptors " << result.descriptor_seconds << " s, ICP "
            << result.icp_seconds << " s)\n";
  return 0;
}

}  // namespace

Command add_recognize(CLI::App& app) {
  auto o = std::make_shared<RecognizeOptions>();
  CLI::App* cmd = app.add_subcommand("recognize", summary_of("recognize"));
  cmd->add_option("--cell", o->cell, "cell configuration (YAML): the bin")->required();
  cmd->add_option("--views", o->views, "view database (from binpick views)")->required();
  cmd->add_option("--cloud", o->cloud, "capture (PCD, camera frame, T_world_camera in VIEWPOINT)")->required();
  cmd->add_option("--out", o->out, "detections (JSON); printed to stdout without it");
  cmd->add_option("--labels", o->labels, "segment id per point (organized PCD of uint32 label, 2^32-1: none)");
  cmd->add_option("--camera-pose", o->camera_pose, "JSON file with T_world_camera (e.g. frame_NNN.json), instead of VIEWPOINT");
  add_segmenter_option(cmd, o->segmenter);
  cmd->add_option("--threads", o->threads, "threads (0: all cores)")->check(CLI::Range(0, 256));
  return {cmd, [o] { return run_recognize(*o); }};
}

}  // namespace binpick::cli
