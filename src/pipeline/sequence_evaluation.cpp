#include "binpick/pipeline/sequence_evaluation.hpp"

#include <algorithm>
#include <chrono>
#include <tuple>

#include "binpick/io/cell_config.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/perception/pose_metrics.hpp"
#include "../io/json_util.hpp"

namespace binpick::pipeline {
namespace {

double ratio(int a, int b, double if_empty) { return b > 0 ? static_cast<double>(a) / b : if_empty; }

void add(FrameEvaluation& total, const FrameEvaluation& f) {
  total.objects += f.objects;
  total.visible_objects += f.visible_objects;
  total.segments += f.segments;
  total.detections += f.detections;
  total.correct += f.correct;
  total.found += f.found;
  total.found_visible += f.found_visible;
  total.translation_error_sum += f.translation_error_sum;
  total.rotation_error_sum += f.rotation_error_sum;
  total.segmentation_seconds += f.segmentation_seconds;
  total.descriptor_seconds += f.descriptor_seconds;
  total.icp_seconds += f.icp_seconds;
}

}  // namespace

double SequenceEvaluation::recall_visible() const { return ratio(total.found_visible, total.visible_objects, 1.0); }
double SequenceEvaluation::recall_all() const { return ratio(total.found, total.objects, 1.0); }
double SequenceEvaluation::precision() const { return ratio(total.correct, total.detections, 1.0); }
double SequenceEvaluation::mean_translation_error() const {
  return total.correct > 0 ? total.translation_error_sum / total.correct : 0.0;
}
double SequenceEvaluation::mean_rotation_error() const {
  return total.correct > 0 ? total.rotation_error_sum / total.correct : 0.0;
}

SequenceEvaluation evaluate_sequence(const std::filesystem::path& dir, const perception::CvfhCrhIcpEstimator& estimator,
                                     const EvaluationParams& params) {
  using Clock = std::chrono::steady_clock;
  const auto info = io::load_sequence_info(dir / "sequence.json");
  const auto cell = io::load_cell_config(dir / info.cell);
  const auto& model = estimator.database().model_points();
  const double diameter = estimator.database().object_diameter();
  perception::SegmentationParams segmentation = params.segmentation;
  segmentation.object_diameter = diameter;

  SequenceEvaluation evaluation;
  evaluation.total.frame = -1;
  for (const auto& name : info.frames) {
    const auto truth = io::load_frame_truth(dir / name);
    const auto capture = io::load_capture(dir / truth.cloud);
    std::vector<Eigen::Vector3f> points;
    for (const auto& p : capture.cloud) points.push_back(capture.T_world_camera.cast<float>() * p.getVector3fMap());

    FrameEvaluation f;
    f.frame = truth.frame;
    const auto t0 = Clock::now();
    const auto segments = perception::segment_cloud(points, cell.bin, segmentation);
    f.segmentation_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    const auto estimation = estimator.estimate(segments.segments, capture.T_world_camera);
    f.descriptor_seconds = estimation.descriptor_seconds;
    f.icp_seconds = estimation.icp_seconds;
    f.segments = static_cast<int>(segments.segments.size());
    f.detections = static_cast<int>(estimation.detections.size());
    f.objects = static_cast<int>(truth.objects.size());
    for (const auto& o : truth.objects) f.visible_objects += o.visible_fraction >= params.visible_threshold;

    // One-to-one matching, smallest pose error first, within the error bound.
    std::vector<std::tuple<double, std::size_t, std::size_t>> pairs;
    for (std::size_t d = 0; d < estimation.detections.size(); ++d)
      for (std::size_t o = 0; o < truth.objects.size(); ++o) {
        const double e = perception::pose_error(model, estimation.detections[d].T_world_object,
                                                truth.objects[o].T_world_object, info.symmetric);
        if (e < params.correct_fraction * diameter) pairs.emplace_back(e, d, o);
      }
    std::sort(pairs.begin(), pairs.end());
    std::vector<bool> used_detection(estimation.detections.size()), used_object(truth.objects.size());
    for (const auto& [e, d, o] : pairs) {
      if (used_detection[d] || used_object[o]) continue;
      used_detection[d] = used_object[o] = true;
      ++f.correct;
      ++f.found;
      f.found_visible += truth.objects[o].visible_fraction >= params.visible_threshold;
      const auto& T_d = estimation.detections[d].T_world_object;
      const auto& T_o = truth.objects[o].T_world_object;
      f.translation_error_sum += (T_d.translation() - T_o.translation()).norm();
      f.rotation_error_sum += perception::rotation_error(T_d, T_o);
    }
    evaluation.frames.push_back(f);
    add(evaluation.total, f);
  }
  return evaluation;
}

void save_evaluation(const SequenceEvaluation& e, const std::filesystem::path& path) {
  using io::detail::Json;
  auto frame_json = [](const FrameEvaluation& f) {
    return Json{{"frame", f.frame},
                {"objects", f.objects},
                {"visible_objects", f.visible_objects},
                {"segments", f.segments},
                {"detections", f.detections},
                {"correct", f.correct},
                {"found", f.found},
                {"found_visible", f.found_visible},
                {"recall_visible", ratio(f.found_visible, f.visible_objects, 1.0)},
                {"recall_all", ratio(f.found, f.objects, 1.0)},
                {"precision", ratio(f.correct, f.detections, 1.0)},
                {"mean_translation_error_m", f.correct ? f.translation_error_sum / f.correct : 0.0},
                {"mean_rotation_error_deg", f.correct ? f.rotation_error_sum / f.correct * 180.0 / M_PI : 0.0},
                {"timings_s",
                 {{"segmentation", f.segmentation_seconds}, {"descriptors", f.descriptor_seconds}, {"icp", f.icp_seconds}}}};
  };
  Json j;
  j["format_version"] = 1;
  j["total"] = frame_json(e.total);
  j["frames"] = Json::array();
  for (const auto& f : e.frames) j["frames"].push_back(frame_json(f));
  io::detail::write_json_file(j, path);
}

}  // namespace binpick::pipeline
