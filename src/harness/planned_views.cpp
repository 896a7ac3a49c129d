#include "planned_views.hpp"

#include <algorithm>

#include "binpick/error.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/pipeline/view_planning.hpp"
#include "binpick/planning/reveal_prediction.hpp"

namespace binpick::harness::detail {
namespace {

perception::CvfhCrhIcpEstimator cell_estimator(const pipeline::Cell& cell, int threads) {
  auto views = pipeline::cell_views(cell, threads);
  const double diameter = views.object_diameter();
  return perception::CvfhCrhIcpEstimator(std::move(views), pipeline::estimator_params(cell, diameter, threads));
}

std::vector<Eigen::Vector3f> world_points(const render::DepthFrame& frame, const Pose& T_world_camera) {
  std::vector<Eigen::Vector3f> points;
  points.reserve(frame.points.size());
  const Eigen::Isometry3f T = T_world_camera.cast<float>();
  for (const auto& p : frame.points) points.push_back(T * p);
  return points;
}

}  // namespace

PlannedViews::PlannedViews(const pipeline::Cell& cell, const geometry::ObjectModel& object, int threads)
    : cell_(cell),
      mesh_(object.mesh),
      estimator_(cell_estimator(cell, threads)),
      recognizer_(estimator_, cell.bin, pipeline::recognition_params(cell, estimator_.database())),
      planner_(pipeline::view_planner(cell, threads)),
      map_(cell.bin, cell.occupancy) {}

const Pose& PlannedViews::next_view() {
  if (first_) {
    plan_ = planner_.plan_first_trial();
  } else {
    std::vector<geometry::TriangleMesh> objects;
    for (const auto& o : memory_.objects) objects.push_back(mesh_.transformed(o.detection.T_world_object));
    plan_ = planner_.plan_later_trial(map_, objects);
  }
  if (!plan_.found()) throw InputError(cell_.source.string(), "robot", "no candidate view is reachable and collision-free");
  return chosen();
}

const Pose& PlannedViews::chosen() const { return plan_.candidates[static_cast<std::size_t>(plan_.best)].T_world_camera; }

io::ViewStats PlannedViews::measure(const std::function<render::DepthFrame(const Pose&)>& capture, const render::DepthFrame& taken,
                                    const Pose& T_fixed, bool oracle) const {
  const auto occluded = map_.occluded_cells();
  const auto revealed = [&](const render::DepthFrame& frame, const Pose& T_world_camera) {
    auto after = map_;
    after.insert(world_points(frame, T_world_camera), T_world_camera.translation());
    return after.observed(occluded);
  };
  io::ViewStats stats;
  stats.planned = true;
  stats.occluded_cells = static_cast<int>(occluded.size());
  stats.revealed = revealed(taken, chosen());
  stats.revealed_by_fixed = revealed(capture(T_fixed), T_fixed);
  stats.predicted = static_cast<int>(plan_.candidates[static_cast<std::size_t>(plan_.best)].score);
  if (oracle) {
    std::vector<double> predicted, actual;
    for (std::size_t k = 0; k < plan_.candidates.size(); ++k) {
      const auto& c = plan_.candidates[k];
      if (c.rejection != planning::Rejection::None) continue;
      predicted.push_back(c.score);
      actual.push_back(static_cast<int>(k) == plan_.best ? stats.revealed : revealed(capture(c.T_world_camera), c.T_world_camera));
      stats.candidates.push_back({static_cast<int>(k), static_cast<int>(c.score), static_cast<int>(actual.back()), c.object_cells});
    }
    stats.oracle = static_cast<int>(*std::max_element(actual.begin(), actual.end()));
    stats.rank_correlation = planning::rank_correlation(predicted, actual);
  }
  return stats;
}

void PlannedViews::add(const render::DepthFrame& capture) {
  const Pose& T_world_camera = chosen();
  map_.insert(world_points(capture, T_world_camera), T_world_camera.translation());
  memory_ = recognizer_.recognize(capture.points, T_world_camera, memory_).memory;
  first_ = false;
}

void PlannedViews::picked(const Pose& T_world_object) {
  map_.clear(mesh_.transformed(T_world_object));
  // The detection the robot took: the one nearest to the object, within half its size.
  const double same_object = 0.5 * estimator_.database().object_diameter();
  int nearest = -1;
  double best = same_object;
  for (const auto& o : memory_.objects) {
    const double d = (o.detection.T_world_object.translation() - T_world_object.translation()).norm();
    if (d < best) {
      best = d;
      nearest = o.id;
    }
  }
  if (nearest >= 0) recognizer_.forget(memory_, nearest);
}

}  // namespace binpick::harness::detail
