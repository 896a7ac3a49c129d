#include "binpick/harness/picking.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include <unistd.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "binpick/detail/parallel.hpp"
#include "binpick/error.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/pipeline/picker.hpp"
#include "binpick/render/depth_camera.hpp"
#include "binpick/sim/bin_physics.hpp"
#include "binpick/sim/cell_scene.hpp"
#include "internal/json.hpp"
#include "internal/random.hpp"

namespace binpick::harness {

using sim::BinPhysics;
using sim::ObjectState;
namespace {


using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The process's resident memory now (/proc/self/statm) and at its peak (VmHWM); 0 elsewhere.
std::uint64_t resident_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::uint64_t size = 0, resident = 0;
  statm >> size >> resident;
  return resident * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE));
}

std::uint64_t peak_resident_bytes() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.compare(0, 6, "VmHWM:") == 0) return std::stoull(line.substr(6)) * 1024;  // "VmHWM:  1234 kB"
  return 0;
}

std::uint64_t heap_bytes() {
#if defined(__GLIBC__)
  const struct mallinfo2 m = ::mallinfo2();  // every arena
  return m.uordblks + m.hblkhd;              // in use from the heap, plus mmapped blocks
#else
  return 0;
#endif
}

render::DepthCamera make_camera(const pipeline::Cell& cell, bool noise, int threads) {
  geometry::DepthCameraParams p = cell.sensor.camera;
  p.num_threads = threads;
  if (!noise) p.noise.enabled = false;
  return render::DepthCamera(p);
}

std::vector<Eigen::Vector3f> to_world(const std::vector<Eigen::Vector3f>& points_camera, const Pose& T_world_camera) {
  std::vector<Eigen::Vector3f> out;
  out.reserve(points_camera.size());
  const Eigen::Isometry3f T = T_world_camera.cast<float>();
  for (const auto& p : points_camera)
    if (p.allFinite()) out.push_back(T * p);
  return out;
}

std::vector<planning::DetectedObject> true_objects(const BinPhysics& physics) {
  std::vector<planning::DetectedObject> out;
  for (const auto& o : physics.objects()) out.push_back({o.id, o.T_world_object});
  return out;
}

// The simulated object nearest to a point (world frame).
int object_nearest(const BinPhysics& physics, const std::vector<Eigen::Vector3f>& model_points, const Vec3& grip) {
  int best = -1;
  double best_d = 1e18;
  for (const auto& o : physics.objects())
    for (const auto& p : model_points) {
      const double d = (o.T_world_object * p.cast<double>() - grip).squaredNorm();
      if (d < best_d) best_d = d, best = o.id;
    }
  return best;
}

// From the object's nearest model point to the nearest inner wall of the bin.
double wall_distance(const geometry::Bin& bin, const std::vector<Eigen::Vector3f>& model_points, const Pose& T_world_object) {
  const Pose T_bin_object = bin.T_world_bin.inverse() * T_world_object;
  double d = 1e18;
  for (const auto& p : model_points) {
    const auto gaps = bin.wall_gaps(T_bin_object * p.cast<double>());
    d = std::min(d, *std::min_element(gaps.begin(), gaps.end()));
  }
  return d;
}

}  // namespace

namespace {

// What the trials of one pile need and do not share with other threads.
struct TrialCell {
  TrialCell(const pipeline::Cell& cell, const geometry::ObjectModel& object, bool noise)
      : physics(cell.bin, cell.table, object, sim::physics_params(cell)),
        camera(make_camera(cell, noise, 1)),
        selector(pipeline::grasp_selector(cell, std::nullopt, 1)) {}
  BinPhysics physics;
  render::DepthCamera camera;
  planning::GraspSelector selector;
};

struct PileTrials {
  std::vector<planning::TrainingSample> samples;
  int held = 0;
};

// The trials of pile `pile` (at most `limit`): its drop, noise and grasp draws come from its
// own seed, so they are the same whichever thread runs it and whatever ran before.
PileTrials pile_trials(const pipeline::Cell& cell, const GraspTrialParams& params, const geometry::ObjectModel& object,
                       const planning::GraspSampler& sampler, const std::vector<planning::Grasp>& grasps, const std::vector<Eigen::Vector3f>& model_points,
                       TrialCell& own, int pile, int limit) {
  const std::uint64_t pile_seed = internal::Rng(params.seed, static_cast<std::uint64_t>(pile) + 1).next();
  BinPhysics& physics = own.physics;
  physics.drop(params.count, pile_seed);
  internal::Rng rng(pile_seed, 7);
  PileTrials out;
  // A failed grasp is not drawn again while its object has not moved (it would fail again).
  struct Failure {
    int object_id, grasp;
    Pose T_world_object;
  };
  std::vector<Failure> failed;
  for (int trial = 0; trial < limit && !physics.objects().empty(); ++trial) {
    auto objects = true_objects(physics);
    pipeline::add_wall_grasps(cell, sampler, objects);
    const auto failed_before = [&](const planning::GraspCandidate& c) {
      return std::any_of(failed.begin(), failed.end(), [&](const Failure& f) {
        if (f.object_id != c.object_id || f.grasp != c.grasp) return false;
        const auto o = std::find_if(objects.begin(), objects.end(), [&](const auto& d) { return d.id == f.object_id; });
        return o != objects.end() && (o->T_world_object.translation() - f.T_world_object.translation()).norm() < 0.002 &&
               Eigen::AngleAxisd(o->T_world_object.linear().transpose() * f.T_world_object.linear()).angle() < 2 * M_PI / 180;
      });
    };
    const auto depth = own.camera.render(sim::cell_scene(cell, object.mesh, physics.objects()), cell.sensor.T_world_camera,
                                         internal::Rng(pile_seed, static_cast<std::uint64_t>(trial) + 1).next());
    const auto scene = pipeline::grasp_scene(to_world(depth.points, cell.sensor.T_world_camera), cell);
    auto candidates = own.selector.candidates(objects, grasps, model_points, scene);
    std::vector<std::size_t> open;
    for (std::size_t i = 0; i < candidates.size(); ++i)
      if (candidates[i].rejection == planning::GraspRejection::None && !failed_before(candidates[i])) open.push_back(i);
    for (std::size_t i = open.size(); i > 1; --i) std::swap(open[i - 1], open[rng.next() % i]);
    const planning::GraspCandidate* chosen = nullptr;
    for (std::size_t i : open)
      if (own.selector.check_robot(candidates[i])) {
        chosen = &candidates[i];
        break;
      }
    if (!chosen) break;  // nothing feasible in this pile
    const auto result = physics.grasp(chosen->object_id, chosen->T_world_tool, chosen->opening);
    planning::TrainingSample sample;
    sample.feature = chosen->feature.values;
    sample.success = result.held;
    char provenance[160];
    std::snprintf(provenance, sizeof(provenance), "sim seed %llu pile %d trial %d object %d grasp %d",
                  static_cast<unsigned long long>(params.seed), pile, trial, chosen->object_id, chosen->grasp);
    sample.provenance = provenance;
    sample.group = "sim seed " + std::to_string(params.seed) + " pile " + std::to_string(pile);
    sample.part = object.name;
    out.samples.push_back(std::move(sample));
    if (!result.held) {
      const auto now = physics.objects();  // where the trial left it
      const auto o = std::find_if(now.begin(), now.end(), [&](const auto& d) { return d.id == chosen->object_id; });
      if (o != now.end()) failed.push_back({chosen->object_id, chosen->grasp, o->T_world_object});
    }
    out.held += result.held;
  }
  return out;
}

}  // namespace

std::vector<planning::TrainingSample> collect_grasp_trials(const pipeline::Cell& cell, const GraspTrialParams& params,
                                                           const std::function<void(const planning::TrainingSample&)>& on_trial) {
  if (params.trials < 1 || params.count < 1 || params.max_trials_per_pile < 0)
    throw InputError("parameter", "trials", "trials and count must be >= 1, max_trials_per_pile >= 0");
  if (params.piles < 0 || params.shards < 1 || params.shard < 0 || params.shard >= params.shards || (params.shards > 1 && params.piles == 0) ||
      (params.piles > 0 && params.shard >= params.piles))
    throw InputError("parameter", "shard", "needs piles >= 1 and 0 <= shard < min(shards, piles), got shard " + std::to_string(params.shard) + " of " +
                                               std::to_string(params.shards) + " over " + std::to_string(params.piles) + " piles");
  const bool all_of_piles = params.piles > 0;
  const auto pile_of = [&](int k) { return params.shard + k * params.shards; };  // this shard's k-th pile
  const auto done = [&](int k, std::size_t collected) {
    return all_of_piles ? pile_of(k) >= params.piles : static_cast<int>(collected) >= params.trials;
  };
  const auto object = io::load_object_model(cell.object, cell.limits);
  const planning::GraspSampler sampler(object.mesh);
  const auto grasps = pipeline::grasp_set(cell, sampler);
  const auto model_points = pipeline::grasp_model_points(object);
  const int per_pile = params.max_trials_per_pile > 0 ? params.max_trials_per_pile : 2 * params.count;
  // Piles run in parallel, one per thread, each in a cell of its own; they are taken in pile
  // order, and the last batch's surplus is dropped, so the trials are the same for any thread count.
  const int workers = binpick::detail::resolve_threads(params.num_threads);
  std::vector<std::unique_ptr<TrialCell>> cells(static_cast<std::size_t>(workers));
  std::vector<planning::TrainingSample> samples;
  for (int first = 0; !done(first, samples.size()); first += workers) {
    std::vector<PileTrials> batch(static_cast<std::size_t>(workers));
    binpick::detail::parallel_for(workers, workers, [&](int w) {
      if (all_of_piles && done(first + w, 0)) return;
      auto& own = cells[static_cast<std::size_t>(w)];
      if (!own) own = std::make_unique<TrialCell>(cell, object, params.noise);
      batch[static_cast<std::size_t>(w)] = pile_trials(cell, params, object, sampler, grasps, model_points, *own, pile_of(first + w), per_pile);
    });
    for (int w = 0; w < workers && !done(first + w, samples.size()); ++w) {
      const int pile = pile_of(first + w);
      auto& trials = batch[static_cast<std::size_t>(w)].samples;
      const std::size_t tried = trials.size();
      if (!all_of_piles) trials.resize(std::min(tried, static_cast<std::size_t>(params.trials) - samples.size()));
      for (auto& sample : trials) {
        if (on_trial) on_trial(sample);
        samples.push_back(std::move(sample));
      }
      if (params.progress) {
        const std::string of = all_of_piles ? "" : " of " + std::to_string(params.trials);
        char line[160];
        std::snprintf(line, sizeof(line), "pile %d: %zu trials, %d held; %zu%s trials collected", pile, tried,
                      batch[static_cast<std::size_t>(w)].held, samples.size(), of.c_str());
        params.progress(line);
      }
      if (tried == 0 && pile > 10 * params.trials)
        throw InputError(cell.source.string(), "robot", "no grasp is feasible in any pile: check the robot placement and the grasps");
    }
  }
  if (samples.empty())
    throw InputError(cell.source.string(), "robot", "no grasp was feasible in these piles: check the robot placement and the grasps");
  return samples;
}

double PickingRunResult::vision_planning_seconds_per_pick() const {
  double sum = 0;
  for (const auto& s : steps)
    if (s.object_id >= 0) sum += s.view_seconds + s.recognition_seconds + s.selection_seconds;
  return picks > 0 ? sum / picks : 0.0;
}

namespace {

// The closed loop over the piles: the cell, the Picker, the simulated sensor, and the first
// trial's plan (the views to look again from).
struct ClosedLoop {
  const pipeline::Cell& cell;
  const PickingRunParams& params;
  const geometry::ObjectModel& object;
  const std::vector<Eigen::Vector3f>& model_points;
  pipeline::Picker& picker;
  const render::DepthCamera& camera;
  planning::ViewPlan first;                           // the first trial's plan (planned views)
  double same_object = 0;                            // [m] a detection this near an object saw it
  Pose T_look_again = cell.sensor.T_world_camera;    // when nothing is pickable: the first trial's view

  bool in_bin(const ObjectState& o) const { return cell.bin.contains(o.T_world_object.translation()); }
  int in_bin_count(const BinPhysics& physics) const {
    const auto& objects = physics.objects();
    return static_cast<int>(std::count_if(objects.begin(), objects.end(), [&](const ObjectState& o) { return in_bin(o); }));
  }

  // The view to see a failing object again from: with planned views, the kept candidate other
  // than the current view that sees the most bin bottom; else the one view the cell has.
  Pose other_view(const Pose& T_current) const {
    const planning::ViewCandidate* other = nullptr;
    for (const auto& c : first.candidates)
      if (c.rejection == planning::Rejection::None && !c.T_world_camera.isApprox(T_current) && (!other || c.score > other->score)) other = &c;
    return other ? other->T_world_camera : T_current;
  }

  Pose view_for(int step) {
    if (!params.planned_views) return cell.sensor.T_world_camera;
    if (step == 0) return T_look_again;
    const auto plan = picker.plan_later_view();
    return plan.candidates[static_cast<std::size_t>(plan.best)].T_world_camera;
  }

  // Recognition and the grasp choice, with the fallbacks: an object where two picks failed is
  // seen again from another view before its last try; with nothing pickable, one more look
  // from the first trial's view, recognized in full.
  template <class Capture>
  pipeline::PickStepResult recognize_and_choose(const Capture& capture, const Pose& T_world_camera, PickingStep& s) {
    pipeline::PickStepResult r;
    picker.recognize(r, capture(T_world_camera, 0), T_world_camera);
    if (picker.review_due(r)) {
      const Pose T_other_view = other_view(T_world_camera);
      picker.recognize(r, capture(T_other_view, 2), T_other_view, {}, true);
      s.fallbacks.push_back("re-view failing object");
    }
    picker.choose_grasp(r);
    if (!r.grasp->found()) {
      picker.recognize(r, capture(T_look_again, 1), T_look_again, {}, true);
      s.fallbacks.push_back("look again");
      picker.choose_grasp(r);
    }
    s.recognition_seconds = r.recognition_seconds + r.map_seconds;
    s.given_up = r.given_up;
    s.detections = static_cast<int>(r.recognition.objects.size());
    for (const auto& c : r.grasp->candidates) {
      if (c.rejection != planning::GraspRejection::None) ++s.rejected[planning::to_string(c.rejection)];
      for (const auto& [a, b] : c.collision_pairs) ++s.collisions[a + " / " + b];
    }
    return r;
  }

  // Nothing pickable: a part against the walls is dragged off them, to be seen again.
  // Whether a drag was found.
  bool drag(BinPhysics& physics, pipeline::PickStepResult& r, int pile, int step, PickingStep& s) {
    picker.plan_drag(r);
    s.selection_seconds = r.selection_seconds + r.drag_seconds;
    const auto& drag = *r.drag;
    s.no_drag = drag.reason;
    if (!drag.found()) return false;
    s.dragged_id = drag.object_id;
    s.true_id = object_nearest(physics, model_points, drag.T_world_tool_path.front().translation());
    const auto t0 = Clock::now();
    s.dragged = physics.push(s.true_id, drag.T_world_tool_path).moved;
    s.trial_seconds = seconds_since(t0);
    s.fallbacks.push_back("drag off the wall");
    picker.report_drag(r, s.dragged);
    if (params.progress) {
      char line[200];
      std::snprintf(line, sizeof(line), "pile %d step %d: %d detections, nothing pickable: object %d dragged %.0f mm off the wall",
                    pile, step, s.detections, s.dragged_id, s.dragged * 1000);
      params.progress(line);
    }
    return true;
  }

  // The chosen grasp, tried in the simulated cell on the object the fingers close on (the one
  // nearest to the point between them).
  void pick(BinPhysics& physics, pipeline::PickStepResult& r, int pile, int step, PickingStep& s, PickingRunResult& run) {
    s.selection_seconds = r.selection_seconds;
    const auto& best = r.grasp->candidates.front();
    s.object_id = best.object_id;
    s.grasp = best.grasp;
    s.probability = best.probability;
    s.true_id = object_nearest(physics, model_points, best.T_world_tool * Vec3(0, 0, -std::min(0.012, cell.gripper.geometry.finger_length / 2)));
    const auto t0 = Clock::now();
    const auto result = physics.grasp(s.true_id, best.T_world_tool, best.opening);
    s.trial_seconds = seconds_since(t0);
    s.held = result.held;
    s.touched = result.touched;
    ++run.picks;
    run.successes += result.held;
    picker.report_pick(r, result.held);
    if (params.progress) {
      char line[200];
      std::snprintf(line, sizeof(line), "pile %d step %d: %d detections, object %d grasp %d (p %.2f) %s; %d left", pile, step,
                    s.detections, s.object_id, s.grasp, s.probability, s.held ? "held" : "FAILED", in_bin_count(physics));
      params.progress(line);
    }
  }

  // One step: the view, the capture, recognition and the grasp, then the pick or a drag.
  // Whether the pile's loop goes on.
  bool run_step(BinPhysics& physics, int pile, int step, std::uint64_t seed, PickingRunResult& run, std::vector<Vec3>& last_seen) {
    PickingStep s;
    s.pile = pile;
    const auto t0 = Clock::now();
    const Pose T_world_camera = view_for(step);
    s.view_seconds = seconds_since(t0);
    // The simulated capture stands for the sensor: its rendering is not timed as vision.
    const auto capture = [&](const Pose& T_view, std::uint64_t stream) {
      return camera.render(sim::cell_scene(cell, object.mesh, physics.objects()), T_view,
                           internal::Rng(seed, static_cast<std::uint64_t>(step) + 1).next() + stream).points;
    };
    pipeline::PickStepResult r = recognize_and_choose(capture, T_world_camera, s);
    last_seen.clear();
    for (const auto& o : r.recognition.objects) last_seen.push_back(o.detection.T_world_object.translation());
    const bool picked = r.grasp->found();
    const bool goes_on = picked || drag(physics, r, pile, step, s);
    if (picked) pick(physics, r, pile, step, s, run);
    s.resident_bytes = resident_bytes();
    s.heap_bytes = heap_bytes();
    run.steps.push_back(s);
    if (!goes_on) run.stop = "nothing pickable";
    return goes_on;
  }

  // A pile dropped (or placed) and picked until the bin is empty, nothing is pickable or the
  // step limit; what is left, where.
  void run_pile(int pile, PickingRunResult& run) {
    const std::uint64_t seed = params.seed + static_cast<std::uint64_t>(pile);
    picker.reset();
    BinPhysics physics(cell.bin, cell.table, object, sim::physics_params(cell));
    if (params.placed.empty())
      physics.drop(params.count, seed);
    else
      physics.place(params.placed);
    run.objects += static_cast<int>(physics.objects().size());
    run.stop.clear();
    std::vector<Vec3> last_seen;  // where the last step's detections lay
    const int max_steps = params.max_steps > 0 ? params.max_steps : 3 * static_cast<int>(physics.objects().size());
    for (int step = 0; step < max_steps; ++step) {
      if (in_bin_count(physics) == 0) {
        run.stop = "bin empty";
        break;
      }
      if (!run_step(physics, pile, step, seed, run, last_seen)) break;
    }
    run.remaining = in_bin_count(physics);
    run.spilled = static_cast<int>(physics.objects().size()) - run.remaining;
    if (run.stop.empty()) run.stop = run.remaining == 0 ? "bin empty" : "step limit";
    run.left.clear();
    for (const auto& o : physics.objects())
      run.left.push_back({o.id, o.T_world_object, wall_distance(cell.bin, model_points, o.T_world_object),
                          std::any_of(last_seen.begin(), last_seen.end(),
                                      [&](const Vec3& p) { return (p - o.T_world_object.translation()).norm() < same_object; }),
                          in_bin(o)});
    run.bins_emptied += run.remaining == 0;
    ++run.piles;
  }
};

}  // namespace

PickingRunResult run_picking(const pipeline::Cell& cell, const perception::ViewDatabase& views,
                             std::optional<planning::SweptVolumeDiscriminator> model, const PickingRunParams& params) {
  if ((params.count < 1 && params.placed.empty()) || params.max_steps < 0 || params.refills < 0)
    throw InputError("parameter", "count", "count must be >= 1, max_steps and refills >= 0");
  if (!cell.robot) throw InputError(cell.source.string(), "robot", "the closed loop needs a robot block");
  const auto object = io::load_object_model(cell.object, cell.limits);
  const auto model_points = pipeline::grasp_model_points(object);
  pipeline::PickerParams picker_params;
  picker_params.num_threads = params.num_threads;
  picker_params.segmenter = params.segmenter;
  pipeline::Picker picker(cell, views, std::move(model), picker_params);
  const auto camera = make_camera(cell, params.noise, params.num_threads);
  ClosedLoop loop{cell, params, object, model_points, picker, camera, {}, 0.5 * views.object_diameter()};
  if (params.planned_views) {
    loop.first = picker.plan_first_view();
    if (!loop.first.found()) throw InputError(cell.source.string(), "robot", "no candidate view is reachable and collision-free");
    loop.T_look_again = loop.first.candidates[static_cast<std::size_t>(loop.first.best)].T_world_camera;
  }
  PickingRunResult run;
  for (int pile = 0; pile <= params.refills; ++pile) loop.run_pile(pile, run);
  // The kernel updates VmHWM lazily (when the resident set shrinks), so a step's reading may
  // lie above it.
  run.peak_resident_bytes = peak_resident_bytes();
  for (const auto& step : run.steps) run.peak_resident_bytes = std::max(run.peak_resident_bytes, step.resident_bytes);
  return run;
}

LoopCurve closed_loop_learning_curve(const pipeline::Cell& cell, const perception::ViewDatabase& views,
                                     const std::vector<planning::TrainingSample>& trials, const LoopCurveParams& params) {
  if (trials.empty()) throw InputError("training set", "", "is empty");
  if (params.seeds.empty() || params.counts.empty()) throw InputError("parameter", "seeds", "need at least one seed and one count");
  std::vector<int> sizes;
  for (int n : params.sizes)
    if (n > 0 && n < static_cast<int>(trials.size())) sizes.push_back(n);
  sizes.push_back(static_cast<int>(trials.size()));
  std::sort(sizes.begin(), sizes.end());
  sizes.erase(std::unique(sizes.begin(), sizes.end()), sizes.end());
  // `model()`: a new model per run (run_picking takes it); the training is deterministic.
  const auto runs = [&](const std::function<std::optional<planning::SweptVolumeDiscriminator>()>& model, int trained) {
    LoopCurvePoint point;
    point.trials = trained;
    for (int count : params.counts)
      for (std::uint64_t seed : params.seeds) {
        PickingRunParams p;
        p.count = count;
        p.seed = seed;
        p.planned_views = cell.robot.has_value();
        p.segmenter = params.segmenter;
        p.num_threads = params.num_threads;
        const auto r = run_picking(cell, views, model(), p);
        point.picks += r.picks;
        point.successes += r.successes;
      }
    if (params.progress) {
      char line[160];
      std::snprintf(line, sizeof(line), "%s: %d/%d picks held (%.3f)",
                    trained > 0 ? ("model of " + std::to_string(trained) + " trials").c_str() : "baseline", point.successes, point.picks,
                    point.success_rate());
      params.progress(line);
    }
    return point;
  };
  LoopCurve curve;
  curve.baseline = runs([] { return std::nullopt; }, 0);
  for (int n : sizes) {
    const std::vector<planning::TrainingSample> first(trials.begin(), trials.begin() + n);
    const int held = static_cast<int>(std::count_if(first.begin(), first.end(), [](const auto& t) { return t.success; }));
    if (held == 0 || held == n) continue;  // one class: nothing to learn from yet
    curve.points.push_back(runs([&] { return planning::SweptVolumeDiscriminator::train(first, params.classifier, {}); }, n));
  }
  return curve;
}

void save_picking_run(const PickingRunResult& r, const std::string& policy, const std::filesystem::path& path) {
  using internal::Json;
  Json j;
  j["format_version"] = 1;
  j["policy"] = policy;
  j["picks"] = r.picks;
  j["successes"] = r.successes;
  j["success_rate"] = r.success_rate();
  j["remaining"] = r.remaining;
  j["spilled"] = r.spilled;
  j["stop"] = r.stop;
  j["objects"] = r.objects;
  j["bins_emptied"] = r.bins_emptied;
  j["piles"] = r.piles;
  j["picks_per_object"] = r.objects > 0 ? static_cast<double>(r.picks) / r.objects : 0.0;
  std::map<std::string, int> fallbacks;
  for (const auto& s : r.steps)
    for (const auto& f : s.fallbacks) ++fallbacks[f];
  j["fallbacks"] = fallbacks;
  j["vision_planning_seconds_per_pick"] = r.vision_planning_seconds_per_pick();
  j["peak_resident_mb"] = static_cast<double>(r.peak_resident_bytes) / (1 << 20);
  Json steps = Json::array();
  for (const auto& s : r.steps)
    steps.push_back({{"detections", s.detections}, {"object_id", s.object_id}, {"true_id", s.true_id}, {"grasp", s.grasp},
                     {"probability", s.probability}, {"held", s.held}, {"touched", s.touched}, {"rejected", s.rejected},
                     {"collisions", s.collisions},
                     {"dragged_id", s.dragged_id}, {"dragged_mm", s.dragged * 1000}, {"no_drag", s.no_drag},
                     {"fallbacks", s.fallbacks}, {"given_up", s.given_up},
                     {"seconds", {{"view", s.view_seconds}, {"recognition", s.recognition_seconds},
                                  {"selection", s.selection_seconds}, {"trial", s.trial_seconds}}},
                     {"pile", s.pile}, {"resident_mb", static_cast<double>(s.resident_bytes) / (1 << 20)},
                     {"heap_mb", static_cast<double>(s.heap_bytes) / (1 << 20)}});
  j["steps"] = steps;
  Json left = Json::array();
  for (const auto& o : r.left) {
    const Vec3 t = o.T_world_object.translation(), up = o.T_world_object.linear().col(2);
    left.push_back({{"id", o.id}, {"xyz", {t.x(), t.y(), t.z()}}, {"z_axis", {up.x(), up.y(), up.z()}},
                    {"wall_distance", o.wall_distance}, {"recognized", o.recognized}, {"in_bin", o.in_bin}});
  }
  j["left"] = left;
  internal::write_json_file(j, path);
}

}  // namespace binpick::harness
