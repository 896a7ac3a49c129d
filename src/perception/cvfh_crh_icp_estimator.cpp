#include "binpick/perception/cvfh_crh_icp_estimator.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include <Eigen/Eigenvalues>
#include <flann/flann.hpp>

#include "binpick/error.hpp"
#include "binpick/geometry/point_set.hpp"
#include "binpick/perception/point_to_point_icp.hpp"
#include "binpick/perception/roll_alignment.hpp"
#include "binpick/detail/parallel.hpp"

namespace binpick::perception {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// At most `limit` of the points, every k-th from the first.
std::vector<Eigen::Vector3f> evenly_thinned(const std::vector<Eigen::Vector3f>& points, int limit) {
  const auto n = static_cast<std::size_t>(limit);
  const std::size_t step = std::max<std::size_t>(1, (points.size() + n - 1) / n);
  std::vector<Eigen::Vector3f> out;
  for (std::size_t i = 0; i < points.size(); i += step) out.push_back(points[i]);
  return out;
}

// A pose hypothesis for one segment: T_camera_object from a view match and a CRH roll.
struct Hypothesis {
  int segment = 0;
  int view = 0;
  Eigen::Matrix4f T_camera_object;
};

// Model surface points for the visible-surface score and the floor test, with their spacing.
struct SurfaceSample {
  std::vector<Eigen::Vector3f> points;
  double spacing = 0.0;  // [m] voxel of the sample
  int max_counted = std::numeric_limits<int>::max();  // visible points scored (an even subsample)
};

struct Scored {
  Eigen::Matrix4f T_camera_object = Eigen::Matrix4f::Identity();
  double inlier_ratio = 0.0;
  double coverage = 0.0;
  double free_space_violation = 0.0;
  double rmse = 0.0;
  double score() const { return inlier_ratio * coverage * (1.0 - free_space_violation); }
};

// The capture as a depth grid over angular cells (x/z, y/z): the nearest depth within
// `margin` cells, so that silhouettes blurred by noise and pose error do not count as free space.
class DepthGrid {
 public:
  DepthGrid(const std::vector<Eigen::Vector3f>& points_camera, double cell, int margin) : cell_(static_cast<float>(cell)) {
    Eigen::Array2f lo = Eigen::Array2f::Constant(std::numeric_limits<float>::max()), hi = -lo;
    for (const auto& p : points_camera) {
      if (!in_view(p)) continue;
      const Eigen::Array2f uv(p.x() / p.z(), p.y() / p.z());
      lo = lo.min(uv);
      hi = hi.max(uv);
    }
    if ((hi < lo).any()) return;
    origin_ = lo;
    width_ = static_cast<int>((hi.x() - lo.x()) / cell_) + 1;
    height_ = static_cast<int>((hi.y() - lo.y()) / cell_) + 1;
    depth_.assign(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_), std::numeric_limits<float>::quiet_NaN());
    for (const auto& p : points_camera) {
      if (!in_view(p)) continue;
      float& d = depth_[static_cast<std::size_t>(index(p))];
      if (!(d <= p.z())) d = p.z();
    }
    min_filter(margin, true);
    min_filter(margin, false);
  }
  // Within 76 degrees of the optical axis (wider than any depth sensor): a point at a grazing
  // angle or at z ~ 0 cannot stretch the grid without bound.
  static bool in_view(const Eigen::Vector3f& p) {
    constexpr float kMaxTangent = 4.0f;
    return p.z() > 0 && p.allFinite() && std::abs(p.x()) <= kMaxTangent * p.z() && std::abs(p.y()) <= kMaxTangent * p.z();
  }
  // Nearest measured depth in the cell of p, NaN when nothing was measured there.
  float depth_at(const Eigen::Vector3f& p) const {
    const int i = p.z() > 0 ? index(p) : -1;
    return i >= 0 ? depth_[static_cast<std::size_t>(i)] : std::numeric_limits<float>::quiet_NaN();
  }

 private:
  int index(const Eigen::Vector3f& p) const {
    const int u = static_cast<int>(std::floor((p.x() / p.z() - origin_.x()) / cell_));
    const int v = static_cast<int>(std::floor((p.y() / p.z() - origin_.y()) / cell_));
    return u < 0 || v < 0 || u >= width_ || v >= height_ ? -1 : v * width_ + u;
  }
  // One pass of a separable min filter (NaN: nothing measured), along rows or columns.
  void min_filter(int radius, bool along_rows) {
    const int lines = along_rows ? height_ : width_, length = along_rows ? width_ : height_;
    std::vector<float> line(static_cast<std::size_t>(length));
    for (int l = 0; l < lines; ++l) {
      const auto at = [&](int i) -> float& {
        return depth_[static_cast<std::size_t>(along_rows ? l * width_ + i : i * width_ + l)];
      };
      for (int i = 0; i < length; ++i) line[static_cast<std::size_t>(i)] = at(i);
      for (int i = 0; i < length; ++i) {
        float m = std::numeric_limits<float>::quiet_NaN();
        for (int j = std::max(0, i - radius); j <= std::min(length - 1, i + radius); ++j)
          if (!(m <= line[static_cast<std::size_t>(j)])) m = std::isnan(line[static_cast<std::size_t>(j)]) ? m : line[static_cast<std::size_t>(j)];
        at(i) = m;
      }
    }
  }
  float cell_;
  Eigen::Array2f origin_ = Eigen::Array2f::Zero();
  int width_ = 0, height_ = 0;
  std::vector<float> depth_;
};

// T_world_object of a float camera-frame pose, its rotation re-orthonormalized.
Pose world_pose(const Eigen::Matrix4f& T_camera_object_f, const Pose& T_world_camera) {
  Pose T_camera_object = Pose::Identity();
  T_camera_object.matrix() = T_camera_object_f.cast<double>();
  T_camera_object.linear() = Eigen::Quaterniond(T_camera_object.linear()).normalized().toRotationMatrix();
  return T_world_camera * T_camera_object;
}

Detection to_detection(const Scored& w, int segment_id, const Pose& T_world_camera) {
  Detection d;
  d.segment_id = segment_id;
  d.T_world_object = world_pose(w.T_camera_object, T_world_camera);
  d.score = w.score();
  d.inlier_ratio = w.inlier_ratio;
  d.coverage = w.coverage;
  d.free_space_violation = w.free_space_violation;
  d.rmse = w.rmse;
  return d;
}

}  // namespace

struct CvfhCrhIcpEstimator::Impl {
  // The Scene in the camera frame: the floor plane and the capture's depth grid.
  struct CameraScene {
    std::optional<Eigen::Vector4f> floor_camera;  // n_c = R^T n_w, d_c = n_w . t + d_w
    std::optional<DepthGrid> capture;
    CameraScene(const Scene& scene, const Pose& T_world_camera, const EstimatorParams& params) {
      if (scene.floor_world) {
        const Eigen::Vector3d n = scene.floor_world->head<3>();
        const Eigen::Vector3d n_camera = T_world_camera.linear().transpose() * n;
        floor_camera = Eigen::Vector4d(n_camera.x(), n_camera.y(), n_camera.z(),
                                       n.dot(T_world_camera.translation()) + scene.floor_world->w()).cast<float>();
      }
      if (!scene.points_camera.empty()) capture.emplace(scene.points_camera, params.free_space_cell, params.free_space_margin);
    }
    const DepthGrid* grid() const { return capture ? &*capture : nullptr; }
  };

  ViewDatabase db;
  EstimatorParams params;
  std::vector<std::pair<int, int>> entries;  // FLANN row -> (view, descriptor)
  std::vector<float> signatures;             // row-major, 308 per row
  std::unique_ptr<flann::Index<flann::L1<float>>> index;
  std::unique_ptr<PointToPointIcp> model_icp;  // ICP onto the model points, kd-tree built once
  SurfaceSample full_surface;    // all model points: final refinement, known poses
  SurfaceSample coarse_surface;  // at most score_points of them: every hypothesis
  std::array<Eigen::Matrix4f, 3> flips;        // T_object_flipped: half turns about the principal axes
  std::optional<PpfMatcher> ppf;                // with a point-pair source
  std::vector<Eigen::Vector3f> ppf_probe;       // model points that tell which segment a pose covers
  std::optional<NearestNeighbors> surface_index;  // over the oriented surface: each fit point's model normal
  OrientedPoints surface_probe;                   // an even subsample of it: where the surface may move
  std::vector<std::string> warnings;

  // Whether the model under the two poses is apart: some probe point posed by one lies more
  // than ambiguity_distance x the diameter from the surface posed by the other (either way).
  // Poses related by a symmetry of the part put the same surface in the same place.
  bool apart(const Eigen::Matrix4f& a, const Eigen::Matrix4f& b) const {
    const float limit = static_cast<float>(params.ambiguity_distance * db.object_diameter());
    const Eigen::Matrix4f a_to_b = b.inverse() * a, b_to_a = a.inverse() * b;
    for (const auto& q : coarse_surface.points)
      for (const Eigen::Matrix4f* T : {&a_to_b, &b_to_a})
        if (model_icp->nearest_squared_distance((*T * q.homogeneous()).head<3>(), limit) > limit * limit) return true;
    return false;
  }

  // Beyond the paper: how far the fit lets the model move. The inliers' point-to-plane
  // residuals r_i = n_i . (p_i - q_i) (model frame; q_i, n_i the nearest oriented surface
  // point) give the information H = sum J_i J_i^T, J_i = (p_i x n_i, n_i), of a small motion
  // (rotation w, translation t) of the model, and the covariance sigma^2 H^-1 with sigma^2 the
  // residuals' variance. A model surface point x with normal n moves along n by a . (w, t),
  // a = (x x n, n): its variance is a^T C a. Sets d.pose_sigma to the largest such standard
  // deviation over surface_probe and returns the motion of uncertainty_sigmas of them
  // towards that point (zero when the fit is not computed).
  Eigen::Matrix<double, 6, 1> pose_uncertainty(const std::vector<Eigen::Vector3f>& points_world, Detection& d) const {
    Eigen::Matrix<double, 6, 1> worst = Eigen::Matrix<double, 6, 1>::Zero();
    if (!surface_index) return worst;
    const Eigen::Isometry3f T_object_world = d.T_world_object.inverse().cast<float>();
    const auto& normals = db.oriented_surface().normals;
    const auto reach = static_cast<float>(params.inlier_distance);
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    double sum2 = 0;
    int n = 0;
    for (const auto& p_world : points_world) {
      const Eigen::Vector3f p = T_object_world * p_world;
      const auto hit = surface_index->nearest(p, reach);
      if (!(hit.squared_distance <= reach * reach)) continue;
      const Eigen::Vector3d normal = normals[hit.index].cast<double>(), q = p.cast<double>();
      Eigen::Matrix<double, 6, 1> J;
      J << q.cross(normal), normal;
      H += J * J.transpose();
      const double r = normal.dot(q - hit.point.cast<double>());
      sum2 += r * r;
      ++n;
    }
    if (n <= 6) return worst;
    // Directions the inliers do not constrain at all (beyond 1e-9 of the best-constrained one)
    // are a symmetry when they move no surface point along its normal, unbounded otherwise.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eigen(H);
    const Eigen::Matrix<double, 6, 1> lambda = eigen.eigenvalues().cwiseMax(1e-9 * eigen.eigenvalues().maxCoeff());
    const Eigen::Matrix<double, 6, 6> C =
        (sum2 / (n - 6)) * eigen.eigenvectors() * lambda.cwiseInverse().asDiagonal() * eigen.eigenvectors().transpose();
    double largest = 0;
    for (std::size_t i = 0; i < surface_probe.size(); ++i) {
      const Eigen::Vector3d x = surface_probe.points[i].cast<double>(), normal = surface_probe.normals[i].cast<double>();
      Eigen::Matrix<double, 6, 1> a;
      a << x.cross(normal), normal;
      const double variance = a.dot(C * a);
      if (variance > largest) {
        largest = variance;
        worst = C * a / std::sqrt(variance);  // moves x along n by one standard deviation
      }
    }
    d.pose_sigma = std::sqrt(largest);
    return params.uncertainty_sigmas * worst;
  }

  // pose_uncertainty(), and where uncertainty_sigmas x pose_sigma exceeds ambiguity_distance x
  // the diameter, the two poses moved that way as alternatives: by that much, at most half the
  // diameter (an unconstrained motion fits equally well by any amount).
  void flag_uncertain(const std::vector<Eigen::Vector3f>& points_world, Detection& d) const {
    const auto motion = pose_uncertainty(points_world, d);
    const double reach = params.uncertainty_sigmas * d.pose_sigma, diameter = db.object_diameter();
    if (params.uncertainty_sigmas > 0 && reach > params.ambiguity_distance * diameter)
      for (const double sign : {1.0, -1.0})
        d.alternatives.push_back(moved(d.T_world_object, sign * std::min(1.0, 0.5 * diameter / reach) * motion));
  }

  // The pose moved by the small motion (w, t) of the model (object frame).
  static Pose moved(const Pose& T_world_object, const Eigen::Matrix<double, 6, 1>& motion) {
    Pose T_object_moved = Pose::Identity();
    const Eigen::Vector3d w = motion.head<3>();
    if (w.norm() > 0) T_object_moved.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
    T_object_moved.translation() = motion.tail<3>();
    return T_world_object * T_object_moved;
  }

  // Point-pair poses over all the segments' points (camera frame), most votes first.
  std::vector<PpfPose> ppf_poses(const std::vector<Segment>& segments, const Pose& T_world_camera) const {
    if (!ppf) return {};
    const Eigen::Isometry3f T_camera_world = T_world_camera.inverse().cast<float>();
    std::vector<Eigen::Vector3f> points;
    for (const auto& s : segments)
      for (const auto& p : s.points) points.push_back(T_camera_world * p);
    const auto scene = estimate_normals(points, params.ppf_normal_radius * db.object_diameter(), Eigen::Vector3f::Zero(),
                                        params.num_threads);
    return ppf->match(scene);
  }

  // Each point-pair pose becomes a hypothesis of the segment holding most of its posed probe
  // points (within inlier_distance; at least a tenth of them); each segment keeps its
  // ppf_poses_per_segment best-voted ones.
  std::vector<std::vector<Hypothesis>> assign_ppf(const std::vector<PpfPose>& poses,
                                                  const std::vector<std::vector<Eigen::Vector3f>>& clouds,
                                                  const std::vector<std::unique_ptr<PointToPointIcp>>& segment_index) const {
    std::vector<std::vector<Hypothesis>> out(clouds.size());
    if (poses.empty()) return out;
    std::vector<Eigen::Vector3f> centroids(clouds.size(), Eigen::Vector3f::Zero());
    for (std::size_t k = 0; k < clouds.size(); ++k) {
      for (const auto& p : clouds[k]) centroids[k] += p;
      if (!clouds[k].empty()) centroids[k] /= static_cast<float>(clouds[k].size());
    }
    std::vector<int> owner(poses.size(), -1);
    const auto reach = static_cast<float>(params.inlier_distance);
    binpick::detail::parallel_for(static_cast<int>(poses.size()), params.num_threads, [&](int i) {
      const Eigen::Matrix4f& T = poses[static_cast<std::size_t>(i)].T_scene_model;
      std::vector<Eigen::Vector3f> posed;
      Eigen::Vector3f centre = Eigen::Vector3f::Zero();
      for (const auto& q : ppf_probe) {
        posed.push_back((T * q.homogeneous()).head<3>());
        centre += posed.back();
      }
      centre /= static_cast<float>(posed.size());
      int most = std::max(1, static_cast<int>(std::ceil(0.1 * static_cast<double>(posed.size())))) - 1;
      for (std::size_t k = 0; k < clouds.size(); ++k) {
        if ((centroids[k] - centre).norm() > db.object_diameter() || clouds[k].empty()) continue;
        int on = 0;
        for (const auto& p : posed) on += segment_index[k]->any_within(p, reach);
        if (on > most) most = on, owner[static_cast<std::size_t>(i)] = static_cast<int>(k);
      }
    });
    for (std::size_t i = 0; i < poses.size(); ++i) {
      if (owner[i] < 0) continue;
      auto& mine = out[static_cast<std::size_t>(owner[i])];
      if (static_cast<int>(mine.size()) < params.ppf_poses_per_segment) mine.push_back({owner[i], -1, poses[i].T_scene_model});
    }
    return out;
  }

  std::vector<Hypothesis> hypotheses_for(int segment, const std::vector<Eigen::Vector3f>& points_camera) const {
    std::vector<Hypothesis> out;
    const auto d = compute_global_descriptors(points_camera, db.params().descriptors);
    const int k = std::min<int>(params.nearest_views, static_cast<int>(entries.size()));
    for (std::size_t s = 0; s < d.size(); ++s) {
      std::vector<float> query(d.signatures[s].begin(), d.signatures[s].end());
      flann::Matrix<float> q(query.data(), 1, 308);
      std::vector<std::vector<std::size_t>> nearest;
      std::vector<std::vector<float>> distances;
      index->knnSearch(q, nearest, distances, k, flann::SearchParams(-1));
      for (std::size_t m = 0; m < nearest[0].size(); ++m) {
        const auto [v, dv] = entries[nearest[0][m]];
        const ModelView& view = db.views()[static_cast<std::size_t>(v)];
        // CRH alignment (Aldoma et al. 2011): rolls about the view axis that align the
        // view's descriptor centroid and roll histogram with the segment's.
        const auto& vd = view.descriptors;
        const std::size_t kv = static_cast<std::size_t>(dv);
        const Eigen::Vector3d c_segment = d.centroids[s].cast<double>(), c_view = vd.centroids[kv].cast<double>();
        std::vector<double> rolls = crh_roll_peaks(d.roll_histograms[s], vd.roll_histograms[kv]);
        const int extra = params.extra_rolls >= 0 ? params.extra_rolls : ppf ? 0 : 11;
        if (static_cast<int>(m) < params.extra_roll_views && !rolls.empty())
          for (int e = 1; e <= extra; ++e) rolls.push_back(rolls[0] + 2 * M_PI * e / (extra + 1));
        for (double roll : rolls) {
          const Eigen::Matrix4d T_segment_view = roll_transform(c_segment, c_view, roll);
          out.push_back({segment, v, (T_segment_view * view.T_camera_object.matrix()).cast<float>()});
        }
      }
    }
    return out;
  }

  // Of the model surface that the camera would see under the hypothesis (a z-buffer of the
  // model points): the fraction with a segment point within inlier_distance (coverage; a pose
  // that explains the segment but shows surface the sensor did not see scores low), and the
  // fraction where the capture measured something farther behind (free-space violation).
  void score_visible_surface(const Eigen::Matrix4f& T_camera_object, const PointToPointIcp& segment_index,
                             const DepthGrid* capture, const SurfaceSample& surface, Scored& s) const {
    s.coverage = s.free_space_violation = 0.0;
    const auto& model = surface.points;
    const Eigen::Vector3f centre = T_camera_object.block<3, 1>(0, 3);
    if (!(centre.z() > 0)) return;
    // Cells of one sample spacing x 1.5 at the object's depth, over the object's angular extent.
    const float cell = static_cast<float>(1.5 * surface.spacing) / centre.z();
    const float half_extent = static_cast<float>(db.object_diameter()) / centre.z();
    const int side = 2 * static_cast<int>(std::ceil(half_extent / cell)) + 3;
    std::vector<float> depth(static_cast<std::size_t>(side * side), std::numeric_limits<float>::max());
    std::vector<Eigen::Vector3f> posed(model.size());
    std::vector<int> cell_of(model.size(), -1);
    const float u0 = centre.x() / centre.z(), v0 = centre.y() / centre.z();
    for (std::size_t i = 0; i < model.size(); ++i) {
      posed[i] = (T_camera_object * model[i].homogeneous()).head<3>();
      if (!(posed[i].z() > 0)) continue;
      const int u = static_cast<int>(std::floor((posed[i].x() / posed[i].z() - u0) / cell)) + side / 2;
      const int v = static_cast<int>(std::floor((posed[i].y() / posed[i].z() - v0) / cell)) + side / 2;
      if (u < 0 || v < 0 || u >= side || v >= side) continue;
      cell_of[i] = v * side + u;
      float& d = depth[static_cast<std::size_t>(cell_of[i])];
      d = std::min(d, posed[i].z());
    }
    const float front = static_cast<float>(params.inlier_distance);
    const float behind = static_cast<float>(params.free_space_tolerance);
    const auto is_visible = [&](std::size_t i) {
      return cell_of[i] >= 0 && posed[i].z() <= depth[static_cast<std::size_t>(cell_of[i])] + front;
    };
    // Counted on an even subsample of at most max_counted of the visible points.
    int visible = 0, covered = 0, violated = 0;
    for (std::size_t i = 0; i < model.size(); ++i) visible += is_visible(i);
    const int stride = visible <= surface.max_counted ? 1 : (visible - 1) / surface.max_counted + 1;
    visible = 0;
    for (std::size_t i = 0, shown = 0; i < model.size(); ++i) {
      if (!is_visible(i) || shown++ % static_cast<std::size_t>(stride) != 0) continue;
      ++visible;
      covered += segment_index.any_within(posed[i], front);
      if (capture) violated += capture->depth_at(posed[i]) > posed[i].z() + behind;  // false for NaN
    }
    if (visible == 0) return;
    s.coverage = static_cast<double>(covered) / visible;
    s.free_space_violation = static_cast<double>(violated) / visible;
  }

  // A piece of a split segment needs the coverage that let it be split.
  bool acceptable(const Scored& s, bool piece = false) const {
    return s.inlier_ratio >= params.min_inlier_ratio &&
           s.coverage >= (piece ? std::max(params.min_coverage, params.split_min_coverage) : params.min_coverage) &&
           s.free_space_violation <= params.max_free_space_violation;
  }

  // The fraction of (every 4th of) the model points more than floor_tolerance below the floor
  // (camera frame plane).
  double below_floor(const Eigen::Matrix4f& T_camera_object, const Eigen::Vector4f& floor_camera,
                     const SurfaceSample& surface) const {
    const auto& model = surface.points;
    int below = 0, checked = 0;
    for (std::size_t i = 0; i < model.size(); i += 4, ++checked) {
      const Eigen::Vector3f p = (T_camera_object * model[i].homogeneous()).head<3>();
      below += floor_camera.head<3>().dot(p) + floor_camera.w() < -static_cast<float>(params.floor_tolerance);
    }
    return checked > 0 ? static_cast<double>(below) / checked : 0.0;
  }

  // ICP of a hypothesis on `icp_points` of the segment, then the inlier ratio (the fraction
  // of `segment_camera` the posed model explains) and the inliers' RMSE.
  Scored align(const Eigen::Matrix4f& T_camera_object, const std::vector<Eigen::Vector3f>& icp_points,
               const std::vector<Eigen::Vector3f>& segment_camera, int iterations, double max_distance) const {
    // ICP of the segment onto the model (the model's kd-tree was built once).
    IcpParams icp_params;
    icp_params.max_iterations = iterations;
    icp_params.max_distance = max_distance;
    const IcpResult icp = model_icp->align(icp_points, T_camera_object.inverse(), icp_params);
    Scored s;
    s.T_camera_object = icp.T_target_source.inverse();
    int inliers = 0;
    double sum2 = 0;
    const float limit2 = static_cast<float>(params.inlier_distance * params.inlier_distance);
    for (const auto& p : segment_camera) {
      const float d2 = model_icp->nearest_squared_distance((icp.T_target_source * p.homogeneous()).head<3>(),
                                                           static_cast<float>(params.inlier_distance));
      if (d2 <= limit2) {
        ++inliers;
        sum2 += d2;
      }
    }
    s.inlier_ratio = segment_camera.empty() ? 0.0 : static_cast<double>(inliers) / static_cast<double>(segment_camera.size());
    s.rmse = inliers > 0 ? std::sqrt(sum2 / inliers) : 0.0;
    return s;
  }

  // align(), then the coverage (`segment_index` over the segment's points) and free space of
  // the `surface` sample, and the floor check.
  Scored refine(const Eigen::Matrix4f& T_camera_object, const std::vector<Eigen::Vector3f>& icp_points,
                const std::vector<Eigen::Vector3f>& segment_camera, const PointToPointIcp& segment_index,
                const std::optional<Eigen::Vector4f>& floor_camera, const DepthGrid* capture, const SurfaceSample& surface,
                int iterations, double max_distance) const {
    Scored s = align(T_camera_object, icp_points, segment_camera, iterations, max_distance);
    score_visible_surface(s.T_camera_object, segment_index, capture, surface, s);
    // Through the floor: impossible. Free space only weights the score here (a coarse pose
    // violates some); acceptable() rejects the final pose.
    if (floor_camera && below_floor(s.T_camera_object, *floor_camera, surface) > params.max_below_floor)
      s.inlier_ratio = s.coverage = 0.0;
    return s;
  }

  // Beyond the paper: a segment that no pose explains whole (inlier ratio below
  // min_inlier_ratio) while its best pose shows split_min_coverage of the surface it should
  // show (and no free-space violation) is taken for touching objects, as in a pile of
  // profiles that no segmenter cuts apart: it is split into that pose's inliers and the rest,
  // each estimated again. Both pieces keep the segment's id and hold split_min_share of its points.
  void split(const Segment& segment, const std::vector<Eigen::Vector3f>& points_camera, const Scored& best,
             std::vector<Segment>& pieces) const {
    if (best.coverage < params.split_min_coverage || best.free_space_violation > params.max_free_space_violation) return;
    const Eigen::Matrix4f T_object_camera = best.T_camera_object.inverse();
    const float limit2 = static_cast<float>(params.inlier_distance * params.inlier_distance);
    Segment explained, rest;
    explained.id = rest.id = segment.id;
    for (std::size_t i = 0; i < points_camera.size(); ++i) {
      const Eigen::Vector3f p = (T_object_camera * points_camera[i].homogeneous()).head<3>();
      (model_icp->nearest_squared_distance(p, static_cast<float>(params.inlier_distance)) <= limit2 ? explained : rest)
          .points.push_back(segment.points[i]);
    }
    const double least = params.split_min_share * static_cast<double>(segment.points.size());
    if (static_cast<double>(explained.points.size()) < least || static_cast<double>(rest.points.size()) < least) return;
    pieces.push_back(std::move(explained));
    pieces.push_back(std::move(rest));
  }

  // The objects found in the pieces of one split segment, refined together: each point goes to
  // the posed model nearest to it (within refine_max_distance), and each pose is refined on its
  // own points, as in the final refinement; a refined pose that is no longer acceptable is
  // left as it was. The pieces' boundary, cut along a first pose fit to several objects, gave
  // points of one object to the other.
  void share_out(const Segment& segment, const Pose& T_world_camera, const CameraScene& camera_scene,
                 std::vector<Detection>& detections) const {
    std::vector<std::size_t> found;
    for (std::size_t i = 0; i < detections.size(); ++i)
      if (detections[i].segment_id == segment.id) found.push_back(i);
    if (found.size() < 2) return;
    const Eigen::Isometry3f T_camera_world = T_world_camera.inverse().cast<float>();
    std::vector<Eigen::Matrix4f> T_object_camera;
    for (std::size_t i : found)
      T_object_camera.push_back((detections[i].T_world_object.inverse() * T_world_camera).matrix().cast<float>());
    std::vector<std::vector<Eigen::Vector3f>> own(found.size());
    const float reach = static_cast<float>(params.refine_max_distance);
    for (const auto& q : segment.points) {
      const Eigen::Vector3f p = T_camera_world * q;
      std::size_t nearest = found.size();
      float best = reach * reach;
      for (std::size_t k = 0; k < found.size(); ++k) {
        const float d2 = model_icp->nearest_squared_distance((T_object_camera[k] * p.homogeneous()).head<3>(), reach);
        if (d2 <= best) best = d2, nearest = k;
      }
      if (nearest < found.size()) own[nearest].push_back(p);
    }
    binpick::detail::parallel_for(static_cast<int>(found.size()), params.num_threads, [&](int j) {
      const auto k = static_cast<std::size_t>(j);
      if (own[k].size() < 3) return;
      const PointToPointIcp own_index(own[k]);
      const Scored s = refine(T_object_camera[k].inverse(), evenly_thinned(own[k], params.refine_points), own[k], own_index,
                              camera_scene.floor_camera, camera_scene.grid(), full_surface, params.refine_iterations,
                              params.refine_max_distance);
      if (!acceptable(s, true)) return;
      Detection& d = detections[found[k]];
      Detection shared = to_detection(s, segment.id, T_world_camera);
      shared.view = d.view;
      shared.alternatives = std::move(d.alternatives);
      d = std::move(shared);
    });
  }

  // Estimation with its split rounds: the pieces of segments that hold touching objects are
  // estimated again, up to split_rounds times.
  EstimationResult estimate_rounds(const std::vector<Segment>& segments, const Pose& T_world_camera,
                                   const CameraScene& camera_scene, bool cvfh, const std::vector<PpfPose>& ppf_poses) const {
    std::vector<Segment> pieces;
    EstimationResult result = estimate_round(segments, T_world_camera, camera_scene, cvfh, ppf_poses, false,
                                             params.split_rounds > 0 ? &pieces : nullptr);
    for (int round = 1; round <= params.split_rounds && !pieces.empty(); ++round) {
      std::vector<Segment> next;
      const auto more = estimate_round(pieces, T_world_camera, camera_scene, cvfh, ppf_poses, true,
                                       round < params.split_rounds ? &next : nullptr);
      result.detections.insert(result.detections.end(), more.detections.begin(), more.detections.end());
      result.hypotheses += more.hypotheses;
      result.descriptor_seconds += more.descriptor_seconds;
      result.icp_seconds += more.icp_seconds;
      pieces = std::move(next);
    }
    return result;
  }

  // A round's segments in the camera frame and their hypotheses: all points, an even
  // subsample for the coarse ICP (icp_points) and one for the fine (refine_points), an index.
  struct RoundData {
    std::vector<std::vector<Eigen::Vector3f>> clouds, coarse, fine;
    std::vector<std::unique_ptr<PointToPointIcp>> segment_index;
    std::vector<Hypothesis> hypotheses;
    std::vector<Scored> scored;  // per hypothesis; those screened out score 0
    const CameraScene* scene = nullptr;

    Scored refine_coarse(const Impl& im, const Hypothesis& h, const Eigen::Matrix4f& T, int iterations) const {
      const auto g = static_cast<std::size_t>(h.segment);
      return im.refine(T, coarse[g], coarse[g], *segment_index[g], scene->floor_camera, scene->grid(), im.coarse_surface, iterations,
                       im.params.icp_max_distance);
    }
  };

  // Stage 1, per segment in parallel: camera-frame points, descriptors, matches, CRH rolls;
  // and the point-pair poses given to the segments that hold them.
  RoundData prepare_round(const std::vector<Segment>& segments, const Pose& T_world_camera, const CameraScene& camera_scene, bool cvfh,
                          const std::vector<PpfPose>& ppf_poses) const {
    const Eigen::Isometry3f T_camera_world = T_world_camera.inverse().cast<float>();
    RoundData d;
    d.scene = &camera_scene;
    const std::size_t n = segments.size();
    d.clouds.resize(n), d.coarse.resize(n), d.fine.resize(n), d.segment_index.resize(n);
    std::vector<std::vector<Hypothesis>> per_segment(n);
    binpick::detail::parallel_for(static_cast<int>(n), params.num_threads, [&](int s) {
      const auto k = static_cast<std::size_t>(s);
      for (const auto& p : segments[k].points) d.clouds[k].push_back(T_camera_world * p);
      const std::size_t step = std::max<std::size_t>(1, d.clouds[k].size() / static_cast<std::size_t>(params.icp_points));
      for (std::size_t i = 0; i < d.clouds[k].size(); i += step) d.coarse[k].push_back(d.clouds[k][i]);
      d.fine[k] = evenly_thinned(d.clouds[k], params.refine_points);
      d.segment_index[k] = std::make_unique<PointToPointIcp>(d.clouds[k]);
      if (cvfh) per_segment[k] = hypotheses_for(s, d.clouds[k]);
    });
    const auto from_ppf = assign_ppf(ppf_poses, d.clouds, d.segment_index);
    for (std::size_t k = 0; k < n; ++k) per_segment[k].insert(per_segment[k].end(), from_ppf[k].begin(), from_ppf[k].end());
    for (const auto& h : per_segment) d.hypotheses.insert(d.hypotheses.end(), h.begin(), h.end());
    return d;
  }

  // Stage 2, per hypothesis in parallel: coarse ICP and scoring. The budget: every hypothesis
  // first gets screen_iterations of ICP and its score; per segment only the screen_keep best
  // go on to the rest of the iterations and the scoring.
  void screen_hypotheses(RoundData& d, std::size_t segments) const {
    const int H = static_cast<int>(d.hypotheses.size());
    std::vector<bool> kept(d.hypotheses.size(), true);
    d.scored.assign(d.hypotheses.size(), Scored{});
    // `iterations` more of ICP for the kept hypotheses and their scores; then, per segment,
    // only the `keep` best stay kept (0: all).
    const auto round = [&](int iterations, int keep) {
      binpick::detail::parallel_for(H, params.num_threads, [&](int i) {
        const auto k = static_cast<std::size_t>(i);
        if (!kept[k]) return;
        Hypothesis& h = d.hypotheses[k];
        d.scored[k] = d.refine_coarse(*this, h, h.T_camera_object, iterations);
        h.T_camera_object = d.scored[k].T_camera_object;
      });
      if (keep <= 0) return;
      std::vector<std::vector<int>> of_segment(segments);
      for (int i = 0; i < H; ++i)
        if (kept[static_cast<std::size_t>(i)]) of_segment[static_cast<std::size_t>(d.hypotheses[static_cast<std::size_t>(i)].segment)].push_back(i);
      for (auto& c : of_segment) {
        std::stable_sort(c.begin(), c.end(), [&](int a, int b) {
          return d.scored[static_cast<std::size_t>(a)].score() > d.scored[static_cast<std::size_t>(b)].score();
        });
        for (std::size_t j = static_cast<std::size_t>(keep); j < c.size(); ++j) {
          kept[static_cast<std::size_t>(c[j])] = false;
          d.scored[static_cast<std::size_t>(c[j])] = Scored{};
        }
      }
    };
    int iterations = params.icp_iterations;
    if (params.screen_keep > 0 && params.screen_iterations < iterations) {
      round(params.screen_iterations, params.screen_keep);
      iterations -= params.screen_iterations;
    }
    round(iterations, 0);
  }

  // The candidates per segment: highest score (most of the segment explained, most of the
  // surface the model should show seen: most inliers, fewest outliers), ties by index.
  std::vector<std::vector<int>> best_candidates(const RoundData& d, std::size_t segments) const {
    std::vector<std::vector<int>> candidates(segments);
    for (std::size_t i = 0; i < d.hypotheses.size(); ++i)
      candidates[static_cast<std::size_t>(d.hypotheses[i].segment)].push_back(static_cast<int>(i));
    for (auto& c : candidates) {
      std::stable_sort(c.begin(), c.end(), [&](int a, int b) {
        return d.scored[static_cast<std::size_t>(a)].score() > d.scored[static_cast<std::size_t>(b)].score();
      });
      if (c.size() > static_cast<std::size_t>(params.refine_candidates)) c.resize(static_cast<std::size_t>(params.refine_candidates));
    }
    return candidates;
  }

  // Stage 2b: the near-symmetric flips of the best candidates (half turns about the model's
  // principal axes), which a partial view of a box-like part hardly tells apart, compete as
  // hypotheses of their own.
  void add_flipped_candidates(RoundData& d, const std::vector<std::vector<int>>& candidates) const {
    const std::size_t first = d.hypotheses.size();
    for (const auto& c : candidates)
      for (int i : c)
        for (const Eigen::Matrix4f& flip : flips) {
          const Hypothesis h = d.hypotheses[static_cast<std::size_t>(i)];  // a copy: push_back may reallocate
          d.hypotheses.push_back({h.segment, h.view, d.scored[static_cast<std::size_t>(i)].T_camera_object * flip});
        }
    d.scored.resize(d.hypotheses.size());
    binpick::detail::parallel_for(static_cast<int>(d.hypotheses.size() - first), params.num_threads, [&](int j) {
      const std::size_t i = first + static_cast<std::size_t>(j);
      d.scored[i] = d.refine_coarse(*this, d.hypotheses[i], d.hypotheses[i].T_camera_object, params.icp_iterations);
    });
  }

  // Stage 3 for one segment: a finer ICP of its best candidates on all points; the best score
  // wins, and candidates within score_tie of it are ties, broken by the lower RMSE (usually the
  // same pose basin: the more exact fit). Then the winner's near-symmetric flips, refined the
  // same way, compete, and those that do as well are its alternatives. Returns the winning
  // hypothesis (-1: none) with its refinement in `final` and its alternatives.
  int refine_segment(const RoundData& d, std::size_t k, const std::vector<int>& candidates, bool split_pieces, Scored& final,
                     std::vector<Eigen::Matrix4f>& alternatives) const {
    const CameraScene& scene = *d.scene;
    std::vector<Scored> refined;
    std::vector<int> source;  // the hypothesis each refined candidate came from
    const auto refine_fine = [&](const Eigen::Matrix4f& T, int from) {
      refined.push_back(refine(T, d.fine[k], d.clouds[k], *d.segment_index[k], scene.floor_camera, scene.grid(), full_surface,
                               params.refine_iterations, params.refine_max_distance));
      source.push_back(from);
    };
    for (int c : candidates) refine_fine(d.scored[static_cast<std::size_t>(c)].T_camera_object, c);
    double top = 0.0;
    // The winner among the acceptable candidates (all of them when none is); sets `top`.
    const auto select = [&] {
      std::vector<bool> eligible(refined.size());
      for (std::size_t c = 0; c < refined.size(); ++c) eligible[c] = acceptable(refined[c], split_pieces);
      if (std::none_of(eligible.begin(), eligible.end(), [](bool e) { return e; })) eligible.assign(refined.size(), true);
      top = 0.0;
      for (std::size_t c = 0; c < refined.size(); ++c)
        if (eligible[c]) top = std::max(top, refined[c].score());
      int winner = -1;
      for (std::size_t c = 0; c < refined.size(); ++c) {
        if (!eligible[c] || refined[c].score() < top - params.score_tie) continue;
        if (winner < 0 || refined[c].rmse < refined[static_cast<std::size_t>(winner)].rmse) winner = static_cast<int>(c);
      }
      return winner;
    };
    int winner = select();
    if (winner < 0) return -1;
    if (params.flip_candidates && acceptable(refined[static_cast<std::size_t>(winner)], split_pieces)) {
      const Eigen::Matrix4f T = refined[static_cast<std::size_t>(winner)].T_camera_object;
      for (const Eigen::Matrix4f& flip : flips) refine_fine(T * flip, source[static_cast<std::size_t>(winner)]);
      winner = select();
    }
    final = refined[static_cast<std::size_t>(winner)];
    // Honest ambiguity: acceptable candidates within ambiguity_margin of the best score that
    // put the model elsewhere (not a symmetry of the part).
    std::vector<Eigen::Matrix4f> distinct{final.T_camera_object};
    for (std::size_t c = 0; c < refined.size(); ++c) {
      if (!acceptable(refined[c], split_pieces) || refined[c].score() < top - params.ambiguity_margin) continue;
      const auto& T = refined[c].T_camera_object;
      if (std::all_of(distinct.begin(), distinct.end(), [&](const Eigen::Matrix4f& K) { return apart(T, K); })) {
        distinct.push_back(T);
        alternatives.push_back(T);
      }
    }
    return source[static_cast<std::size_t>(winner)];
  }

  // One round of estimation (stages 1-3); the segments that several touching objects may
  // fill go to `pieces` (split()).
  EstimationResult estimate_round(const std::vector<Segment>& segments, const Pose& T_world_camera,
                                  const CameraScene& camera_scene, bool cvfh, const std::vector<PpfPose>& ppf_poses,
                                  bool split_pieces, std::vector<Segment>* pieces) const {
    EstimationResult result;
    if (segments.empty()) return result;
    const std::size_t n = segments.size();
    auto t0 = Clock::now();
    RoundData d = prepare_round(segments, T_world_camera, camera_scene, cvfh, ppf_poses);
    result.descriptor_seconds = seconds_since(t0);

    t0 = Clock::now();
    screen_hypotheses(d, n);
    std::vector<std::vector<int>> candidates = best_candidates(d, n);
    if (params.flip_candidates) {
      add_flipped_candidates(d, candidates);
      candidates = best_candidates(d, n);
    }
    result.hypotheses = static_cast<int>(d.hypotheses.size());
    std::vector<Scored> final(n);
    std::vector<int> best(n, -1);
    std::vector<std::vector<Eigen::Matrix4f>> alternatives(n);
    binpick::detail::parallel_for(static_cast<int>(n), params.num_threads, [&](int s) {
      const auto k = static_cast<std::size_t>(s);
      best[k] = refine_segment(d, k, candidates[k], split_pieces, final[k], alternatives[k]);
    });
    result.icp_seconds = seconds_since(t0);

    for (std::size_t s = 0; s < n; ++s) {
      if (best[s] < 0) continue;
      if (acceptable(final[s], split_pieces)) {
        Detection det = to_detection(final[s], segments[s].id, T_world_camera);
        det.view = d.hypotheses[static_cast<std::size_t>(best[s])].view;
        for (const auto& T : alternatives[s]) det.alternatives.push_back(world_pose(T, T_world_camera));
        result.detections.push_back(det);
      } else if (pieces) {
        split(segments[s], d.clouds[s], final[s], *pieces);
      }
    }
    return result;
  }

  // The descriptors of every view in one exact (linear) FLANN index: a few hundred
  // signatures, and deterministic.
  void index_descriptors() {
    for (std::size_t v = 0; v < db.views().size(); ++v) {
      const auto& d = db.views()[v].descriptors;
      for (std::size_t k = 0; k < d.size(); ++k) {
        entries.emplace_back(static_cast<int>(v), static_cast<int>(k));
        signatures.insert(signatures.end(), d.signatures[k].begin(), d.signatures[k].end());
      }
    }
    if (entries.empty()) throw InputError("parameter", "views", "the view database holds no descriptor");
    if (db.model_points().empty()) throw InputError("parameter", "views", "the view database has no model points");
    flann::Matrix<float> data(signatures.data(), entries.size(), 308);
    index = std::make_unique<flann::Index<flann::L1<float>>>(data, flann::LinearIndexParams());
    index->buildIndex();
  }

  // The model's half turns about its principal axes through its centroid.
  void principal_flips() {
    const geometry::PrincipalAxes pca = geometry::principal_axes(db.model_points());
    for (int a = 0; a < 3; ++a) {
      Eigen::Isometry3d flip = Eigen::Isometry3d::Identity();
      flip.translate(pca.centroid).rotate(Eigen::AngleAxisd(M_PI, pca.axes.col(a))).translate(-pca.centroid);
      flips[static_cast<std::size_t>(a)] = flip.matrix().cast<float>();
    }
  }

  // The point-pair matcher, unless the part is too small or too thin for it at this
  // resolution (then CVFH + CRH alone, with a warning).
  void prepare_point_pairs() {
    if (params.hypotheses == HypothesisSource::Cvfh) return;
    if (db.oriented_surface().size() < 3) throw InputError("parameter", "views", "the view database has no oriented surface for point-pair features");
    if (params.ppf.sampling > params.ppf_max_sampling) {
      warnings.push_back("the part is too small for point-pair features at the sensor's resolution (sampling " +
                         std::to_string(params.ppf.sampling) + " x its diameter > " + std::to_string(params.ppf_max_sampling) +
                         "): CVFH + CRH hypotheses alone");
      params.hypotheses = HypothesisSource::Cvfh;
      return;
    }
    PpfParams ppf_params = params.ppf;
    ppf_params.num_threads = params.num_threads;
    ppf.emplace(db.oriented_surface(), db.object_diameter(), ppf_params);
    if (ppf->model().size() < static_cast<std::size_t>(params.ppf_min_model_points)) {
      warnings.push_back("the part is too thin for point-pair features (" + std::to_string(ppf->model().size()) +
                         " model points at a " + std::to_string(1000 * ppf->step()) + " mm step): CVFH + CRH hypotheses alone");
      params.hypotheses = HypothesisSource::Cvfh;
      ppf.reset();
      return;
    }
    const auto& model_points = ppf->model().points;
    const std::size_t stride = std::max<std::size_t>(1, model_points.size() / 100);
    for (std::size_t i = 0; i < model_points.size(); i += stride) ppf_probe.push_back(model_points[i]);
  }
};

namespace {

// The estimator's own ranges (the cell's fields are also checked by EstimatorParams::schema()).
void check_estimator_params(const EstimatorParams& params) {
  if (params.nearest_views < 1 || params.icp_iterations < 1 || params.icp_points < 3 || params.score_points < 100 || params.refine_points < 3 || params.screen_keep < 0 ||
      params.screen_iterations < 1 || params.extra_rolls < -1 ||
      params.refine_candidates < 1 || !(params.ambiguity_margin >= 0) || !(params.ambiguity_distance > 0) || !(params.uncertainty_sigmas >= 0) || !(params.ppf_normal_radius > 0) || params.ppf_poses_per_segment < 1 || !(params.icp_max_distance > 0) || !(params.free_space_tolerance > 0) ||
      !(params.free_space_cell > 0) || params.free_space_margin < 0 || !(params.max_free_space_violation >= 0) ||
      !(params.inlier_distance > 0) || params.min_inlier_ratio < 0 || params.min_inlier_ratio > 1 ||
      params.min_coverage < 0 || params.min_coverage > 1 || params.split_rounds < 0 || !(params.split_min_coverage >= 0) ||
      params.split_min_coverage > 1 || !(params.split_min_share > 0) || params.split_min_share > 0.5)
    throw InputError("parameter", "estimator", "nearest_views, icp_iterations, refine_candidates, ppf_poses_per_segment, distances must be > 0, ambiguity_margin and uncertainty_sigmas >= 0, score_points >= 100, refine_points >= 3, screen_iterations >= 1, screen_keep >= 0, extra_rolls >= -1, "
                                               "min_inlier_ratio and min_coverage in [0, 1], split_rounds >= 0, split_min_coverage in [0, 1], split_min_share in (0, 0.5]");
}

}  // namespace

CvfhCrhIcpEstimator::CvfhCrhIcpEstimator(ViewDatabase database, EstimatorParams params)
    : impl_(std::make_unique<Impl>()) {
  check_estimator_params(params);
  impl_->db = std::move(database);
  impl_->params = params;
  impl_->index_descriptors();
  impl_->model_icp = std::make_unique<PointToPointIcp>(impl_->db.model_points());
  impl_->full_surface = {impl_->db.model_points(), impl_->db.params().model_voxel_size};
  impl_->coarse_surface = impl_->full_surface;
  impl_->coarse_surface.max_counted = params.score_points;
  // Its z-buffer: at most 4 x score_points model points, but thinned no further than a cell
  // (1.5 spacings) of the inlier distance: coarser cells merge the two walls of a thin-walled
  // part (a cup lost 0.18 AR).
  while (impl_->coarse_surface.points.size() > 4 * static_cast<std::size_t>(params.score_points) &&
         1.5 * 1.25 * impl_->coarse_surface.spacing <= params.inlier_distance) {
    impl_->coarse_surface.spacing *= 1.25;
    impl_->coarse_surface.points = voxel_downsample(impl_->db.model_points(), impl_->coarse_surface.spacing);
  }
  const OrientedPoints& oriented = impl_->db.oriented_surface();
  if (oriented.size() >= 7) {
    impl_->surface_index.emplace(oriented.points);
    const std::size_t stride = std::max<std::size_t>(1, oriented.size() / 500);
    for (std::size_t i = 0; i < oriented.size(); i += stride) {
      impl_->surface_probe.points.push_back(oriented.points[i]);
      impl_->surface_probe.normals.push_back(oriented.normals[i]);
    }
  }
  impl_->principal_flips();
  impl_->prepare_point_pairs();
}

const std::vector<std::pair<std::string, HypothesisSource>>& hypothesis_names() {
  static const std::vector<std::pair<std::string, HypothesisSource>> names{
      {"cvfh", HypothesisSource::Cvfh}, {"ppf", HypothesisSource::Ppf}, {"cvfh+ppf", HypothesisSource::CvfhAndPpf}};
  return names;
}

HypothesisSource hypothesis_source_from_string(const std::string& name) {
  for (const auto& [text, source] : hypothesis_names())
    if (text == name) return source;
  throw InputError("parameter", "recognition.hypotheses", EstimatorParams::schema().fields().front().info.problem(name));
}

std::string to_string(HypothesisSource source) {
  for (const auto& [text, s] : hypothesis_names())
    if (s == source) return text;
  return "cvfh";
}

const ParamSchema<EstimatorParams>& EstimatorParams::schema() {
  static const auto schema = [] {
    ParamSchema<EstimatorParams> s;
    s.add("hypotheses", &EstimatorParams::hypotheses, hypothesis_names(),
          "pose hypotheses: cvfh (CVFH + CRH per segment, the paper's), ppf (point-pair features over the bin) or both")
        .in_a_cell(std::string("cvfh+ppf"));
    s.add("min_inlier_ratio", &EstimatorParams::min_inlier_ratio, "acceptance: share of a segment's points the posed model explains")
        .within(0, 1);
    return s;
  }();
  return schema;
}

CvfhCrhIcpEstimator::~CvfhCrhIcpEstimator() = default;
CvfhCrhIcpEstimator::CvfhCrhIcpEstimator(CvfhCrhIcpEstimator&&) noexcept = default;
CvfhCrhIcpEstimator& CvfhCrhIcpEstimator::operator=(CvfhCrhIcpEstimator&&) noexcept = default;

const ViewDatabase& CvfhCrhIcpEstimator::database() const { return impl_->db; }
const EstimatorParams& CvfhCrhIcpEstimator::params() const { return impl_->params; }
const std::vector<std::string>& CvfhCrhIcpEstimator::warnings() const { return impl_->warnings; }

EstimationResult CvfhCrhIcpEstimator::estimate(const std::vector<Segment>& segments, const Pose& T_world_camera,
                                               const Scene& scene) const {
  const auto& im = *impl_;
  const Impl::CameraScene camera_scene(scene, T_world_camera, im.params);
  // Point-pair poses of all the segments together (none without that source), then the
  // segments with their CVFH hypotheses (but for ppf alone) and those poses.
  const auto t0 = Clock::now();
  const std::vector<PpfPose> poses = im.ppf_poses(segments, T_world_camera);
  const double ppf_seconds = seconds_since(t0);
  EstimationResult result =
      im.estimate_rounds(segments, T_world_camera, camera_scene, im.params.hypotheses != HypothesisSource::Ppf, poses);
  result.descriptor_seconds += ppf_seconds;
  for (const auto& segment : segments) impl_->share_out(segment, T_world_camera, camera_scene, result.detections);
  std::map<int, const Segment*> segment_of;
  for (const auto& segment : segments) segment_of.emplace(segment.id, &segment);
  binpick::detail::parallel_for(static_cast<int>(result.detections.size()), im.params.num_threads, [&](int i) {
    Detection& d = result.detections[static_cast<std::size_t>(i)];
    im.flag_uncertain(segment_of.at(d.segment_id)->points, d);
  });
  // In segment order; the pieces of one segment in the order found.
  std::map<int, std::size_t> order;
  for (std::size_t s = 0; s < segments.size(); ++s) order.emplace(segments[s].id, s);
  std::stable_sort(result.detections.begin(), result.detections.end(),
                   [&](const Detection& a, const Detection& b) { return order[a.segment_id] < order[b.segment_id]; });
  return result;
}

bool CvfhCrhIcpEstimator::accepted(const Detection& d) const {
  Scored s;
  s.inlier_ratio = d.inlier_ratio;
  s.coverage = d.coverage;
  s.free_space_violation = d.free_space_violation;
  return impl_->acceptable(s);
}

std::vector<Detection> CvfhCrhIcpEstimator::score_poses(const std::vector<Segment>& segments,
                                                        const std::vector<PoseGuess>& guesses, const Pose& T_world_camera,
                                                        const Scene& scene, int icp_iterations) const {
  if (guesses.empty()) return {};
  const auto& im = *impl_;
  const Eigen::Isometry3f T_camera_world = T_world_camera.inverse().cast<float>();
  const Impl::CameraScene camera_scene(scene, T_world_camera, im.params);
  // The guessed segments in the camera frame with their kd-trees, once per segment.
  std::vector<bool> used(segments.size(), false);
  for (std::size_t i = 0; i < guesses.size(); ++i) {
    const int s = guesses[i].segment;
    if (s < 0 || static_cast<std::size_t>(s) >= segments.size())
      throw InputError("parameter", "score_poses", "guess " + std::to_string(i) + " names segment " + std::to_string(s));
    used[static_cast<std::size_t>(s)] = true;
  }
  std::vector<std::vector<Eigen::Vector3f>> clouds(segments.size());
  std::vector<std::unique_ptr<PointToPointIcp>> indices(segments.size());
  binpick::detail::parallel_for(static_cast<int>(segments.size()), im.params.num_threads, [&](int s) {
    const auto k = static_cast<std::size_t>(s);
    if (!used[k]) return;
    for (const auto& p : segments[k].points) clouds[k].push_back(T_camera_world * p);
    indices[k] = std::make_unique<PointToPointIcp>(clouds[k]);
  });
  std::vector<Detection> out(guesses.size());
  binpick::detail::parallel_for(static_cast<int>(guesses.size()), im.params.num_threads, [&](int i) {
    const PoseGuess& g = guesses[static_cast<std::size_t>(i)];
    const auto k = static_cast<std::size_t>(g.segment);
    const Eigen::Matrix4f T_camera_object = (T_world_camera.inverse() * g.T_world_object).matrix().cast<float>();
    const Scored s = im.refine(T_camera_object, clouds[k], clouds[k], *indices[k], camera_scene.floor_camera, camera_scene.grid(),
                               im.full_surface, icp_iterations, im.params.refine_max_distance);
    Detection& d = out[static_cast<std::size_t>(i)];
    d = to_detection(s, segments[k].id, T_world_camera);
    if (im.acceptable(s)) im.flag_uncertain(segments[k].points, d);  // a rejected guess is thrown away
  });
  return out;
}

EstimatorParams scaled_to_object(EstimatorParams p, double diameter, double sensor_sigma) {
  const double s = diameter / 0.06;
  if (!(s < 1.0)) return p;
  const EstimatorParams d;
  p.inlier_distance = std::max(d.inlier_distance * s, 2 * sensor_sigma);
  p.floor_tolerance = std::max(d.floor_tolerance * s, 2 * sensor_sigma);
  p.refine_max_distance = std::max(d.refine_max_distance * s, 3 * sensor_sigma);
  p.icp_max_distance = std::max(d.icp_max_distance * s, 3 * sensor_sigma);
  p.free_space_tolerance = std::max(d.free_space_tolerance * s, 3 * sensor_sigma);
  return p;
}

}  // namespace binpick::perception
