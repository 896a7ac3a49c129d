#include "binpick/harness/sequence.hpp"

#include <algorithm>
#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <optional>
#include <system_error>

#include "binpick/error.hpp"
#include "binpick/io/atomic_file.hpp"
#include "binpick/io/mesh_io.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/io/sequence_io.hpp"
#include "binpick/pipeline/cell.hpp"
#include "binpick/sim/cell_scene.hpp"
#include "binpick/version.hpp"
#include "internal/random.hpp"
#include "planned_views.hpp"

namespace binpick::harness {

using sim::BinPhysics;
using sim::ObjectState;
namespace {

namespace fs = std::filesystem;

// Pixel window holding the projection of every vertex (all in front of the camera).
render::PixelWindow projected_window(const geometry::TriangleMesh& mesh, const Pose& T_camera_object,
                                     const geometry::Intrinsics& k) {
  double u0 = 1e18, v0 = 1e18, u1 = -1e18, v1 = -1e18;
  for (const auto& v : mesh.vertices) {
    const Vec3 p = T_camera_object * v;
    if (p.z() <= 1e-6) return {0, 0, k.width, k.height};
    const Eigen::Vector2d uv = k.project(p);
    u0 = std::min(u0, uv.x());
    v0 = std::min(v0, uv.y());
    u1 = std::max(u1, uv.x());
    v1 = std::max(v1, uv.y());
  }
  auto clamp = [](double x, int hi) { return static_cast<int>(std::clamp(x, 0.0, static_cast<double>(hi))); };
  return {clamp(std::floor(u0), k.width), clamp(std::floor(v0), k.height), clamp(std::ceil(u1) + 1, k.width),
          clamp(std::ceil(v1) + 1, k.height)};
}

// Ground truth of one frame: poses and visible fractions (noise-free pixels in the scene /
// noise-free pixels of the object rendered alone from the same camera).
std::vector<io::ObjectTruth> object_truths(const render::DepthCamera& ideal, const render::RayCaster& scene,
                                           const geometry::TriangleMesh& mesh, const std::vector<ObjectState>& objects,
                                           const Pose& T_world_camera) {
  const auto& k = ideal.params().intrinsics;
  const auto ids = ideal.render_ids(scene, T_world_camera, {0, 0, k.width, k.height});
  std::vector<io::ObjectTruth> truths;
  for (const auto& o : objects) {
    io::ObjectTruth t;
    t.id = o.id;
    t.T_world_object = o.T_world_object;
    t.visible_pixels = static_cast<int>(std::count(ids.begin(), ids.end(), o.id));
    render::RayCaster alone;
    alone.add(mesh, o.T_world_object, o.id);
    alone.commit();
    const auto window = projected_window(mesh, T_world_camera.inverse() * o.T_world_object, k);
    const auto alone_ids = ideal.render_ids(alone, T_world_camera, window);
    const auto alone_pixels = std::count(alone_ids.begin(), alone_ids.end(), o.id);
    t.visible_fraction = alone_pixels > 0 ? static_cast<double>(t.visible_pixels) / static_cast<double>(alone_pixels) : 0.0;
    truths.push_back(t);
  }
  return truths;
}

// The object whose highest point is highest: what a picking robot takes first.
int highest_object(const std::vector<ObjectState>& objects, const geometry::TriangleMesh& mesh) {
  int best = -1;
  double best_z = -1e18;
  for (const auto& o : objects) {
    double top = -1e18;
    for (const auto& v : mesh.vertices) top = std::max(top, (o.T_world_object * v).z());
    if (top > best_z) {
      best_z = top;
      best = o.id;
    }
  }
  return best;
}

void check_sequence_params(const SequenceParams& params, const fs::path& out_dir) {
  if (params.count < 1) throw InputError("parameter", "count", "must be >= 1");
  if (params.picks < 0 || params.picks > params.count)
    throw InputError("parameter", "picks", "must be in [0, count]");
  if (params.captures < 1 || params.captures > 1000) throw InputError("parameter", "captures", "must be in [1, 1000]");
  if (fs::exists(out_dir) && !params.overwrite)
    throw InputError(out_dir.string(), "", "output folder exists (use --force to replace it)");
  const fs::path parent = out_dir.parent_path().empty() ? fs::path(".") : out_dir.parent_path();
  if (!fs::is_directory(parent)) throw InputError(out_dir.string(), "", "parent folder does not exist");
}

std::string formatted(const char* format, ...) __attribute__((format(printf, 1, 2)));
std::string formatted(const char* format, ...) {
  char line[240];
  va_list args;
  va_start(args, format);
  std::vsnprintf(line, sizeof(line), format, args);
  va_end(args);
  return line;
}

// One sequence being recorded into `folder`: the pile's physics, the cameras (the cell's,
// and an ideal one for the ground truth's visibility), the planned views when asked for.
struct Recorder {
  const pipeline::Cell& cell;
  const SequenceParams& params;
  const geometry::ObjectModel& object;
  BinPhysics& physics;
  const render::DepthCamera& camera;
  const render::DepthCamera& ideal;
  detail::PlannedViews* planned;
  fs::path folder;
  io::SequenceInfo info;
  io::FrameTruth truth;

  void say(const std::string& line) const {
    if (params.progress) params.progress(line);
  }

  // Captures the pile (from the planned view, or the cell's sensor pose) and writes the
  // frame: the cloud, the labels, the truth. Returns the objects it saw.
  std::vector<ObjectState> record(int frame, int frames) {
    if (frame % params.captures != 0) {  // the pile of the frame before, seen again: no pick since
      truth.picked_before.reset();
      truth.pick_held.reset();
      truth.pick_touched.clear();
    }
    const auto objects = physics.objects();
    const auto scene = sim::cell_scene(cell, object.mesh, objects);
    const std::uint64_t noise_seed = internal::Rng(params.seed, static_cast<std::uint64_t>(frame) + 1).next();
    const auto capture_from = [&](const Pose& T) { return camera.render(scene, T, noise_seed); };
    const Pose T_world_camera = planned ? planned->next_view() : cell.sensor.T_world_camera;
    const auto depth = capture_from(T_world_camera);
    truth.view.reset();
    if (planned) {
      // What this capture reveals of the cells occluded so far, against the fixed view's.
      if (frame > 0) truth.view = planned->measure(capture_from, depth, cell.sensor.T_world_camera, params.view_oracle);
      planned->add(depth);
    }
    io::CapturedCloud capture;
    capture.points = depth.points;
    capture.width = static_cast<std::uint32_t>(depth.width);
    capture.height = static_cast<std::uint32_t>(depth.height);
    capture.T_world_camera = T_world_camera;
    const std::string stem = io::frame_stem(frame);
    io::save_capture(capture, folder / (stem + ".pcd"));
    io::save_labels(depth.ids, depth.width, depth.height, folder / (stem + "_gt.pcd"));
    truth.frame = frame;
    truth.cloud = stem + ".pcd";
    truth.labels = stem + "_gt.pcd";
    truth.T_world_camera = T_world_camera;
    truth.intrinsics = camera.params().intrinsics;
    truth.objects = object_truths(ideal, scene, object.mesh, objects, T_world_camera);
    io::save_frame_truth(truth, folder / (stem + ".json"));
    info.frames.push_back(stem + ".json");
    say(formatted("frame %d/%d: %zu objects, %zu points", frame, frames - 1, objects.size(), depth.valid_count()));
    if (truth.view) {
      const auto& v = *truth.view;
      std::string text = formatted("  planned view revealed %d of %d occluded cells (predicted %d; the fixed view: %d", v.revealed,
                                   v.occluded_cells, v.predicted, v.revealed_by_fixed);
      if (v.oracle) text += formatted("; the best candidate: %d, rank correlation %.2f", *v.oracle, v.rank_correlation.value_or(0));
      say(text + ")");
    }
    return objects;
  }

  // Picks the highest object (what a picking robot takes first); whether it was held.
  bool pick_highest(const std::vector<ObjectState>& objects, int pick_number) {
    const int target = highest_object(objects, object.mesh);
    const auto pick = physics.pick(target);
    if (planned) {  // the robot knows what it took out: the next plan looks through where it was
      const auto taken = std::find_if(objects.begin(), objects.end(), [&](const ObjectState& o) { return o.id == target; });
      planned->picked(taken->T_world_object);
    }
    truth.picked_before = target;
    truth.pick_held = pick.held;
    truth.pick_touched = pick.touched;
    say(formatted("pick %d: object %d %s, touched %zu neighbours", pick_number, target, pick.held ? "held" : "slipped (removed anyway)",
                  pick.touched.size()));
    return pick.held;
  }

  // What recognition needs besides the frames: the cell and the object mesh, in metres. A zoo
  // part stays the part (its physics primitives with it); a mesh object becomes the saved mesh.
  void finish() {
    pipeline::Cell copy = cell;
    if (cell.object.part.empty()) {
      copy.object = io::ObjectConfig{};
      copy.object.mesh = info.object_mesh;
      copy.object.density = object.density;
    }
    copy.object.symmetries = object.symmetries;  // recognition and eval use the same group
    copy.sensor.camera.noise = camera.params().noise;
    io::save_stl(object.mesh, folder / info.object_mesh);
    pipeline::save_cell(copy, folder / info.cell);
    io::save_sequence_info(info, folder / "sequence.json");
  }
};

io::SequenceInfo sequence_info(const geometry::ObjectModel& object, const SequenceParams& params, bool noise) {
  io::SequenceInfo info;
  info.object_name = object.name;
  info.symmetric = !object.symmetries.empty();
  info.object_diameter = object.diameter();
  info.seed = params.seed;
  info.count = params.count;
  info.picks = params.picks;
  info.noise = noise;
  info.created_by = std::string("binpick ") + kVersion;
  return info;
}

}  // namespace

SequenceResult simulate_sequence(const pipeline::Cell& cell, const SequenceParams& params, const fs::path& out_dir) {
  check_sequence_params(params, out_dir);
  const int frames = (params.picks + 1) * params.captures;
  const geometry::ObjectModel object = io::load_object_model(cell.object, cell.limits);
  BinPhysics physics(cell.bin, cell.table, object, sim::physics_params(cell));  // the cell's gripper
  if (params.count > physics.capacity())
    throw InputError(cell.source.string(), "bin.inner_size",
                     std::to_string(params.count) + " objects do not fit the bin (capacity " +
                         std::to_string(physics.capacity()) + ")");
  geometry::DepthCameraParams camera_params = cell.sensor.camera;
  camera_params.num_threads = params.num_threads;
  if (!params.noise) camera_params.noise.enabled = false;
  const render::DepthCamera camera(camera_params);
  geometry::DepthCameraParams ideal_params = camera_params;
  ideal_params.noise.enabled = false;
  const render::DepthCamera ideal(ideal_params);

  const fs::path tmp = io::temporary_sibling(out_dir);
  io::create_folder(tmp);
  SequenceResult result;
  try {
    Recorder recorder{cell, params, object, physics, camera, ideal, nullptr, tmp, sequence_info(object, params, camera_params.noise.enabled), {}};
    const auto t0 = std::chrono::steady_clock::now();
    const auto drop = physics.drop(params.count, params.seed);
    recorder.say(formatted("dropped %d objects: %s after %.1f s simulated (%.1f s), %zu bounced out", params.count,
                           drop.settle.at_rest ? "at rest" : "NOT at rest", drop.settle.sim_time,
                           std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), drop.escaped.size()));
    std::optional<detail::PlannedViews> planned;
    if (params.planned_views) {
      recorder.say("planned views: rendering the view database, loading the robot");
      recorder.planned = &planned.emplace(cell, object, params.num_threads);
    }
    for (int frame = 0; frame < frames; ++frame) {
      const auto objects = recorder.record(frame, frames);
      if ((frame + 1) % params.captures != 0) continue;  // the next frame sees the same pile
      if (frame == frames - 1) break;
      result.picks_held += recorder.pick_highest(objects, frame / params.captures + 1);
    }
    recorder.finish();
    io::replace_folder(tmp, out_dir);  // --force: the old folder is swapped out only now
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw;
  }
  result.frames = frames;
  result.folder = out_dir;
  return result;
}

}  // namespace binpick::harness
