#include "binpick/eval/sequence_evaluation.hpp"

#include <algorithm>
#include <chrono>
#include <limits>
#include <map>
#include <tuple>

#include "binpick/error.hpp"
#include "binpick/eval/pose_metrics.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/perception/segmentation_agreement.hpp"
#include "binpick/pipeline/cell.hpp"
#include "internal/json.hpp"

namespace binpick::eval {
namespace {

double ratio(int a, int b, double if_empty) { return b > 0 ? static_cast<double>(a) / b : if_empty; }

void add(FrameEvaluation& total, const FrameEvaluation& f) {
  total.objects += f.objects;
  total.visible_objects += f.visible_objects;
  total.segments += f.segments;
  total.detections += f.detections;
  total.correct += f.correct;
  total.ambiguous += f.ambiguous;
  total.confidently_wrong += f.confidently_wrong;
  total.wrong_with_right_alternative += f.wrong_with_right_alternative;
  total.found += f.found;
  total.found_visible += f.found_visible;
  total.well_segmented_visible += f.well_segmented_visible;
  total.impure_segments += f.impure_segments;
  total.translation_error_sum += f.translation_error_sum;
  total.rotation_error_sum += f.rotation_error_sum;
  total.bop_targets += f.bop_targets;
  for (int k = 0; k < kBopThresholds; ++k) {
    total.mssd_matched[static_cast<std::size_t>(k)] += f.mssd_matched[static_cast<std::size_t>(k)];
    total.mspd_matched[static_cast<std::size_t>(k)] += f.mspd_matched[static_cast<std::size_t>(k)];
  }
  total.reused += f.reused;
  total.wrong_reuses += f.wrong_reuses;
  total.static_reuses += f.static_reuses;
  total.static_reuse_error_sum += f.static_reuse_error_sum;
  total.segmentation_seconds += f.segmentation_seconds;
  total.reuse_seconds += f.reuse_seconds;
  total.descriptor_seconds += f.descriptor_seconds;
  total.icp_seconds += f.icp_seconds;
  total.verification_seconds += f.verification_seconds;
  total.recognition_seconds += f.recognition_seconds;
}

// Segmentation against the ground-truth pixel ids: fills the segment fields of `objects` and
// the segmentation counts of `f`.
void evaluate_segmentation(const std::vector<int>& segment_of_pixel, const std::vector<int>& object_of_pixel,
                           int segments, double visible_threshold, std::vector<ObjectEvaluation>& objects,
                           FrameEvaluation& f) {
  std::vector<int> ids;
  for (const auto& o : objects) ids.push_back(o.id);
  const auto agreement = perception::compare_with_truth(segment_of_pixel, object_of_pixel, ids, segments);
  f.impure_segments += agreement.impure_segments;
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const auto& a = agreement.objects[o];
    objects[o].segment = a.segment;
    objects[o].segment_share = a.share;
    objects[o].segment_purity = a.purity;
    f.well_segmented_visible += objects[o].visible_fraction >= visible_threshold && a.well_segmented();
  }
}

// BOP's matching at one threshold: the estimates by descending score, each to the unmatched
// target of least error below the threshold. Returns the targets matched.
int bop_matches(const std::vector<std::vector<double>>& error, const std::vector<std::size_t>& by_score,
                const std::vector<bool>& target, double threshold) {
  std::vector<bool> used(target.size());
  int matched = 0;
  for (std::size_t d : by_score) {
    std::size_t best = target.size();
    for (std::size_t o = 0; o < target.size(); ++o)
      if (target[o] && !used[o] && error[d][o] < threshold && (best == target.size() || error[d][o] < error[d][best]))
        best = o;
    if (best == target.size()) continue;
    used[best] = true;
    ++matched;
  }
  return matched;
}

double mean_recall(const std::array<int, kBopThresholds>& matched, int targets) {
  double sum = 0.0;
  for (int m : matched) sum += ratio(m, targets, 1.0);
  return sum / kBopThresholds;
}

// Every n-th model point, at most `count` (ADD under a group of hundreds of symmetries).
std::vector<Eigen::Vector3f> thinned(const std::vector<Eigen::Vector3f>& points, std::size_t count) {
  if (points.size() <= count) return points;
  std::vector<Eigen::Vector3f> out;
  const std::size_t stride = (points.size() + count - 1) / count;
  for (std::size_t i = 0; i < points.size(); i += stride) out.push_back(points[i]);
  return out;
}

// One frame by the PCL reference pipeline, on the segments of the recognizer's segmentation.
perception::IncrementalResult recognize_with(const PclReferenceEstimator& reference,
                                             const perception::IncrementalRecognizer& recognizer,
                                             const std::vector<Eigen::Vector3f>& points_camera,
                                             const std::vector<Eigen::Vector3f>& points_world, const Pose& T_world_camera,
                                             FrameEvaluation& f) {
  perception::IncrementalResult step;
  const auto t0 = std::chrono::steady_clock::now();
  auto segmentation = perception::segment_cloud(points_world, recognizer.bin(), recognizer.params().segmentation);
  const auto t1 = std::chrono::steady_clock::now();
  const auto estimated = reference.estimate(segmentation.segments, T_world_camera, points_camera);
  step.segments = std::move(segmentation.segments);
  for (const auto& d : estimated.detections) step.objects.push_back({static_cast<int>(step.objects.size()), d, false});
  step.segmentation_seconds = std::chrono::duration<double>(t1 - t0).count();
  step.descriptor_seconds = estimated.descriptor_seconds;
  step.icp_seconds = estimated.icp_seconds;
  f.verification_seconds = estimated.verification_seconds;
  step.total_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return step;
}

}  // namespace

double SequenceEvaluation::recall_visible() const { return ratio(total.found_visible, total.visible_objects, 1.0); }
double SequenceEvaluation::recall_all() const { return ratio(total.found, total.objects, 1.0); }
double SequenceEvaluation::precision() const { return ratio(total.correct, total.detections, 1.0); }
double SequenceEvaluation::confidently_wrong_share() const { return ratio(total.confidently_wrong, total.detections, 0.0); }
double SequenceEvaluation::mean_translation_error() const {
  return total.correct > 0 ? total.translation_error_sum / total.correct : 0.0;
}
double SequenceEvaluation::mean_rotation_error() const {
  return total.correct > 0 ? total.rotation_error_sum / total.correct : 0.0;
}
double SequenceEvaluation::ar_mssd() const { return mean_recall(total.mssd_matched, total.bop_targets); }
double SequenceEvaluation::ar_mspd() const { return mean_recall(total.mspd_matched, total.bop_targets); }
double SequenceEvaluation::ar() const { return 0.5 * (ar_mssd() + ar_mspd()); }

namespace {

// What a frame's detections are judged with: the object's model points (ADD), mesh vertices
// (MSSD, MSPD), symmetry group and diameter, and the thresholds.
struct Judge {
  std::vector<Eigen::Vector3f> model;
  std::vector<Vec3> vertices;
  std::vector<Pose> symmetries;
  double diameter = 0;
  const EvaluationParams* params = nullptr;

  double add(const Pose& T_detected, const Pose& T_true) const {
    return add_symmetric_error(model, T_detected, T_true, symmetries).error;
  }
  bool near(const Pose& a, const Pose& b) const { return (a.translation() - b.translation()).norm() <= 2.5 * diameter; }
};

// Errors of every detection against every object under the symmetry group. Pairs whose
// origins are more than 2.5 diameters apart are not compared: their MSSD and ADD exceed 0.5
// diameters, the largest threshold (every surface point is within a diameter of the origin).
struct PoseErrors {
  std::vector<std::vector<double>> add_sym, mssd, mspd;  // [detection][object]
  std::vector<std::vector<Pose>> nearest_copy;           // the symmetric copy of the truth nearest
};

PoseErrors pose_errors(const std::vector<perception::Detection>& detections, const io::FrameTruth& truth, const Judge& judge,
                       FrameEvaluation& f) {
  const auto inf = std::numeric_limits<double>::infinity();
  const std::size_t D = detections.size(), O = truth.objects.size();
  PoseErrors e;
  e.add_sym.assign(D, std::vector<double>(O, inf));
  e.mssd = e.mspd = e.add_sym;
  e.nearest_copy.assign(D, std::vector<Pose>(O, Pose::Identity()));
  const Pose T_camera_world = truth.T_world_camera.inverse();
  for (std::size_t d = 0; d < D; ++d)
    for (std::size_t o = 0; o < O; ++o) {
      const auto& T_d = detections[d].T_world_object;
      const auto& T_o = truth.objects[o].T_world_object;
      if (!judge.near(T_d, T_o)) continue;
      const auto best = add_symmetric_error(judge.model, T_d, T_o, judge.symmetries);
      e.add_sym[d][o] = best.error;
      e.nearest_copy[d][o] = best.T_truth;
      e.mssd[d][o] = mssd_error(judge.vertices, T_d, T_o, judge.symmetries);
      e.mspd[d][o] = mspd_error(judge.vertices, truth.intrinsics, T_camera_world * T_d, T_camera_world * T_o, judge.symmetries);
      auto& r = f.detection_results[d];
      if (r.nearest_object < 0 || e.add_sym[d][o] < r.nearest_error) {
        r.nearest_object = truth.objects[o].id;
        r.nearest_error = e.add_sym[d][o];
        r.mssd = e.mssd[d][o];
        r.mspd = e.mspd[d][o];
      }
    }
  return e;
}

// BOP: recall of the targets at each MSSD and MSPD threshold.
void score_bop(const PoseErrors& e, const std::vector<perception::Detection>& detections, const io::FrameTruth& truth,
               const Judge& judge, FrameEvaluation& f) {
  const std::size_t D = detections.size(), O = truth.objects.size();
  std::vector<bool> target(O);
  for (std::size_t o = 0; o < O; ++o) {
    target[o] = truth.objects[o].visible_fraction >= judge.params->bop_visible_threshold;
    f.bop_targets += target[o];
  }
  std::vector<std::size_t> by_score(D);
  for (std::size_t d = 0; d < D; ++d) by_score[d] = d;
  std::stable_sort(by_score.begin(), by_score.end(),
                   [&](std::size_t a, std::size_t b) { return detections[a].score > detections[b].score; });
  const double pixel_scale = truth.intrinsics.width / 640.0;
  for (int k = 0; k < kBopThresholds; ++k) {
    const auto i = static_cast<std::size_t>(k);
    f.mssd_matched[i] = bop_matches(e.mssd, by_score, target, 0.05 * (k + 1) * judge.diameter);
    f.mspd_matched[i] = bop_matches(e.mspd, by_score, target, 5.0 * (k + 1) * pixel_scale);
  }
}

// One-to-one matching, smallest pose error first, within the error bound.
void match_detections(const PoseErrors& e, const std::vector<perception::Detection>& detections, const io::FrameTruth& truth,
                      const Judge& judge, FrameEvaluation& f) {
  const std::size_t D = detections.size(), O = truth.objects.size();
  std::vector<std::tuple<double, std::size_t, std::size_t>> pairs;
  for (std::size_t d = 0; d < D; ++d)
    for (std::size_t o = 0; o < O; ++o)
      if (e.add_sym[d][o] < judge.params->correct_fraction * judge.diameter) pairs.emplace_back(e.add_sym[d][o], d, o);
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> used_detection(D), used_object(O);
  for (const auto& [error, d, o] : pairs) {
    if (used_detection[d] || used_object[o]) continue;
    used_detection[d] = used_object[o] = true;
    f.detection_results[d].object = truth.objects[o].id;
    f.object_results[o].detection = static_cast<int>(d);
    f.object_results[o].error = error;
    ++f.correct;
    ++f.found;
    f.found_visible += truth.objects[o].visible_fraction >= judge.params->visible_threshold;
    const auto& T_d = detections[d].T_world_object;
    const auto& T_o = e.nearest_copy[d][o];
    f.translation_error_sum += (T_d.translation() - T_o.translation()).norm();
    f.rotation_error_sum += rotation_error(T_d, T_o);
  }
}

// Wrong detections: flagged as ambiguous (and whether an alternative was right), or not.
void judge_wrong_detections(const std::vector<perception::Detection>& detections, const io::FrameTruth& truth, const Judge& judge,
                            FrameEvaluation& f) {
  for (std::size_t d = 0; d < detections.size(); ++d) {
    const auto& r = f.detection_results[d];
    f.ambiguous += r.ambiguous;
    if (r.object >= 0) continue;
    if (!r.ambiguous) {
      ++f.confidently_wrong;
      continue;
    }
    const bool right = std::any_of(detections[d].alternatives.begin(), detections[d].alternatives.end(), [&](const Pose& T) {
      return std::any_of(truth.objects.begin(), truth.objects.end(), [&](const io::ObjectTruth& o) {
        return (T.translation() - o.T_world_object.translation()).norm() < 2.5 * judge.diameter &&
               judge.add(T, o.T_world_object) < judge.params->correct_fraction * judge.diameter;
      });
    });
    f.wrong_with_right_alternative += right;
  }
}

// Reuses judged by the true motion of the nearest object since the previous frame.
void judge_reuses(const std::map<int, Pose>& previous_truth, const io::FrameTruth& truth, const Judge& judge, FrameEvaluation& f) {
  for (const auto& r : f.detection_results) {
    if (!r.reused) continue;
    ++f.reused;
    const auto was = previous_truth.find(r.nearest_object);
    const auto is = std::find_if(truth.objects.begin(), truth.objects.end(),
                                 [&r](const io::ObjectTruth& o) { return o.id == r.nearest_object; });
    const bool moved = was == previous_truth.end() || is == truth.objects.end() ||
                       judge.add(was->second, is->T_world_object) > judge.params->moved_threshold;
    if (moved) {
      ++f.wrong_reuses;
    } else {
      ++f.static_reuses;
      f.static_reuse_error_sum += r.nearest_error;
    }
  }
}

// The recognizer's result on a frame, in the frame's evaluation: its timings, its segments
// against the labels (per-point truth), its detections.
void record_step(const perception::IncrementalResult& step, const io::FrameTruth& truth, const std::vector<int>& object_of_pixel,
                 const std::vector<Eigen::Vector3f>& points_world, double radius, const EvaluationParams& params, FrameEvaluation& f) {
  f.segmentation_seconds = step.segmentation_seconds;
  f.reuse_seconds = step.reuse_seconds;
  f.descriptor_seconds = step.descriptor_seconds;
  f.icp_seconds = step.icp_seconds;
  f.recognition_seconds = step.total_seconds;
  f.segments = static_cast<int>(step.segments.size());
  f.detections = static_cast<int>(step.objects.size());
  f.objects = static_cast<int>(truth.objects.size());
  for (const auto& o : truth.objects) {
    f.visible_objects += o.visible_fraction >= params.visible_threshold;
    f.object_results.push_back({o.id, o.visible_fraction});
  }
  evaluate_segmentation(perception::label_points(points_world, step.segments, radius), object_of_pixel, f.segments,
                        params.visible_threshold, f.object_results, f);
  for (const auto& o : step.objects)
    f.detection_results.push_back({o.detection.segment_id, o.detection.score, o.detection.ambiguous(), o.detection.inlier_ratio,
                                   o.detection.coverage, o.detection.free_space_violation, o.detection.pose_sigma, o.reused});
}

}  // namespace

SequenceEvaluation evaluate_sequence(const std::filesystem::path& dir, const perception::CvfhCrhIcpEstimator& estimator,
                                     const EvaluationParams& params) {
  const auto info = io::load_sequence_info(dir / "sequence.json");
  const auto cell = pipeline::load_cell(dir / info.cell, false);
  const auto object = io::load_object_model(cell.object, cell.limits);
  const Judge judge{thinned(estimator.database().model_points(), 1000), object.mesh.vertices,
                    object.symmetries.transformations(params.symmetry_step), estimator.database().object_diameter(), &params};
  const perception::IncrementalRecognizer recognizer(estimator, cell.bin, params.recognition);
  if (params.reference && params.incremental)
    throw InputError("parameter", "evaluation", "the reference pipeline recognizes every frame in full");
  std::optional<PclReferenceEstimator> reference;
  if (params.reference) reference.emplace(estimator.database(), cell.sensor.camera.intrinsics, *params.reference);
  const double radius = 1.5 * params.recognition.segmentation.voxel_size;

  SequenceEvaluation evaluation;
  evaluation.incremental = params.incremental;
  evaluation.symmetries = static_cast<int>(judge.symmetries.size());
  evaluation.diameter = judge.diameter;
  evaluation.total.frame = -1;
  perception::RecognitionMemory memory;
  std::map<int, Pose> previous_truth;  // object id -> pose in the previous frame
  for (const auto& name : info.frames) {
    const auto truth = io::load_frame_truth(dir / name);
    const auto capture = io::load_capture(dir / truth.cloud, cell.limits);
    std::vector<Eigen::Vector3f> points_world;
    for (const auto& p : capture.points) points_world.push_back(capture.T_world_camera.cast<float>() * p);
    const auto object_of_pixel = io::load_labels(dir / truth.labels, nullptr, nullptr, cell.limits);
    if (object_of_pixel.size() != points_world.size())
      throw InputError((dir / truth.labels).string(), "POINTS",
                       "has " + std::to_string(object_of_pixel.size()) + " labels for a cloud of " +
                           std::to_string(points_world.size()) + " points");

    FrameEvaluation f;
    f.frame = truth.frame;
    if (!params.incremental) memory = {};
    const auto step = reference ? recognize_with(*reference, recognizer, capture.points, points_world, capture.T_world_camera, f)
                                : recognizer.recognize(capture.points, capture.T_world_camera, memory);
    memory = step.memory;
    record_step(step, truth, object_of_pixel, points_world, radius, params, f);
    std::vector<perception::Detection> detections;
    for (const auto& o : step.objects) detections.push_back(o.detection);
    const PoseErrors errors = pose_errors(detections, truth, judge, f);
    score_bop(errors, detections, truth, judge, f);
    match_detections(errors, detections, truth, judge, f);
    judge_wrong_detections(detections, truth, judge, f);
    judge_reuses(previous_truth, truth, judge, f);
    previous_truth.clear();
    for (const auto& o : truth.objects) previous_truth[o.id] = o.T_world_object;
    evaluation.frames.push_back(f);
    add(evaluation.total, f);
  }
  return evaluation;
}

void save_evaluation(const SequenceEvaluation& e, const std::filesystem::path& path) {
  using internal::Json;
  auto recalls = [](const std::array<int, kBopThresholds>& matched, int targets) {
    Json r = Json::array();
    for (int m : matched) r.push_back(ratio(m, targets, 1.0));
    return r;
  };
  auto frame_json = [&recalls](const FrameEvaluation& f) {
    Json j{{"frame", f.frame},
           {"objects", f.objects},
           {"visible_objects", f.visible_objects},
           {"segments", f.segments},
           {"well_segmented_visible", f.well_segmented_visible},
           {"impure_segments", f.impure_segments},
           {"detections", f.detections},
           {"correct", f.correct},
           {"found", f.found},
           {"found_visible", f.found_visible},
           {"recall_visible", ratio(f.found_visible, f.visible_objects, 1.0)},
           {"recall_all", ratio(f.found, f.objects, 1.0)},
           {"precision", ratio(f.correct, f.detections, 1.0)},
           {"ambiguous", f.ambiguous},
           {"confidently_wrong", f.confidently_wrong},
           {"confidently_wrong_share", ratio(f.confidently_wrong, f.detections, 0.0)},
           {"wrong_with_right_alternative", f.wrong_with_right_alternative},
           {"mean_translation_error_m", f.correct ? f.translation_error_sum / f.correct : 0.0},
           {"mean_rotation_error_deg", f.correct ? f.rotation_error_sum / f.correct * 180.0 / M_PI : 0.0},
           {"bop_targets", f.bop_targets},
           {"recall_mssd", recalls(f.mssd_matched, f.bop_targets)},
           {"recall_mspd", recalls(f.mspd_matched, f.bop_targets)},
           {"ar_mssd", mean_recall(f.mssd_matched, f.bop_targets)},
           {"ar_mspd", mean_recall(f.mspd_matched, f.bop_targets)},
           {"ar", 0.5 * (mean_recall(f.mssd_matched, f.bop_targets) + mean_recall(f.mspd_matched, f.bop_targets))},
           {"reused", f.reused},
           {"re_estimated", f.detections - f.reused},
           {"wrong_reuses", f.wrong_reuses},
           {"mean_static_reuse_error_m", f.static_reuses ? f.static_reuse_error_sum / f.static_reuses : 0.0},
           {"timings_s",
            {{"segmentation", f.segmentation_seconds},
             {"reuse", f.reuse_seconds},
             {"descriptors", f.descriptor_seconds},
             {"icp", f.icp_seconds},
             {"verification", f.verification_seconds},
             {"recognition", f.recognition_seconds}}}};
    if (f.frame < 0) return j;
    j["per_object"] = Json::array();
    for (const auto& o : f.object_results)
      j["per_object"].push_back({{"id", o.id},
                                 {"visible_fraction", o.visible_fraction},
                                 {"segment", o.segment},
                                 {"segment_share", o.segment_share},
                                 {"segment_purity", o.segment_purity},
                                 {"detection", o.detection},
                                 {"error_m", o.error}});
    j["per_detection"] = Json::array();
    for (const auto& d : f.detection_results)
      j["per_detection"].push_back({{"segment", d.segment},
                                    {"score", d.score},
                                    {"ambiguous", d.ambiguous},
                                    {"inlier_ratio", d.inlier_ratio},
                                    {"coverage", d.coverage},
                                    {"free_space_violation", d.free_space_violation},
                                    {"pose_sigma_m", d.pose_sigma},
                                    {"reused", d.reused},
                                    {"object", d.object},
                                    {"nearest_object", d.nearest_object},
                                    {"nearest_error_m", d.nearest_error},
                                    {"mssd_m", d.mssd},
                                    {"mspd_px", d.mspd}});
    return j;
  };
  Json j;
  j["format_version"] = 1;
  j["mode"] = e.incremental ? "incremental" : "full";
  j["symmetries"] = e.symmetries;
  j["diameter_m"] = e.diameter;
  j["total"] = frame_json(e.total);
  j["frames"] = Json::array();
  for (const auto& f : e.frames) j["frames"].push_back(frame_json(f));
  internal::write_json_file(j, path);
}

}  // namespace binpick::eval
