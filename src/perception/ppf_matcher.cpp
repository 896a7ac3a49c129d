#include "binpick/perception/ppf_matcher.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <unordered_map>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include "binpick/detail/parallel.hpp"
#include "binpick/error.hpp"
#include "binpick/perception/nearest_neighbors.hpp"

namespace binpick::perception {
namespace {

constexpr float kPi = static_cast<float>(M_PI);

// Drost's local frame of a reference point: the point at the origin, its normal along +x.
struct ReferenceFrame {
  Eigen::Vector3f origin;
  Eigen::Matrix3f R;  // R * normal = x
  ReferenceFrame(const Eigen::Vector3f& p, const Eigen::Vector3f& n)
      : origin(p), R(Eigen::Quaternionf::FromTwoVectors(n, Eigen::Vector3f::UnitX()).toRotationMatrix()) {}
  // The angle of a second point about the x axis, in (-pi, pi].
  float alpha(const Eigen::Vector3f& q) const {
    const Eigen::Vector3f local = R * (q - origin);
    return std::atan2(local.z(), local.y());
  }
  // T_local_frame as a 4x4 (maps points into the local frame).
  Eigen::Matrix4f to_local() const {
    Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
    T.block<3, 3>(0, 0) = R;
    T.block<3, 1>(0, 3) = -R * origin;
    return T;
  }
};

// The four feature values (distance in steps, three angles in angle steps), unquantized;
// false for coincident points.
bool feature(const Eigen::Vector3f& p1, const Eigen::Vector3f& n1, const Eigen::Vector3f& p2, const Eigen::Vector3f& n2,
             float distance_step, float angle_step, std::array<float, 4>& f) {
  const Eigen::Vector3f d = p2 - p1;
  const float length = d.norm();
  if (!(length > 1e-9f)) return false;
  const Eigen::Vector3f u = d / length;
  const auto angle = [](float c) { return std::acos(std::clamp(c, -1.0f, 1.0f)); };
  f = {length / distance_step, angle(n1.dot(u)) / angle_step, angle(n2.dot(u)) / angle_step, angle(n1.dot(n2)) / angle_step};
  return true;
}

Eigen::Matrix4f rotation_about_x(float angle) {
  Eigen::Matrix4f T = Eigen::Matrix4f::Identity();
  T.block<3, 3>(0, 0) = Eigen::AngleAxisf(angle, Eigen::Vector3f::UnitX()).toRotationMatrix();
  return T;
}

float rotation_angle(const Eigen::Matrix3f& a, const Eigen::Matrix3f& b) {
  return std::acos(std::clamp(((a.transpose() * b).trace() - 1.0f) / 2.0f, -1.0f, 1.0f));
}

}  // namespace

struct PpfMatcher::Impl {
  PpfParams params;
  double diameter = 0.0;
  float step = 0.0f, angle_step = 0.0f;
  int angle_bins = 0, distance_bins = 0;
  OrientedPoints model;
  std::vector<Eigen::Matrix4f> model_to_local;  // per model point
  // The hash table of model pairs, as compressed rows: key -> [offsets[key], offsets[key + 1]).
  struct Entry {
    std::uint32_t reference;
    int rotation;  // bin of the model pair's angle about the reference normal
  };
  std::vector<std::uint32_t> offsets;
  std::vector<Entry> entries;

  int keys() const { return distance_bins * angle_bins * angle_bins * angle_bins; }
  // -1 outside the table.
  int key(const std::array<int, 4>& k) const {
    if (k[0] < 0 || k[0] >= distance_bins) return -1;
    for (int a = 1; a < 4; ++a)
      if (k[static_cast<std::size_t>(a)] < 0 || k[static_cast<std::size_t>(a)] >= angle_bins) return -1;
    return ((k[0] * angle_bins + k[1]) * angle_bins + k[2]) * angle_bins + k[3];
  }
  int rotation_bin(float alpha) const {
    const int bins = params.rotation_bins;
    int b = static_cast<int>(std::floor((alpha + kPi) / (2 * kPi) * static_cast<float>(bins)));
    return ((b % bins) + bins) % bins;
  }

  void build_table() {
    const std::size_t n = model.size();
    std::vector<std::pair<int, Entry>> pairs;
    pairs.reserve(n * (n - 1));
    for (std::size_t i = 0; i < n; ++i) {
      const ReferenceFrame frame(model.points[i], model.normals[i]);
      for (std::size_t j = 0; j < n; ++j) {
        std::array<float, 4> f;
        if (j == i || !feature(model.points[i], model.normals[i], model.points[j], model.normals[j], step, angle_step, f)) continue;
        const int k = key({static_cast<int>(f[0]), static_cast<int>(f[1]), static_cast<int>(f[2]), static_cast<int>(f[3])});
        if (k >= 0) pairs.push_back({k, {static_cast<std::uint32_t>(i), rotation_bin(frame.alpha(model.points[j]))}});
      }
    }
    offsets.assign(static_cast<std::size_t>(keys()) + 1, 0);
    for (const auto& p : pairs) ++offsets[static_cast<std::size_t>(p.first) + 1];
    for (std::size_t k = 1; k < offsets.size(); ++k) offsets[k] += offsets[k - 1];
    entries.resize(pairs.size());
    std::vector<std::uint32_t> fill(offsets.begin(), offsets.end() - 1);
    for (const auto& p : pairs) entries[fill[static_cast<std::size_t>(p.first)]++] = p.second;
    for (std::size_t i = 0; i < n; ++i) model_to_local.push_back(ReferenceFrame(model.points[i], model.normals[i]).to_local());
  }

  // Scratch space of one worker: the vote accumulator (model point x rotation bin) and the
  // voted masks (feature key -> rotation bins), with the cells touched so far.
  struct Scratch {
    std::vector<int> votes;
    std::vector<std::uint32_t> voted;
    std::vector<int> touched_votes, touched_keys;
  };

  // Votes of one scene reference point; its best pose and votes.
  std::pair<Eigen::Matrix4f, int> vote(const OrientedPoints& scene, const NearestNeighbors& tree, std::size_t r,
                                       Scratch& s) const {
    const int bins = params.rotation_bins;
    const ReferenceFrame frame(scene.points[r], scene.normals[r]);
    const auto margin = static_cast<float>(params.neighbour_margin);
    for (const auto& hit : tree.within(scene.points[r], static_cast<float>(diameter), false)) {
      if (hit.index == r) continue;
      std::array<float, 4> f;
      if (!feature(scene.points[r], scene.normals[r], hit.point, scene.normals[hit.index], step, angle_step, f)) continue;
      std::array<int, 4> base;
      std::array<int, 4> other;  // the neighbouring bin of each dimension, or the base one
      for (std::size_t a = 0; a < 4; ++a) {
        base[a] = static_cast<int>(std::floor(f[a]));
        const float frac = f[a] - static_cast<float>(base[a]);
        other[a] = frac < margin ? base[a] - 1 : frac > 1.0f - margin ? base[a] + 1 : base[a];
      }
      const int base_key = key(base);
      const int rotation_scene = rotation_bin(frame.alpha(hit.point));
      // Vidal's duplicate check: a (feature bin, rotation bin) of this reference votes once.
      if (base_key >= 0) {
        const std::uint32_t bit = 1u << static_cast<unsigned>(rotation_scene);
        std::uint32_t& mask = s.voted[static_cast<std::size_t>(base_key)];
        if (mask & bit) continue;
        if (mask == 0) s.touched_keys.push_back(base_key);
        mask |= bit;
      }
      for (int combination = 0; combination < 16; ++combination) {
        std::array<int, 4> k = base;
        bool skip = false;
        for (std::size_t a = 0; a < 4; ++a)
          if (combination & (1 << a)) {
            if (other[a] == base[a]) skip = true;
            k[a] = other[a];
          }
        if (skip) continue;
        const int kk = key(k);
        if (kk < 0) continue;
        for (std::uint32_t e = offsets[static_cast<std::size_t>(kk)]; e < offsets[static_cast<std::size_t>(kk) + 1]; ++e) {
          const Entry& entry = entries[e];
          // The rotation from the model pair to the scene pair: alpha_scene - alpha_model (in bins).
          int rotation = rotation_scene - entry.rotation;
          rotation += rotation < 0 ? bins : 0;
          const int cell = static_cast<int>(entry.reference) * bins + rotation;
          if (s.votes[static_cast<std::size_t>(cell)]++ == 0) s.touched_votes.push_back(cell);
        }
      }
    }
    int best = -1, most = 0;
    for (int cell : s.touched_votes) {
      const int v = s.votes[static_cast<std::size_t>(cell)];
      if (v > most || (v == most && cell < best)) most = v, best = cell;
      s.votes[static_cast<std::size_t>(cell)] = 0;
    }
    for (int k : s.touched_keys) s.voted[static_cast<std::size_t>(k)] = 0;
    s.touched_votes.clear();
    s.touched_keys.clear();
    if (best < 0) return {Eigen::Matrix4f::Identity(), 0};
    const int m = best / bins;
    const float alpha = static_cast<float>(best % bins) * 2 * kPi / static_cast<float>(bins);  // a difference of bin centres
    // T_scene_model = T_scene_local * Rx(alpha) * T_local_model (Drost eq. 2).
    const Eigen::Matrix4f T = frame.to_local().inverse() * rotation_about_x(alpha) * model_to_local[static_cast<std::size_t>(m)];
    return {T, most};
  }

  // Greedy clustering, most votes first: a pose within the distance and angle of a cluster's
  // first (best) pose joins it.
  std::vector<PpfPose> cluster(std::vector<PpfPose> poses) const {
    std::stable_sort(poses.begin(), poses.end(), [](const PpfPose& a, const PpfPose& b) { return a.votes > b.votes; });
    const float max_distance = static_cast<float>(params.cluster_distance * diameter);
    const float max_angle = static_cast<float>(params.cluster_angle_deg * M_PI / 180.0);
    std::vector<PpfPose> clusters;
    for (const auto& p : poses) {
      if (p.votes <= 0) continue;
      auto it = std::find_if(clusters.begin(), clusters.end(), [&](const PpfPose& c) {
        return (c.T_scene_model.block<3, 1>(0, 3) - p.T_scene_model.block<3, 1>(0, 3)).norm() < max_distance &&
               rotation_angle(c.T_scene_model.block<3, 3>(0, 0), p.T_scene_model.block<3, 3>(0, 0)) < max_angle;
      });
      if (it == clusters.end())
        clusters.push_back(p);
      else
        it->votes += p.votes;
    }
    std::stable_sort(clusters.begin(), clusters.end(), [](const PpfPose& a, const PpfPose& b) { return a.votes > b.votes; });
    if (!clusters.empty()) {
      const double least = params.min_votes_share * clusters.front().votes;
      clusters.erase(std::remove_if(clusters.begin(), clusters.end(), [&](const PpfPose& c) { return c.votes < least; }),
                     clusters.end());
    }
    if (clusters.size() > static_cast<std::size_t>(params.max_poses)) clusters.resize(static_cast<std::size_t>(params.max_poses));
    return clusters;
  }
};

PpfMatcher::PpfMatcher(const OrientedPoints& model, double diameter, PpfParams params) : impl_(std::make_unique<Impl>()) {
  if (!(params.sampling > 0 && params.sampling < 1) || !(params.angle_step_deg > 0 && params.angle_step_deg <= 90) ||
      params.rotation_bins < 4 || params.rotation_bins > 32 || params.reference_stride < 1 || params.max_model_points < 3 ||
      !(params.subsample_normal_deg > 0) || !(params.neighbour_margin >= 0 && params.neighbour_margin < 0.5) ||
      !(params.cluster_distance > 0) || !(params.cluster_angle_deg > 0) ||
      !(params.min_votes_share >= 0 && params.min_votes_share <= 1) || params.max_poses < 1)
    throw InputError("parameter", "ppf",
                     "sampling in (0, 1), angle_step_deg in (0, 90], rotation_bins in [4, 32], reference_stride >= 1, "
                     "neighbour_margin in [0, 0.5), cluster distances > 0, min_votes_share in [0, 1], max_poses >= 1");
  if (!(diameter > 0) || !std::isfinite(diameter)) throw InputError("parameter", "ppf", "the object diameter must be > 0");
  if (model.normals.size() != model.points.size()) throw InputError("parameter", "ppf", "model points and normals differ in number");
  for (std::size_t i = 0; i < model.size(); ++i)
    if (!model.points[i].allFinite() || !(std::abs(model.normals[i].norm() - 1.0f) < 1e-3f))
      throw InputError("parameter", "ppf", "model point " + std::to_string(i) + " is not finite or its normal is not unit");
  auto& im = *impl_;
  im.params = params;
  im.diameter = diameter;
  im.step = static_cast<float>(params.sampling * diameter);
  im.model = subsample_oriented(model, im.step, params.subsample_normal_deg);
  while (im.model.size() > static_cast<std::size_t>(params.max_model_points)) {
    im.step *= 1.1f;
    im.model = subsample_oriented(model, im.step, params.subsample_normal_deg);
  }
  im.angle_step = static_cast<float>(params.angle_step_deg * M_PI / 180.0);
  im.angle_bins = static_cast<int>(std::floor(kPi / im.angle_step)) + 1;
  im.distance_bins = static_cast<int>(std::floor(diameter / im.step)) + 2;
  if (im.model.size() < 3) throw InputError("parameter", "ppf", "fewer than 3 model points after subsampling");
  im.build_table();
}

PpfMatcher::~PpfMatcher() = default;
PpfMatcher::PpfMatcher(PpfMatcher&&) noexcept = default;
PpfMatcher& PpfMatcher::operator=(PpfMatcher&&) noexcept = default;

const OrientedPoints& PpfMatcher::model() const { return impl_->model; }
double PpfMatcher::step() const { return impl_->step; }
const PpfParams& PpfMatcher::params() const { return impl_->params; }

std::vector<PpfPose> PpfMatcher::match(const OrientedPoints& scene_input) const {
  const auto& im = *impl_;
  const OrientedPoints scene = subsample_oriented(scene_input, im.step, im.params.subsample_normal_deg);
  if (scene.size() < 2) return {};
  const NearestNeighbors tree(scene.points);
  const std::size_t stride = static_cast<std::size_t>(im.params.reference_stride);
  const int references = static_cast<int>((scene.size() + stride - 1) / stride);
  std::vector<PpfPose> poses(static_cast<std::size_t>(references));
  // In chunks, each with its own scratch space; poses stored by reference index.
  constexpr int kChunk = 64;
  const int chunks = (references + kChunk - 1) / kChunk;
  binpick::detail::parallel_for(chunks, im.params.num_threads, [&](int c) {
    Impl::Scratch s;
    s.votes.assign(im.model.size() * static_cast<std::size_t>(im.params.rotation_bins), 0);
    s.voted.assign(static_cast<std::size_t>(im.keys()), 0);
    for (int i = c * kChunk; i < std::min(references, (c + 1) * kChunk); ++i) {
      const auto [T, votes] = im.vote(scene, tree, static_cast<std::size_t>(i) * stride, s);
      poses[static_cast<std::size_t>(i)] = {T, votes};
    }
  });
  return im.cluster(std::move(poses));
}

OrientedPoints subsample_oriented(const OrientedPoints& points, double voxel, double max_normal_deg) {
  struct Group {
    Eigen::Vector3d point_sum = Eigen::Vector3d::Zero(), normal_sum = Eigen::Vector3d::Zero();
    Eigen::Vector3f first_normal;
    int count = 0;
  };
  const float cos_max = static_cast<float>(std::cos(max_normal_deg * M_PI / 180.0));
  std::unordered_map<std::uint64_t, std::vector<int>> voxels;
  std::vector<Group> groups;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3f& p = points.points[i];
    const Eigen::Vector3f& n = points.normals[i];
    if (!p.allFinite() || !n.allFinite()) continue;
    const Eigen::Array3f cell = (p.array() / static_cast<float>(voxel)).floor();
    const auto coordinate = [](float c) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(c) + (1 << 20)) & 0x1FFFFF; };
    const std::uint64_t key = coordinate(cell.x()) | coordinate(cell.y()) << 21 | coordinate(cell.z()) << 42;
    auto& members = voxels[key];
    auto it = std::find_if(members.begin(), members.end(),
                           [&](int g) { return groups[static_cast<std::size_t>(g)].first_normal.dot(n) >= cos_max; });
    if (it == members.end()) {
      members.push_back(static_cast<int>(groups.size()));
      groups.push_back({Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), n, 0});
      it = members.end() - 1;
    }
    Group& g = groups[static_cast<std::size_t>(*it)];
    g.point_sum += p.cast<double>();
    g.normal_sum += n.cast<double>();
    ++g.count;
  }
  OrientedPoints out;
  for (const auto& g : groups) {
    if (!(g.normal_sum.norm() > 1e-9)) continue;
    out.points.push_back((g.point_sum / g.count).cast<float>());
    out.normals.push_back(g.normal_sum.normalized().cast<float>());
  }
  return out;
}

OrientedPoints estimate_normals(const std::vector<Eigen::Vector3f>& points, double radius, const Eigen::Vector3f& viewpoint,
                                int num_threads) {
  if (points.size() < 3) return {};
  const NearestNeighbors tree(points, num_threads);
  std::vector<Eigen::Vector3f> normals(points.size(), Eigen::Vector3f::Zero());
  binpick::detail::parallel_for(static_cast<int>(points.size()), num_threads, [&](int i) {
    const auto& p = points[static_cast<std::size_t>(i)];
    const auto near = tree.within(p, static_cast<float>(radius), false);
    if (near.size() < 3) return;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& h : near) mean += h.point.cast<double>();
    mean /= static_cast<double>(near.size());
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    for (const auto& h : near) {
      const Eigen::Vector3d d = h.point.cast<double>() - mean;
      covariance += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(covariance);
    Eigen::Vector3f n = solver.eigenvectors().col(0).cast<float>();
    if (n.dot(viewpoint - p) < 0) n = -n;
    normals[static_cast<std::size_t>(i)] = n;
  });
  OrientedPoints out;
  for (std::size_t i = 0; i < points.size(); ++i)
    if (normals[i].squaredNorm() > 0.5f) {
      out.points.push_back(points[i]);
      out.normals.push_back(normals[i]);
    }
  return out;
}

}  // namespace binpick::perception
