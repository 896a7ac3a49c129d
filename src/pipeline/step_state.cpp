#include "binpick/pipeline/step_state.hpp"

#include <cmath>

#include "binpick/io/atomic_file.hpp"
#include "internal/binary_file.hpp"

namespace binpick::pipeline {
namespace {

constexpr char kMagic[9] = "BPSTATE\0";
constexpr std::uint64_t kMaxItems = 100'000'000;

// Detection fields, as stored.
struct StoredObject {
  std::int32_t id, segment_id, view, reused;
  double T[16];
  double score, inlier_ratio, coverage, free_space_violation, rmse, pose_sigma;
  std::int64_t alternatives;  // how many of the "alternatives" poses that follow are its own
};

void put_pose(internal::BinaryWriter& w, const Pose& T) {
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> m = T.matrix();
  w.put_array(m.data(), 16);
}

// PickMemory's entries, as stored.
struct StoredSite {
  double position[3];
  std::int32_t picks, reviewed;
};
struct StoredFailure {
  std::int32_t object_id, grasp;
};

Pose get_pose(internal::BinaryReader& r, const char* field) {
  const auto v = r.get_array<double>(field, 16);
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> m;
  if (v.size() != 16) throw InputError(r.source(), field, "is not a 4x4 matrix");
  std::copy(v.begin(), v.end(), m.data());
  Pose T;
  T.matrix() = m;
  if (!m.allFinite() || (T.linear() * T.linear().transpose() - Mat3::Identity()).norm() > 1e-6)
    throw InputError(r.source(), field, "is not a rigid transform");
  return T;
}

// The tracked objects with their alternative poses.
std::vector<perception::TrackedObject> read_objects(internal::BinaryReader& r, const std::filesystem::path& path) {
  const auto stored = r.get_array<StoredObject>("objects", kMaxItems);
  const auto alternatives = r.get_array<double>("alternatives", kMaxItems);
  std::size_t next_alternative = 0;
  std::vector<perception::TrackedObject> objects;
  for (const auto& so : stored) {
    perception::TrackedObject o;
    o.id = so.id;
    o.reused = so.reused != 0;
    o.detection.segment_id = so.segment_id;
    o.detection.view = so.view;
    o.detection.score = so.score;
    o.detection.inlier_ratio = so.inlier_ratio;
    o.detection.coverage = so.coverage;
    o.detection.free_space_violation = so.free_space_violation;
    o.detection.rmse = so.rmse;
    o.detection.pose_sigma = so.pose_sigma;
    const Eigen::Matrix<double, 4, 4, Eigen::RowMajor> m = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(so.T);
    o.detection.T_world_object.matrix() = m;
    if (!m.allFinite()) throw InputError(path.string(), "objects", "holds a non-finite pose");
    if (so.alternatives < 0 || static_cast<std::uint64_t>(so.alternatives) > (alternatives.size() - next_alternative) / 16)
      throw InputError(path.string(), "alternatives", "fewer poses than its objects name");
    for (std::int64_t a = 0; a < so.alternatives; ++a, next_alternative += 16) {
      Pose T;
      T.matrix() = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(alternatives.data() + next_alternative);
      if (!T.matrix().allFinite()) throw InputError(path.string(), "alternatives", "holds a non-finite pose");
      o.detection.alternatives.push_back(T);
    }
    objects.push_back(o);
  }
  if (next_alternative != alternatives.size()) throw InputError(path.string(), "alternatives", "more poses than its objects name");
  return objects;
}

void read_coverage(internal::BinaryReader& r, const std::filesystem::path& path, perception::ViewCoverage& c) {
  c.T_world_camera = get_pose(r, "coverage.T_world_camera");
  c.cell = r.get<float>("coverage.cell");
  const auto origin = r.get_array<float>("coverage.origin", 2);
  c.width = r.get<std::int32_t>("coverage.width");
  c.height = r.get<std::int32_t>("coverage.height");
  c.measured = r.get_array<std::uint8_t>("coverage.measured", kMaxItems);
  if (origin.size() != 2 || !std::isfinite(origin[0]) || !std::isfinite(origin[1]) || !(c.cell > 0) || c.width < 0 ||
      c.height < 0 || c.measured.size() != static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height))
    throw InputError(path.string(), "coverage", "is not a consistent grid");
  c.origin = Eigen::Vector2f(origin[0], origin[1]);
}

void read_picks(internal::BinaryReader& r, const std::filesystem::path& path, PickMemory& picks) {
  for (const auto& f : r.get_array<StoredSite>("picks.failure_sites", kMaxItems)) {
    const Vec3 p(f.position[0], f.position[1], f.position[2]);
    if (!p.allFinite() || f.picks < 1 || (f.reviewed != 0 && f.reviewed != 1))
      throw InputError(path.string(), "picks.failure_sites", "holds a non-finite position or a count below 1");
    picks.failure_sites.push_back({p, f.picks, f.reviewed != 0});
  }
  for (const auto& f : r.get_array<StoredFailure>("picks.failed", kMaxItems)) picks.failed.emplace_back(f.object_id, f.grasp);
  picks.stuck = r.get_array<Vec3>("picks.stuck", kMaxItems);
  for (const auto& p : picks.stuck)
    if (!p.allFinite()) throw InputError(path.string(), "picks.stuck", "holds a non-finite position");
  picks.last_object = r.get<std::int32_t>("picks.last_object");
  picks.last_grasp = r.get<std::int32_t>("picks.last_grasp");
  picks.last_taken = r.get<std::int32_t>("picks.last_taken");
  if (picks.last_grasp < -1) throw InputError(path.string(), "picks.last_grasp", "is below -1");
  picks.last_T_world_object = get_pose(r, "picks.last_T_world_object");
}

}  // namespace

std::filesystem::path step_state_path(const std::filesystem::path& dir) { return dir / "state.bin"; }

void save_step_state(const StepState& s, const std::filesystem::path& dir) {
  io::create_folder(dir);
  internal::BinaryWriter w;
  w.put<std::int32_t>(s.steps);
  w.put(s.object_diameter);
  w.put(s.model_points);
  w.put_array(s.object.name.data(), s.object.name.size());
  w.put(s.object.hash);
  put_pose(w, s.T_world_bin);
  w.put(s.bin_size);
  w.put<std::uint64_t>(s.sensor_poses.size());
  for (const auto& T : s.sensor_poses) put_pose(w, T);
  w.put_array(s.memory.points_world.data(), s.memory.points_world.size());
  w.put_array(s.memory.labels.data(), s.memory.labels.size());
  std::vector<StoredObject> objects;
  std::vector<double> alternatives;  // 16 per pose, row-major
  for (const auto& o : s.memory.objects) {
    const auto& d = o.detection;
    StoredObject so{o.id, d.segment_id, d.view, o.reused, {}, d.score, d.inlier_ratio, d.coverage, d.free_space_violation, d.rmse,
                    d.pose_sigma, static_cast<std::int64_t>(d.alternatives.size())};
    Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(so.T) = d.T_world_object.matrix();
    objects.push_back(so);
    for (const auto& T : d.alternatives) {
      const Eigen::Matrix<double, 4, 4, Eigen::RowMajor> m = T.matrix();
      alternatives.insert(alternatives.end(), m.data(), m.data() + 16);
    }
  }
  w.put_array(objects.data(), objects.size());
  w.put_array(alternatives.data(), alternatives.size());
  w.put<std::int32_t>(s.memory.next_object_id);
  const auto& c = s.memory.coverage;
  put_pose(w, c.T_world_camera);
  w.put(c.cell);
  w.put_array(c.origin.data(), 2);
  w.put<std::int32_t>(c.width);
  w.put<std::int32_t>(c.height);
  w.put_array(c.measured.data(), c.measured.size());
  w.put(s.occupancy_resolution);
  w.put_array(s.occupancy.data(), s.occupancy.size());
  std::vector<StoredSite> sites;
  for (const auto& f : s.picks.failure_sites)
    sites.push_back({{f.position.x(), f.position.y(), f.position.z()}, f.picks, f.reviewed ? 1 : 0});
  w.put_array(sites.data(), sites.size());
  std::vector<StoredFailure> failed;
  for (const auto& [object_id, grasp] : s.picks.failed) failed.push_back({object_id, grasp});
  w.put_array(failed.data(), failed.size());
  w.put_array(s.picks.stuck.data(), s.picks.stuck.size());
  w.put<std::int32_t>(s.picks.last_object);
  w.put<std::int32_t>(s.picks.last_grasp);
  w.put<std::int32_t>(s.picks.last_taken);
  put_pose(w, s.picks.last_T_world_object);
  w.save(step_state_path(dir), kMagic, kStepStateVersion);
}

std::optional<StepState> load_step_state(const std::filesystem::path& dir) {
  const auto path = step_state_path(dir);
  if (!std::filesystem::exists(path)) return std::nullopt;
  internal::BinaryReader r(path, kMagic, kStepStateVersion, "binpick step state");
  StepState s;
  s.steps = r.get<std::int32_t>("steps");
  s.object_diameter = r.get<double>("object_diameter");
  s.model_points = r.get<std::uint64_t>("model_points");
  const auto name = r.get_array<char>("object_name", 4096);
  s.object.name.assign(name.begin(), name.end());
  s.object.hash = r.get<std::uint64_t>("object_hash");
  s.T_world_bin = get_pose(r, "T_world_bin");
  s.bin_size = r.get<Vec3>("bin_size");
  if (!s.bin_size.allFinite() || !(s.bin_size.minCoeff() >= 0)) throw InputError(path.string(), "bin_size", "must be finite, >= 0");
  const auto poses = r.get<std::uint64_t>("sensor_poses");
  // (states written before the history was capped hold every step's pose)
  if (s.steps < 1 || poses < 1 || poses > static_cast<std::uint64_t>(s.steps) || !(s.object_diameter > 0))
    throw InputError(path.string(), "steps", "inconsistent with its sensor poses or object");
  for (std::uint64_t i = 0; i < poses; ++i) s.sensor_poses.push_back(get_pose(r, "sensor_poses"));
  s.memory.points_world = r.get_array<Eigen::Vector3f>("points", kMaxItems);
  s.memory.labels = r.get_array<int>("labels", kMaxItems);
  if (s.memory.labels.size() != s.memory.points_world.size())
    throw InputError(path.string(), "labels", "count differs from the point count");
  for (std::size_t i = 0; i < s.memory.labels.size(); ++i)
    if (s.memory.labels[i] < -1 || !s.memory.points_world[i].allFinite())
      throw InputError(path.string(), "points", "holds a label below -1 or a non-finite point");
  s.memory.objects = read_objects(r, path);
  s.memory.next_object_id = r.get<std::int32_t>("next_object_id");
  read_coverage(r, path, s.memory.coverage);
  s.occupancy_resolution = r.get<double>("occupancy_resolution");
  const auto occupancy = r.get_array<char>("occupancy", kMaxItems);
  s.occupancy.assign(occupancy.begin(), occupancy.end());
  if (!(s.occupancy_resolution >= 0) || (s.occupancy.empty() != (s.occupancy_resolution == 0)))
    throw InputError(path.string(), "occupancy", "resolution and map do not match");
  read_picks(r, path, s.picks);
  if (!r.done()) throw InputError(path.string(), "", "trailing bytes");
  return s;
}

}  // namespace binpick::pipeline
