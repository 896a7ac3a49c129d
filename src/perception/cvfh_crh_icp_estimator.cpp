#include "binpick/perception/cvfh_crh_icp_estimator.hpp"

#include <chrono>

#include <flann/flann.hpp>

#include "binpick/error.hpp"
#include "binpick/perception/point_to_point_icp.hpp"
#include "binpick/perception/roll_alignment.hpp"
#include "../parallel.hpp"

namespace binpick::perception {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// A pose hypothesis for one segment: T_camera_object from a view match and a CRH roll.
struct Hypothesis {
  int segment = 0;
  int view = 0;
  Eigen::Matrix4f T_camera_object;
};

struct Scored {
  Eigen::Matrix4f T_camera_object = Eigen::Matrix4f::Identity();
  double inlier_ratio = 0.0;
  double rmse = 0.0;
};

}  // namespace

struct CvfhCrhIcpEstimator::Impl {
  ViewDatabase db;
  EstimatorParams params;
  std::vector<std::pair<int, int>> entries;  // FLANN row -> (view, descriptor)
  std::vector<float> signatures;             // row-major, 308 per row
  std::unique_ptr<flann::Index<flann::L1<float>>> index;
  std::unique_ptr<PointToPointIcp> model_icp;  // ICP onto the model points, kd-tree built once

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
        if (static_cast<int>(m) < params.extra_roll_views && !rolls.empty())
          for (int e = 1; e <= params.extra_rolls; ++e) rolls.push_back(rolls[0] + 2 * M_PI * e / (params.extra_rolls + 1));
        for (double roll : rolls) {
          const Eigen::Matrix4d T_segment_view = roll_transform(c_segment, c_view, roll);
          out.push_back({segment, v, (T_segment_view * view.T_camera_object.matrix()).cast<float>()});
        }
      }
    }
    return out;
  }

  // The fraction of the matched view's points that, under the hypothesis, have a segment
  // point within inlier_distance: does the segment show the surface the model should show?
  double coverage(const Eigen::Matrix4f& T_camera_object, int view_index,
                  const std::vector<Eigen::Vector3f>& segment) const {
    const ModelView& view = db.views()[static_cast<std::size_t>(view_index)];
    if (view.points.empty() || segment.empty()) return 0.0;
    const Eigen::Matrix4f T_camera_view = T_camera_object * view.T_camera_object.inverse().matrix().cast<float>();
    const PointToPointIcp segment_index(segment);
    const float limit2 = static_cast<float>(params.inlier_distance * params.inlier_distance);
    int covered = 0;
    for (const auto& p : view.points)
      covered += segment_index.nearest_squared_distance((T_camera_view * p.homogeneous()).head<3>()) <= limit2;
    return static_cast<double>(covered) / static_cast<double>(view.points.size());
  }

  Scored refine(const Eigen::Matrix4f& T_camera_object, const std::vector<Eigen::Vector3f>& segment_camera,
               int iterations, double max_distance) const {
    // ICP of the segment onto the model (the model's kd-tree was built once).
    IcpParams icp_params;
    icp_params.max_iterations = iterations;
    icp_params.max_distance = max_distance;
    const IcpResult icp = model_icp->align(segment_camera, T_camera_object.inverse(), icp_params);
    Scored s;
    s.T_camera_object = icp.T_target_source.inverse();
    // Score: the fraction of segment points the posed model explains.
    int inliers = 0;
    double sum2 = 0;
    const float limit2 = static_cast<float>(params.inlier_distance * params.inlier_distance);
    for (const auto& p : segment_camera) {
      const float d2 = model_icp->nearest_squared_distance((icp.T_target_source * p.homogeneous()).head<3>());
      if (d2 <= limit2) {
        ++inliers;
        sum2 += d2;
      }
    }
    s.inlier_ratio = segment_camera.empty() ? 0.0 : static_cast<double>(inliers) / static_cast<double>(segment_camera.size());
    s.rmse = inliers > 0 ? std::sqrt(sum2 / inliers) : 0.0;
    return s;
  }
};

CvfhCrhIcpEstimator::CvfhCrhIcpEstimator(ViewDatabase database, EstimatorParams params)
    : impl_(std::make_unique<Impl>()) {
  if (params.nearest_views < 1 || params.icp_iterations < 1 || params.icp_points < 3 || params.extra_rolls < 0 || !(params.icp_max_distance > 0) ||
      !(params.inlier_distance > 0) || params.min_inlier_ratio < 0 || params.min_inlier_ratio > 1 ||
      params.min_coverage < 0 || params.min_coverage > 1)
    throw InputError("parameter", "estimator", "nearest_views, icp_iterations, distances must be > 0, "
                                               "min_inlier_ratio and min_coverage in [0, 1]");
  impl_->db = std::move(database);
  impl_->params = params;
  for (std::size_t v = 0; v < impl_->db.views().size(); ++v) {
    const auto& d = impl_->db.views()[v].descriptors;
    for (std::size_t k = 0; k < d.size(); ++k) {
      impl_->entries.emplace_back(static_cast<int>(v), static_cast<int>(k));
      impl_->signatures.insert(impl_->signatures.end(), d.signatures[k].begin(), d.signatures[k].end());
    }
  }
  if (impl_->entries.empty()) throw InputError("parameter", "views", "the view database holds no descriptor");
  if (impl_->db.model_points().empty()) throw InputError("parameter", "views", "the view database has no model points");
  // Exact (linear) FLANN search: a few hundred signatures, and deterministic.
  flann::Matrix<float> data(impl_->signatures.data(), impl_->entries.size(), 308);
  impl_->index = std::make_unique<flann::Index<flann::L1<float>>>(data, flann::LinearIndexParams());
  impl_->index->buildIndex();
  impl_->model_icp = std::make_unique<PointToPointIcp>(impl_->db.model_points());
}

CvfhCrhIcpEstimator::~CvfhCrhIcpEstimator() = default;
CvfhCrhIcpEstimator::CvfhCrhIcpEstimator(CvfhCrhIcpEstimator&&) noexcept = default;
CvfhCrhIcpEstimator& CvfhCrhIcpEstimator::operator=(CvfhCrhIcpEstimator&&) noexcept = default;

const ViewDatabase& CvfhCrhIcpEstimator::database() const { return impl_->db; }
const EstimatorParams& CvfhCrhIcpEstimator::params() const { return impl_->params; }

EstimationResult CvfhCrhIcpEstimator::estimate(const std::vector<Segment>& segments, const Pose& T_world_camera) const {
  EstimationResult result;
  const auto& im = *impl_;
  const Eigen::Isometry3f T_camera_world = T_world_camera.inverse().cast<float>();
  const int n = static_cast<int>(segments.size());

  // Stage 1, per segment in parallel: camera-frame points, descriptors, matches, CRH rolls.
  auto t0 = Clock::now();
  std::vector<std::vector<Eigen::Vector3f>> clouds(segments.size()), coarse(segments.size());
  std::vector<std::vector<Hypothesis>> per_segment(segments.size());
  detail::parallel_for(n, im.params.num_threads, [&](int s) {
    std::vector<Eigen::Vector3f> points;
    for (const auto& p : segments[static_cast<std::size_t>(s)].points) points.push_back(T_camera_world * p);
    const std::size_t step = std::max<std::size_t>(1, points.size() / static_cast<std::size_t>(im.params.icp_points));
    for (std::size_t i = 0; i < points.size(); i += step) coarse[static_cast<std::size_t>(s)].push_back(points[i]);
    clouds[static_cast<std::size_t>(s)] = points;
    per_segment[static_cast<std::size_t>(s)] = im.hypotheses_for(s, points);
  });
  std::vector<Hypothesis> hypotheses;
  for (const auto& h : per_segment) hypotheses.insert(hypotheses.end(), h.begin(), h.end());
  result.descriptor_seconds = seconds_since(t0);

  // Stage 2, per hypothesis in parallel: ICP and scoring; results stored by index.
  t0 = Clock::now();
  std::vector<Scored> scored(hypotheses.size());
  detail::parallel_for(static_cast<int>(hypotheses.size()), im.params.num_threads, [&](int i) {
    const auto& h = hypotheses[static_cast<std::size_t>(i)];
    scored[static_cast<std::size_t>(i)] = im.refine(h.T_camera_object, coarse[static_cast<std::size_t>(h.segment)],
                                                     im.params.icp_iterations, im.params.icp_max_distance);
  });
  result.hypotheses = static_cast<int>(hypotheses.size());

  // The winner per segment: most inliers, then lowest RMSE, then the first (deterministic).
  std::vector<int> best(segments.size(), -1);
  for (std::size_t i = 0; i < hypotheses.size(); ++i) {
    int& b = best[static_cast<std::size_t>(hypotheses[i].segment)];
    if (b < 0 || scored[i].inlier_ratio > scored[static_cast<std::size_t>(b)].inlier_ratio ||
        (scored[i].inlier_ratio == scored[static_cast<std::size_t>(b)].inlier_ratio &&
         scored[i].rmse < scored[static_cast<std::size_t>(b)].rmse))
      b = static_cast<int>(i);
  }
  // Stage 3, per segment in parallel: a finer ICP of the winner.
  std::vector<Scored> final(segments.size());
  detail::parallel_for(n, im.params.num_threads, [&](int s) {
    const int b = best[static_cast<std::size_t>(s)];
    if (b < 0) return;
    final[static_cast<std::size_t>(s)] = im.refine(scored[static_cast<std::size_t>(b)].T_camera_object,
                                                   clouds[static_cast<std::size_t>(s)], im.params.refine_iterations,
                                                   im.params.refine_max_distance);
  });
  result.icp_seconds = seconds_since(t0);
  for (std::size_t s = 0; s < segments.size(); ++s) {
    if (best[s] < 0) continue;
    const Scored& w = final[s];
    if (w.inlier_ratio < im.params.min_inlier_ratio) continue;
    const int view = hypotheses[static_cast<std::size_t>(best[s])].view;
    const double coverage = im.coverage(w.T_camera_object, view, clouds[s]);
    if (coverage < im.params.min_coverage) continue;
    Detection d;
    d.segment_id = segments[s].id;
    Pose T_camera_object = Pose::Identity();
    T_camera_object.matrix() = w.T_camera_object.cast<double>();
    // Re-orthonormalize the float rotation.
    T_camera_object.linear() = Eigen::Quaterniond(T_camera_object.linear()).normalized().toRotationMatrix();
    d.T_world_object = T_world_camera * T_camera_object;
    d.score = w.inlier_ratio * coverage;
    d.inlier_ratio = w.inlier_ratio;
    d.coverage = coverage;
    d.rmse = w.rmse;
    d.view = view;
    result.detections.push_back(d);
  }
  return result;
}

}  // namespace binpick::perception
