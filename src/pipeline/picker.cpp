#include "binpick/pipeline/picker.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "binpick/error.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/rigid_transform.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/pipeline/view_planning.hpp"
#include "failure_sites.hpp"

namespace binpick::pipeline {
namespace {

using Clock = std::chrono::steady_clock;

constexpr double kDragMoved = 0.01;  // [m] a drag that moved its object less did not free it

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

perception::CvfhCrhIcpEstimator estimator_for(const Cell& cell, perception::ViewDatabase views, int threads) {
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

  RobotSide(const Cell& cell, std::optional<planning::SweptVolumeDiscriminator> model, int threads)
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
  Cell cell;
  PickerParams params;
  perception::CvfhCrhIcpEstimator estimator;
  perception::IncrementalRecognizer recognizer;  // refers to `estimator`: Impl never moves
  StepState state;                               // its occupancy bytes only in save()
  planning::OccupancyMap map;
  std::optional<RobotSide> robot;
  // Failed picks where objects lie (state.picks.failure_sites while it is saved or loaded).
  detail::FailureSites sites;
  geometry::ObjectIdentity object;  // the cell's object
  std::vector<std::string> warnings;  // what loading the object and the estimator noticed, told at every step

  Impl(Cell c, perception::ViewDatabase views, std::optional<planning::SweptVolumeDiscriminator> model, PickerParams p)
      : cell(std::move(c)),
        params(std::move(p)),
        estimator(estimator_for(cell, std::move(views), params.num_threads)),
        recognizer(estimator, cell.bin, recognition_params(cell, estimator.database(), params.segmenter)),
        map(cell.bin, cell.occupancy),
        sites(estimator.database().object_diameter()) {
    if (cell.robot) robot.emplace(cell, std::move(model), params.num_threads);
    const geometry::ObjectModel part = robot ? robot->object : io::load_object_model(cell.object, cell.limits);
    object = geometry::identity_of(part);
    warnings = part.warnings;
    warnings.insert(warnings.end(), estimator.warnings().begin(), estimator.warnings().end());
    const auto& views_of = estimator.database().object();
    if (views_of.known() && views_of.hash != object.hash)
      throw InputError(cell.source.string(), "object",
                       "is " + object.describe() + ", but the view database was rendered from " + views_of.describe() +
                           ": render the cell's (binpick views, pipeline::cell_views)");
    reset();
  }

  void reset() {
    state = StepState{};
    state.object_diameter = estimator.database().object_diameter();
    state.model_points = estimator.database().model_points().size();
    state.object = object;
    state.T_world_bin = cell.bin.T_world_bin;
    state.bin_size = cell.bin.inner_size;
    state.occupancy_resolution = cell.occupancy.resolution;
    map = planning::OccupancyMap(cell.bin, cell.occupancy);
    forget_failures();
  }

  void forget_failures() {
    sites = detail::FailureSites(estimator.database().object_diameter());
    state.picks = PickMemory{};
  }

  // report_pick() and report_last_pick(): what the try of a grasp on an object did.
  void report(int object_id, int grasp, const Pose& T_world_object, bool held) {
    const Vec3 where = T_world_object.translation();
    state.picks.stuck.clear();
    state.picks.last_grasp = -1;
    state.picks.last_taken = -1;
    if (held) {
      map.clear(robot_side().object.mesh.transformed(T_world_object));  // the next plan looks where it was
      recognizer.forget(state.memory, object_id);
      state.picks.last_taken = object_id;
      sites.held(where);
    } else {
      state.picks.failed.emplace_back(object_id, grasp);
      sites.failed(where);
    }
  }

  const RobotSide& robot_side() const {
    if (!robot) throw InputError(cell.source.string(), "robot", "the cell has no robot block: no grasp or view to plan");
    return *robot;
  }

  // The next view's scene model: the remembered objects' meshes, but the one `without`.
  std::vector<geometry::TriangleMesh> object_meshes(int without = -1) const {
    std::vector<geometry::TriangleMesh> meshes;
    for (const auto& o : state.memory.objects)
      if (o.id != without) meshes.push_back(robot_side().object.mesh.transformed(o.detection.T_world_object));
    return meshes;
  }

  const perception::TrackedObject& detected(const PickStepResult& r, int id) const {
    for (const auto& o : r.recognition.objects)
      if (o.id == id) return o;
    throw InputError("parameter", "object_id", "the step detected no object " + std::to_string(id));
  }
};

Picker::Picker(Cell cell, perception::ViewDatabase views, std::optional<planning::SweptVolumeDiscriminator> model,
               PickerParams params)
    : impl_(std::make_unique<Impl>(std::move(cell), std::move(views), std::move(model), std::move(params))) {}

Picker::~Picker() = default;
Picker::Picker(Picker&&) noexcept = default;
Picker& Picker::operator=(Picker&&) noexcept = default;

PickStepResult Picker::step(const std::vector<Eigen::Vector3f>& points_camera, const Pose& T_world_camera,
                            const std::vector<int>& picked) {
  const auto start = Clock::now();
  PickStepResult r;
  recognize(r, points_camera, T_world_camera, picked);
  const auto& im = *impl_;
  if (!im.robot) {
    r.total_seconds = seconds_since(start);
    return r;
  }
  // Paper Sec. 4.3, then Sec. 3: the grasp (or a drag when there is none), then the next view
  // from the map without the object to be picked.
  choose_grasp(r);
  if (!r.grasp->found()) plan_drag(r);
  const auto t0 = Clock::now();
  planning::OccupancyMap without = im.map;
  const int target = r.grasp->found() ? r.grasp->candidates.front().object_id : -1;
  if (target >= 0) without.clear(im.robot->object.mesh.transformed(im.detected(r, target).detection.T_world_object));
  r.next_view = NextView{im.robot->planner.plan_later_trial(without, im.object_meshes(target))};
  r.view_seconds += seconds_since(t0);
  r.total_seconds = seconds_since(start);
  return r;
}

void Picker::recognize(PickStepResult& r, const std::vector<Eigen::Vector3f>& points_camera, const Pose& T_world_camera,
                       const std::vector<int>& picked, bool fresh) {
  auto& im = *impl_;
  check_capture_units(points_camera, "parameter", "points_camera");
  double deviation = 0;
  const Pose T_world_camera_given = rigid_transform(T_world_camera.matrix(), "parameter", "T_world_camera", &deviation);
  auto memory = fresh ? perception::RecognitionMemory{} : im.state.memory;
  for (int id : picked)
    if (!im.recognizer.forget(memory, id) && id != im.state.picks.last_taken)  // (told held: forgotten already)
      throw InputError("parameter", "picked", "holds no object " + std::to_string(id) + " (the ids of the last step's detections)");
  r.warnings = im.warnings;
  if (im.robot) r.joint_names = im.robot->joint_names;
  if (deviation > 1e-12) {
    char text[160];
    std::snprintf(text, sizeof text, "T_world_camera: re-orthonormalized (its rotation was %.1e from orthonormal)", deviation);
    r.warnings.push_back(text);
  }
  const auto& intrinsics = im.cell.sensor.camera.intrinsics;
  const auto pixels = static_cast<std::size_t>(intrinsics.width) * static_cast<std::size_t>(intrinsics.height);
  if (points_camera.size() != pixels)
    r.warnings.push_back("points_camera: " + std::to_string(points_camera.size()) + " points, the cell's sensor gives " +
                         std::to_string(intrinsics.width) + " x " + std::to_string(intrinsics.height) + " = " +
                         std::to_string(pixels) + " (another sensor's capture, or not organized)");
  r.points_in_bin = 0;
  for (const auto& p : points_camera)
    r.points_in_bin += p.allFinite() && im.cell.bin.contains(T_world_camera_given * p.cast<double>(), 0.01);
  if (r.points_in_bin == 0)
    r.warnings.push_back("points_camera: no point lies in the bin (seen from T_world_camera): check the camera pose and bin.pose");
  const auto t0 = Clock::now();
  r.step = im.state.steps;
  r.incremental = !fresh && im.state.steps > 0;
  r.recognition = im.recognizer.recognize(points_camera, T_world_camera_given, memory);
  r.T_world_camera = r.recognition.T_world_camera;
  r.recognition_seconds += seconds_since(t0);
  // The capture, in the world from its corrected pose, into the occupancy map.
  const auto t_map = Clock::now();
  std::vector<Eigen::Vector3f> points_world;
  points_world.reserve(points_camera.size());
  const Eigen::Isometry3f T = r.T_world_camera.cast<float>();
  for (const auto& p : points_camera) points_world.push_back(T * p);
  im.map.insert(points_world, r.T_world_camera.translation());
  r.map_seconds += seconds_since(t_map);
  auto& state = im.state;
  if (!fresh) state.steps += 1;
  state.picks.last_taken = -1;
  state.sensor_poses.push_back(r.T_world_camera);
  if (state.sensor_poses.size() > kSensorPoseHistory)
    state.sensor_poses.erase(state.sensor_poses.begin(), state.sensor_poses.end() - kSensorPoseHistory);
  state.memory = r.recognition.memory;
}

void Picker::choose_grasp(PickStepResult& r) {
  auto& im = *impl_;
  const auto& robot = im.robot_side();
  const auto t0 = Clock::now();
  const auto& objects = r.recognition.objects;
  std::vector<planning::DetectedObject> detected;
  r.given_up = 0;
  for (const auto& o : objects) {
    if (im.sites.picks(o.detection.T_world_object.translation()) >= 3) {
      ++r.given_up;
      continue;
    }
    detected.push_back({o.id, o.detection.T_world_object, {}, o.detection.alternatives});
  }
  add_wall_grasps(im.cell, robot.sampler, detected, im.params.num_threads);
  // A failed grasp is not retried on an object that kept its id (its pose was reused).
  auto& failed = im.state.picks.failed;
  failed.erase(std::remove_if(failed.begin(), failed.end(),
                                 [&](const auto& f) {
                                   return std::none_of(objects.begin(), objects.end(),
                                                       [&](const auto& o) { return o.id == f.first && o.reused; });
                                 }),
              failed.end());
  r.grasp = robot.selector.choose(detected, robot.grasps, robot.model_points, r.recognition.memory.points_world, failed);
  auto& picks = im.state.picks;
  picks.last_grasp = -1;
  if (r.grasp->found()) {
    const auto& best = r.grasp->candidates.front();
    picks.last_object = best.object_id;
    picks.last_grasp = best.grasp;
    picks.last_T_world_object = im.detected(r, best.object_id).detection.T_world_object;
  }
  r.selection_seconds += seconds_since(t0);
}

void Picker::plan_drag(PickStepResult& r) {
  const auto& im = *impl_;
  const auto& robot = im.robot_side();
  const auto t0 = Clock::now();
  const double same_object = 0.5 * im.estimator.database().object_diameter();
  std::vector<planning::DetectedObject> detected;
  int unmoved = 0;
  for (const auto& o : r.recognition.objects) {
    const Vec3 p = o.detection.T_world_object.translation();
    if (std::none_of(im.state.picks.stuck.begin(), im.state.picks.stuck.end(), [&](const Vec3& q) { return (q - p).norm() < same_object; }))
      detected.emplace_back(o.id, o.detection.T_world_object);
    else
      ++unmoved;
  }
  r.drag = robot.selector.plan_drag(detected, robot.model_points, r.recognition.memory.points_world);
  if (!r.drag->found() && unmoved > 0)
    r.drag->reason += (r.drag->reason.empty() ? "" : "; ") + std::to_string(unmoved) +
                      " object(s) not tried: a drag since the last pick left them in place";
  r.drag_seconds += seconds_since(t0);
}

bool Picker::review_due(const PickStepResult& r) {
  for (const auto& o : r.recognition.objects)
    if (impl_->sites.review(o.detection.T_world_object.translation())) return true;
  return false;
}

planning::ViewPlan Picker::plan_first_view() const { return impl_->robot_side().planner.plan_first_trial(); }

planning::ViewPlan Picker::plan_later_view() const {
  return impl_->robot_side().planner.plan_later_trial(impl_->map, impl_->object_meshes());
}

void Picker::report_pick(const PickStepResult& r, bool held) {
  auto& im = *impl_;
  if (!r.grasp || !r.grasp->found()) throw InputError("parameter", "grasp", "the step chose no grasp to report on");
  const auto& best = r.grasp->candidates.front();
  const auto& picks = im.state.picks;
  if (picks.last_grasp < 0)
    throw InputError("parameter", "grasp", "the last step's pick was reported already (or that step chose no grasp)");
  if (best.object_id != picks.last_object || best.grasp != picks.last_grasp)
    throw InputError("parameter", "grasp",
                     "this result's grasp (object " + std::to_string(best.object_id) + ", grasp " + std::to_string(best.grasp) +
                         ") is not the last step's (object " + std::to_string(picks.last_object) + ", grasp " +
                         std::to_string(picks.last_grasp) + "): a pick is reported before the next step");
  im.report(best.object_id, best.grasp, im.detected(r, best.object_id).detection.T_world_object, held);
}

void Picker::report_last_pick(bool held) {
  auto& im = *impl_;
  const auto& picks = im.state.picks;
  if (picks.last_grasp < 0)
    throw InputError("parameter", "last_pick", "the last step chose no grasp (or its pick was reported already)");
  im.report(picks.last_object, picks.last_grasp, picks.last_T_world_object, held);
}

void Picker::report_drag(const PickStepResult& r, double moved) {
  auto& im = *impl_;
  if (!r.drag || !r.drag->found()) throw InputError("parameter", "drag", "the step planned no drag to report on");
  if (moved < kDragMoved) im.state.picks.stuck.push_back(im.detected(r, r.drag->object_id).detection.T_world_object.translation());
}

StepState Picker::state() const {
  StepState s = impl_->state;
  s.occupancy = impl_->map.to_bytes();
  s.picks.failure_sites = impl_->sites.sites();
  return s;
}

void Picker::save(const std::filesystem::path& dir) const { save_step_state(state(), dir); }

void Picker::load(const std::filesystem::path& dir, bool must_exist) {
  auto loaded = load_step_state(dir);
  if (!loaded && must_exist)
    throw InputError(step_state_path(dir).string(), "", "not found: no step was saved in " + dir.string() + " (a first step makes one)");
  if (!loaded) {
    reset();
    return;
  }
  const auto& im = *impl_;
  const auto& db = im.estimator.database();
  if (loaded->object.hash != im.object.hash)
    throw InputError(step_state_path(dir).string(), "object",
                     "the state was made for " + loaded->object.describe() + ", the cell's object is " + im.object.describe() +
                         "; start over with --reset");
  const Pose& T_bin = im.cell.bin.T_world_bin;
  if ((loaded->T_world_bin.translation() - T_bin.translation()).norm() > 1e-3 ||
      Eigen::AngleAxisd(loaded->T_world_bin.linear().transpose() * T_bin.linear()).angle() > 1e-3 ||
      (loaded->bin_size - im.cell.bin.inner_size).cwiseAbs().maxCoeff() > 1e-3)
    throw InputError(step_state_path(dir).string(), "bin",
                     "the state was made in another bin (its merged cloud and map lie in that one) than the cell's " +
                         im.cell.source.string() + "; start over with --reset");
  if (std::abs(loaded->object_diameter - db.object_diameter()) > 1e-9 || loaded->model_points != db.model_points().size())
    throw InputError(step_state_path(dir).string(), "object",
                     "the state was made with another view database (object diameter " +
                         std::to_string(loaded->object_diameter) + " m); start over with --reset");
  const double resolution = im.state.occupancy_resolution;
  if (loaded->occupancy_resolution > 0 && std::abs(loaded->occupancy_resolution - resolution) > 1e-9)
    throw InputError(step_state_path(dir).string(), "occupancy",
                     "the state's occupancy map has " + std::to_string(loaded->occupancy_resolution) +
                         " m cells, the cell asks for " + std::to_string(resolution) + "; start over with --reset");
  auto map = loaded->occupancy.empty() ? planning::OccupancyMap(im.cell.bin, im.cell.occupancy)
                                       : planning::OccupancyMap::from_bytes(im.cell.bin, im.cell.occupancy, loaded->occupancy);
  loaded->occupancy.clear();
  loaded->occupancy_resolution = resolution;
  impl_->sites = detail::FailureSites(db.object_diameter(), std::move(loaded->picks.failure_sites));
  loaded->picks.failure_sites.clear();
  impl_->state = std::move(*loaded);
  impl_->map = std::move(map);
}

void Picker::reset() { impl_->reset(); }

void Picker::save_picture(const PickStepResult& result, const std::filesystem::path& path) const {
  const auto& cell = impl_->cell;
  StepPictureParams params;
  params.width = cell.sensor.camera.intrinsics.width;
  params.height = cell.sensor.camera.intrinsics.height;
  params.gripper = cell.gripper.geometry;
  save_step_picture(result, cell.bin, impl_->estimator.database().model_points(), path, params);
}

int Picker::steps() const { return impl_->state.steps; }
const planning::OccupancyMap& Picker::occupancy() const { return impl_->map; }
const Cell& Picker::cell() const { return impl_->cell; }
const perception::IncrementalRecognizer& Picker::recognizer() const { return impl_->recognizer; }

}  // namespace binpick::pipeline
