#include "binpick/pipeline/picker.hpp"

#include <chrono>
#include <cmath>

#include "binpick/error.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/pipeline/view_planning.hpp"

namespace binpick::pipeline {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

planning::OccupancyMapParams occupancy_params(const io::CellConfig& cell) {
  planning::OccupancyMapParams p;
  p.resolution = cell.view_planning.occupancy_resolution;
  return p;
}

perception::CvfhCrhIcpEstimator estimator_for(const io::CellConfig& cell, perception::ViewDatabase views, int threads) {
  const double diameter = views.object_diameter();
  return perception::CvfhCrhIcpEstimator(std::move(views), estimator_params(cell, diameter, threads));
}

}  // namespace

// With a robot in the cell: what the grasp choice and the next view need, built once.
struct RobotSide {
  geometry::ObjectModel object;
  planning::GraspSampler sampler;
  std::vector<planning::Grasp> grasps;
  std::vector<Eigen::Vector3f> model_points;
  planning::ViewPlanner planner;
  planning::GraspSelector selector;
  std::vector<std::string> joint_names;

  RobotSide(const io::CellConfig& cell, std::optional<planning::SweptVolumeDiscriminator> model, int threads)
      : object(io::load_object_model(cell.object, cell.limits)),
        sampler(object.mesh),
        grasps(grasp_set(cell, sampler)),
        model_points(grasp_model_points(object)),
        planner(view_planner(cell, threads)),
        selector(grasp_selector(cell, std::move(model), threads, &planner.robot())) {
    for (const auto& j : planner.robot().robot.joints()) joint_names.push_back(j.name);
  }
};

struct Picker::Impl {
  io::CellConfig cell;
  PickerParams params;
  perception::CvfhCrhIcpEstimator estimator;
  perception::IncrementalRecognizer recognizer;  // refers to `estimator`: Impl never moves
  StepState state;                               // its occupancy bytes only in save()
  planning::OccupancyMap map;
  std::optional<RobotSide> robot;

  Impl(io::CellConfig c, perception::ViewDatabase views, std::optional<planning::SweptVolumeDiscriminator> model, PickerParams p)
      : cell(std::move(c)),
        params(std::move(p)),
        estimator(estimator_for(cell, std::move(views), params.num_threads)),
        recognizer(estimator, cell.bin, recognition_params(cell, estimator.database(), params.segmenter)),
        map(cell.bin, occupancy_params(cell)) {
    if (cell.robot) robot.emplace(cell, std::move(model), params.num_threads);
    reset();
  }

  void reset() {
    state = StepState{};
    state.object_diameter = estimator.database().object_diameter();
    state.model_points = estimator.database().model_points().size();
    state.occupancy_resolution = occupancy_params(cell).resolution;
    map = planning::OccupancyMap(cell.bin, occupancy_params(cell));
  }

  // Paper Sec. 4.3, then Sec. 3: the grasp (or a drag when there is none), then the next view
  // from the map without the object to be picked.
  void plan(PickStepResult& r) const {
    const auto& rec = r.recognition;
    auto t0 = Clock::now();
    std::vector<planning::DetectedObject> detected;
    for (const auto& t : rec.objects) detected.push_back({t.id, t.detection.T_world_object});
    add_wall_grasps(cell, robot->sampler, detected, params.num_threads);
    r.grasp = robot->selector.choose(detected, robot->grasps, robot->model_points, rec.memory.points_world);
    if (!r.grasp->found()) r.drag = robot->selector.plan_drag(detected, robot->model_points, rec.memory.points_world);
    r.selection_seconds = seconds_since(t0);
    t0 = Clock::now();
    planning::OccupancyMap without = map;
    if (r.grasp->found()) {
      const int id = r.grasp->candidates.front().object_id;
      for (const auto& t : rec.objects)
        if (t.id == id) without.clear(robot->object.mesh.transformed(t.detection.T_world_object));
    }
    r.next_view = NextView{robot->planner.plan_later_trial(without), robot->joint_names};
    r.view_seconds = seconds_since(t0);
  }
};

Picker::Picker(io::CellConfig cell, perception::ViewDatabase views, std::optional<planning::SweptVolumeDiscriminator> model,
               PickerParams params)
    : impl_(std::make_unique<Impl>(std::move(cell), std::move(views), std::move(model), std::move(params))) {}

Picker::~Picker() = default;
Picker::Picker(Picker&&) noexcept = default;
Picker& Picker::operator=(Picker&&) noexcept = default;

PickStepResult Picker::step(const std::vector<Eigen::Vector3f>& points_camera, const Pose& T_world_camera,
                            const std::vector<int>& picked) {
  auto& im = *impl_;
  auto memory = im.state.memory;
  for (int id : picked)
    if (!im.recognizer.forget(memory, id))
      throw InputError("parameter", "picked", "holds no object " + std::to_string(id) + " (the ids of the last step's detections)");
  PickStepResult r;
  const auto t0 = Clock::now();
  r.step = im.state.steps;
  r.incremental = im.state.steps > 0;
  r.recognition = im.recognizer.recognize(points_camera, T_world_camera, memory);
  r.T_world_camera = r.recognition.T_world_camera;
  // The capture, in the world from its corrected pose, into the occupancy map.
  std::vector<Eigen::Vector3f> points_world;
  points_world.reserve(points_camera.size());
  const Eigen::Isometry3f T = r.T_world_camera.cast<float>();
  for (const auto& p : points_camera) points_world.push_back(T * p);
  im.map.insert(points_world, r.T_world_camera.translation());
  r.recognition_seconds = seconds_since(t0);
  auto& state = im.state;
  state.steps += 1;
  state.sensor_poses.push_back(r.T_world_camera);
  if (state.sensor_poses.size() > kSensorPoseHistory)
    state.sensor_poses.erase(state.sensor_poses.begin(), state.sensor_poses.end() - kSensorPoseHistory);
  state.memory = r.recognition.memory;
  if (im.robot) im.plan(r);
  return r;
}

StepState Picker::state() const {
  StepState s = impl_->state;
  s.occupancy = impl_->map.to_bytes();
  return s;
}

void Picker::save(const std::filesystem::path& dir) const { save_step_state(state(), dir); }

void Picker::load(const std::filesystem::path& dir) {
  auto loaded = load_step_state(dir);
  if (!loaded) {
    reset();
    return;
  }
  const auto& im = *impl_;
  const auto& db = im.estimator.database();
  if (std::abs(loaded->object_diameter - db.object_diameter()) > 1e-9 || loaded->model_points != db.model_points().size())
    throw InputError(step_state_path(dir).string(), "object",
                     "the state was made with another view database (object diameter " +
                         std::to_string(loaded->object_diameter) + " m); start over with --reset");
  const double resolution = im.state.occupancy_resolution;
  if (loaded->occupancy_resolution > 0 && std::abs(loaded->occupancy_resolution - resolution) > 1e-9)
    throw InputError(step_state_path(dir).string(), "occupancy",
                     "the state's occupancy map has " + std::to_string(loaded->occupancy_resolution) +
                         " m cells, the cell asks for " + std::to_string(resolution) + "; start over with --reset");
  auto map = loaded->occupancy.empty() ? planning::OccupancyMap(im.cell.bin, occupancy_params(im.cell))
                                       : planning::OccupancyMap::from_bytes(im.cell.bin, occupancy_params(im.cell), loaded->occupancy);
  loaded->occupancy.clear();
  loaded->occupancy_resolution = resolution;
  impl_->state = std::move(*loaded);
  impl_->map = std::move(map);
}

void Picker::reset() { impl_->reset(); }

void Picker::save_picture(const PickStepResult& result, const std::filesystem::path& path) const {
  save_step_picture(result, impl_->cell.bin, impl_->estimator.database().model_points(), path);
}

int Picker::steps() const { return impl_->state.steps; }
const planning::OccupancyMap& Picker::occupancy() const { return impl_->map; }
const io::CellConfig& Picker::cell() const { return impl_->cell; }
const perception::IncrementalRecognizer& Picker::recognizer() const { return impl_->recognizer; }

}  // namespace binpick::pipeline
