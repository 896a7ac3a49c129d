#include "binpick/eval/pcl_reference_estimator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <tuple>

#include <pcl/features/normal_3d.h>
#include <pcl/features/ppf.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/ppf_registration.h>
#include <pcl/recognition/hv/hv_papazov.h>
#include <pcl/registration/icp.h>
#include <pcl/search/kdtree.h>
#include <pcl/common/transforms.h>

#include "binpick/detail/parallel.hpp"
#include "binpick/error.hpp"
#include "binpick/perception/roll_alignment.hpp"

namespace binpick::eval {

using perception::CvfhSignature;
using perception::Detection;
using perception::EstimatorParams;
using perception::HypothesisSource;
using perception::ModelView;
using perception::Segment;
using perception::ViewDatabase;
namespace {

using Clock = std::chrono::steady_clock;

// PCL 1.13's PPFRegistration (ppf_registration.hpp, computeTransformation) sizes its vote
// accumulator floor(2 pi / step) and indexes it by floor((alpha + pi) / step) with alpha up to
// the largest float below pi: for most float steps that index reaches the size, one past the
// end (AddressSanitizer; a heap corruption in Release). This returns the largest float step
// no coarser than `step_deg` for which the index stays inside: n = floor(2 pi / step) whole,
// and floor((alpha_max + pi) / step) < n. Such steps exist for some n only (29, 34, 35, 38
// near 12 degrees: 12 becomes 10.59).
float pcl_safe_angle_step(double step_deg) {
  const double alpha_max = std::nextafter(static_cast<float>(M_PI), 0.0f);
  const int wanted = std::max(1, static_cast<int>(std::lround(360.0 / step_deg)));
  for (int n = wanted; n <= 4 * wanted; ++n) {
    float step = static_cast<float>(2 * M_PI / n);
    for (int k = 0; k < 4; ++k) step = std::nextafter(step, 0.0f);
    for (int k = 0; k < 9; ++k, step = std::nextafter(step, 1.0f)) {
      const double size = std::floor(2 * M_PI / step), last = std::floor((alpha_max + M_PI) / step);
      if (size == n && last < size) return step;
    }
  }
  throw InputError("parameter", "ppf_angle_step_deg", "no angle step near " + std::to_string(step_deg) + " degrees keeps PCL's PPF accumulator bounded");
}
using XyzCloud = pcl::PointCloud<pcl::PointXYZ>;
using Tree = pcl::search::KdTree<pcl::PointXYZ>;
using OrientedCloud = pcl::PointCloud<pcl::PointNormal>;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

XyzCloud::Ptr to_cloud(const std::vector<Eigen::Vector3f>& points, const Eigen::Matrix4f& T = Eigen::Matrix4f::Identity()) {
  auto cloud = std::make_shared<XyzCloud>();
  cloud->reserve(points.size());
  for (const auto& p : points) {
    const Eigen::Vector3f q = (T * p.homogeneous()).head<3>();
    cloud->push_back({q.x(), q.y(), q.z()});
  }
  return cloud;
}

struct Hypothesis {
  int segment = 0;
  int view = 0;
  Eigen::Matrix4f T_camera_object;
};

float l1(const CvfhSignature& a, const CvfhSignature& b) {
  float d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d += std::abs(a[i] - b[i]);
  return d;
}

}  // namespace

PclReferenceParams reference_params_like(const EstimatorParams& estimator, const ViewDatabase& database) {
  PclReferenceParams p;
  p.icp_iterations = estimator.icp_iterations;
  p.icp_max_distance = estimator.icp_max_distance;
  p.inlier_threshold = estimator.inlier_distance;
  p.occlusion_threshold = estimator.free_space_tolerance;
  p.resolution = database.params().voxel_size;
  p.num_threads = estimator.num_threads;
  p.hypotheses = estimator.hypotheses;
  p.ppf_sampling = estimator.ppf.sampling;
  p.ppf_angle_step_deg = estimator.ppf.angle_step_deg;
  p.ppf_reference_stride = estimator.ppf.reference_stride;
  p.ppf_normal_radius = estimator.ppf_normal_radius;
  return p;
}

struct PclReferenceEstimator::Impl {
  ViewDatabase db;
  geometry::Intrinsics intrinsics;
  PclReferenceParams params;
  XyzCloud::Ptr model;       // ICP target, object frame
  std::shared_ptr<Tree> model_tree;
  std::vector<Eigen::Vector3f> model_for_verification;  // at the verification's resolution
  std::vector<std::pair<int, int>> entries;             // (view, descriptor)
  OrientedCloud::Ptr ppf_model;                         // with point pairs: the subsampled oriented surface ...
  pcl::PPFHashMapSearch::Ptr ppf_search;                // ... and the hash map of its pairs' features

  // A voxel subsample (PCL's VoxelGrid, normals averaged and renormalized).
  static OrientedCloud::Ptr subsampled(const OrientedCloud::Ptr& cloud, double voxel) {
    pcl::VoxelGrid<pcl::PointNormal> grid;
    grid.setInputCloud(cloud);
    const auto leaf = static_cast<float>(voxel);
    grid.setLeafSize(leaf, leaf, leaf);
    auto out = std::make_shared<OrientedCloud>();
    grid.filter(*out);
    for (auto& p : *out) p.getNormalVector3fMap().normalize();
    return out;
  }

  // PCL's PPF on one segment: its normals (pcl::NormalEstimation, turned to the camera), the
  // same subsample as the model, and PPFRegistration's best pose.
  void ppf_hypothesis(int segment, const std::vector<Eigen::Vector3f>& points_camera, std::vector<Hypothesis>& out) const {
    const double diameter = db.object_diameter();
    if (points_camera.size() < 10) return;
    const auto xyz = to_cloud(points_camera);
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> normals;
    normals.setInputCloud(xyz);
    normals.setRadiusSearch(params.ppf_normal_radius * diameter);
    pcl::PointCloud<pcl::Normal> n;
    normals.compute(n);
    auto oriented = std::make_shared<OrientedCloud>();
    for (std::size_t i = 0; i < xyz->size(); ++i) {
      if (!std::isfinite(n[i].normal_x)) continue;
      pcl::PointNormal q;
      q.getVector3fMap() = (*xyz)[i].getVector3fMap();
      q.getNormalVector3fMap() = n[i].getNormalVector3fMap();
      oriented->push_back(q);
    }
    const auto scene = subsampled(oriented, params.ppf_sampling * diameter);
    if (scene->size() < 10) return;
    pcl::PPFRegistration<pcl::PointNormal, pcl::PointNormal> registration;
    registration.setSceneReferencePointSamplingRate(static_cast<unsigned>(params.ppf_reference_stride));
    registration.setPositionClusteringThreshold(static_cast<float>(0.1 * diameter));
    registration.setRotationClusteringThreshold(static_cast<float>(30.0 * M_PI / 180.0));
    registration.setSearchMethod(ppf_search);
    registration.setInputSource(ppf_model);
    registration.setInputTarget(scene);
    OrientedCloud aligned;
    registration.align(aligned);
    out.push_back({segment, -1, registration.getFinalTransformation()});
  }

  // The framework's global hypotheses: per segment signature, the nearest database
  // signatures (L1), each with its CRH rolls.
  void hypotheses_for(int segment, const std::vector<Eigen::Vector3f>& points_camera, std::vector<Hypothesis>& out) const {
    const auto d = perception::compute_global_descriptors(points_camera, db.params().descriptors);
    for (std::size_t s = 0; s < d.size(); ++s) {
      std::vector<std::pair<float, std::size_t>> nearest;
      for (std::size_t e = 0; e < entries.size(); ++e) {
        const auto& vd = db.views()[static_cast<std::size_t>(entries[e].first)].descriptors;
        nearest.emplace_back(l1(d.signatures[s], vd.signatures[static_cast<std::size_t>(entries[e].second)]), e);
      }
      const auto k = std::min<std::size_t>(static_cast<std::size_t>(params.nearest_views), nearest.size());
      std::partial_sort(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(k), nearest.end());
      for (std::size_t m = 0; m < k; ++m) {
        const auto [v, dv] = entries[nearest[m].second];
        const ModelView& view = db.views()[static_cast<std::size_t>(v)];
        const auto kv = static_cast<std::size_t>(dv);
        const Eigen::Vector3d c_segment = d.centroids[s].cast<double>(), c_view = view.descriptors.centroids[kv].cast<double>();
        for (double roll : perception::crh_roll_peaks(d.roll_histograms[s], view.descriptors.roll_histograms[kv], params.max_rolls)) {
          const Eigen::Matrix4d T_segment_view = perception::roll_transform(c_segment, c_view, roll);
          out.push_back({segment, v, (T_segment_view * view.T_camera_object.matrix()).cast<float>()});
        }
      }
    }
  }

  // pcl::IterativeClosestPoint of the segment (moved into the hypothesis' object frame) onto
  // the model, sharing the model's kd-tree; the refined T_camera_object.
  Eigen::Matrix4f refine(const XyzCloud::Ptr& segment_camera, const Eigen::Matrix4f& T_camera_object) const {
    auto source = std::make_shared<XyzCloud>();
    pcl::transformPointCloud(*segment_camera, *source, Eigen::Matrix4f(T_camera_object.inverse()));
    pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
    icp.setInputSource(source);
    icp.setInputTarget(model);
    icp.setSearchMethodTarget(model_tree, true);
    icp.setMaximumIterations(params.icp_iterations);
    icp.setMaxCorrespondenceDistance(params.icp_max_distance);
    XyzCloud aligned;
    icp.align(aligned);
    if (!icp.hasConverged()) return T_camera_object;
    return T_camera_object * Eigen::Matrix4f(icp.getFinalTransformation().inverse());
  }

  // The part of the posed model the camera sees: nearest in its cell of a z-buffer over
  // 1.5 model voxels at the object's depth (self-occlusion), inside the image, where the
  // capture measured something and not more than occlusion_threshold in front of it.
  XyzCloud::Ptr visible(const Eigen::Matrix4f& T_camera_object, const std::vector<Eigen::Vector3f>& capture) const {
    auto out = std::make_shared<XyzCloud>();
    const Eigen::Vector3f centre = T_camera_object.block<3, 1>(0, 3);
    if (!(centre.z() > 0)) return out;
    const float cell = static_cast<float>(1.5 * db.params().model_voxel_size) / centre.z();
    std::map<std::pair<int, int>, float> nearest;
    std::vector<Eigen::Vector3f> posed;
    for (const auto& m : model_for_verification) {
      const Eigen::Vector3f q = (T_camera_object * m.homogeneous()).head<3>();
      if (!(q.z() > 0)) continue;
      posed.push_back(q);
      const std::pair<int, int> key(static_cast<int>(std::floor(q.x() / q.z() / cell)), static_cast<int>(std::floor(q.y() / q.z() / cell)));
      const auto [it, inserted] = nearest.emplace(key, q.z());
      if (!inserted) it->second = std::min(it->second, q.z());
    }
    const float tolerance = static_cast<float>(params.occlusion_threshold);
    for (const auto& q : posed) {
      const std::pair<int, int> key(static_cast<int>(std::floor(q.x() / q.z() / cell)), static_cast<int>(std::floor(q.y() / q.z() / cell)));
      if (q.z() > nearest[key] + tolerance) continue;
      const int u = static_cast<int>(std::lround(intrinsics.fx * q.x() / q.z() + intrinsics.cx));
      const int v = static_cast<int>(std::lround(intrinsics.fy * q.y() / q.z() + intrinsics.cy));
      if (u < 0 || v < 0 || u >= intrinsics.width || v >= intrinsics.height) continue;
      const float z = capture[static_cast<std::size_t>(v) * static_cast<std::size_t>(intrinsics.width) + static_cast<std::size_t>(u)].z();
      if (std::isfinite(z) && q.z() - z <= tolerance) out->push_back({q.x(), q.y(), q.z()});
    }
    return out;
  }

  // The hypotheses of every segment (camera frame): CVFH + CRH matches, PCL's PPF pose.
  std::vector<Hypothesis> hypotheses_of(const std::vector<std::vector<Eigen::Vector3f>>& segment_camera) const {
    std::vector<std::vector<Hypothesis>> per_segment(segment_camera.size());
    binpick::detail::parallel_for(static_cast<int>(segment_camera.size()), params.num_threads, [&](int s) {
      auto& mine = per_segment[static_cast<std::size_t>(s)];
      if (params.hypotheses != HypothesisSource::Ppf) hypotheses_for(s, segment_camera[static_cast<std::size_t>(s)], mine);
      if (ppf_search) ppf_hypothesis(s, segment_camera[static_cast<std::size_t>(s)], mine);
    });
    std::vector<Hypothesis> hypotheses;
    for (const auto& h : per_segment) hypotheses.insert(hypotheses.end(), h.begin(), h.end());
    return hypotheses;
  }

  // pcl::IterativeClosestPoint of each hypothesis onto its segment.
  void refine_all(const std::vector<std::vector<Eigen::Vector3f>>& segment_camera, std::vector<Hypothesis>& hypotheses) const {
    std::vector<XyzCloud::Ptr> segment_clouds;
    for (const auto& points : segment_camera) segment_clouds.push_back(to_cloud(points));
    binpick::detail::parallel_for(static_cast<int>(hypotheses.size()), params.num_threads, [&](int h) {
      auto& hyp = hypotheses[static_cast<std::size_t>(h)];
      hyp.T_camera_object = refine(segment_clouds[static_cast<std::size_t>(hyp.segment)], hyp.T_camera_object);
    });
  }

  // Papazov's verification over all hypotheses: the scene is what the segments hold; each
  // hypothesis with its visible part (visible()) and its whole model. One flag per hypothesis.
  std::vector<bool> verify(const std::vector<std::vector<Eigen::Vector3f>>& segment_camera, const std::vector<Hypothesis>& hypotheses,
                           const std::vector<Eigen::Vector3f>& points_camera) const {
    auto scene = std::make_shared<XyzCloud>();
    for (const auto& points : segment_camera)
      for (const auto& p : points) scene->push_back({p.x(), p.y(), p.z()});
    std::vector<XyzCloud::ConstPtr> visible_models(hypotheses.size()), models(hypotheses.size());
    binpick::detail::parallel_for(static_cast<int>(hypotheses.size()), params.num_threads, [&](int h) {
      const auto& T = hypotheses[static_cast<std::size_t>(h)].T_camera_object;
      visible_models[static_cast<std::size_t>(h)] = visible(T, points_camera);
      models[static_cast<std::size_t>(h)] = to_cloud(model_for_verification, T);
    });
    pcl::PapazovHV<pcl::PointXYZ, pcl::PointXYZ> verification;
    verification.setResolution(static_cast<float>(params.resolution));
    verification.setInlierThreshold(static_cast<float>(params.inlier_threshold));
    verification.setOcclusionThreshold(static_cast<float>(params.occlusion_threshold));
    verification.setSupportThreshold(static_cast<float>(params.support_threshold));
    verification.setPenaltyThreshold(static_cast<float>(params.penalty_threshold));
    verification.setConflictThreshold(static_cast<float>(params.conflict_threshold));
    verification.setSceneCloud(scene);
    verification.setOcclusionCloud(scene);  // unused without PCL's occlusion reasoning (it warns when unset)
    verification.addModels(visible_models, false);
    verification.addCompleteModels(models);
    verification.verify();
    std::vector<bool> verified;
    verification.getMask(verified);
    return verified;
  }

  // Fraction of the segment's points within inlier_threshold of the posed model, and their RMSE.
  std::pair<double, double> inliers(const std::vector<Eigen::Vector3f>& segment_camera, const Eigen::Matrix4f& T_camera_object) const {
    const Eigen::Matrix4f T_object_camera = T_camera_object.inverse();
    pcl::Indices index(1);
    std::vector<float> sq(1);
    int n = 0;
    double sum = 0;
    const double limit = params.inlier_threshold * params.inlier_threshold;
    for (const auto& p : segment_camera) {
      const Eigen::Vector3f q = (T_object_camera * p.homogeneous()).head<3>();
      if (model_tree->nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, index, sq) == 1 && sq[0] <= limit) {
        ++n;
        sum += sq[0];
      }
    }
    return {segment_camera.empty() ? 0.0 : static_cast<double>(n) / static_cast<double>(segment_camera.size()),
            n > 0 ? std::sqrt(sum / n) : 0.0};
  }
};

PclReferenceEstimator::PclReferenceEstimator(ViewDatabase database, geometry::Intrinsics intrinsics, PclReferenceParams params)
    : impl_(std::make_unique<Impl>()) {
  const auto& p = params;
  if (p.nearest_views < 1 || p.max_rolls < 1 || p.icp_iterations < 0 || !(p.icp_max_distance > 0) || !(p.resolution > 0) ||
      !(p.inlier_threshold > 0) || !(p.occlusion_threshold > 0) || !(p.support_threshold >= 0) ||
      !(p.penalty_threshold >= 0) || !(p.conflict_threshold >= 0) || p.num_threads < 0 || !(p.ppf_sampling > 0) ||
      !(p.ppf_angle_step_deg > 0) || p.ppf_reference_stride < 1 || !(p.ppf_normal_radius > 0))
    throw InputError("parameter", "reference",
                     "nearest_views, max_rolls, ppf_reference_stride must be >= 1, distances and steps > 0, thresholds >= 0");
  auto& im = *impl_;
  im.db = std::move(database);
  im.intrinsics = intrinsics;
  im.params = params;
  for (std::size_t v = 0; v < im.db.views().size(); ++v)
    for (std::size_t k = 0; k < im.db.views()[v].descriptors.size(); ++k) im.entries.emplace_back(static_cast<int>(v), static_cast<int>(k));
  if (im.entries.empty()) throw InputError("parameter", "views", "the view database holds no descriptor");
  if (im.db.model_points().empty()) throw InputError("parameter", "views", "the view database has no model points");
  im.model = to_cloud(im.db.model_points());
  im.model_tree = std::make_shared<Tree>();
  im.model_tree->setInputCloud(im.model);
  im.model_for_verification = perception::voxel_downsample(im.db.model_points(), params.resolution);
  if (params.hypotheses != HypothesisSource::Cvfh) {
    const auto& surface = im.db.oriented_surface();
    if (surface.size() < 3) throw InputError("parameter", "views", "the view database has no oriented surface for point-pair features");
    auto all = std::make_shared<OrientedCloud>();
    for (std::size_t i = 0; i < surface.size(); ++i) {
      pcl::PointNormal q;
      q.getVector3fMap() = surface.points[i];
      q.getNormalVector3fMap() = surface.normals[i];
      all->push_back(q);
    }
    const double step = params.ppf_sampling * im.db.object_diameter();
    im.ppf_model = Impl::subsampled(all, step);
    pcl::PPFEstimation<pcl::PointNormal, pcl::PointNormal, pcl::PPFSignature> estimation;
    estimation.setInputCloud(im.ppf_model);
    estimation.setInputNormals(im.ppf_model);
    auto features = std::make_shared<pcl::PointCloud<pcl::PPFSignature>>();
    estimation.compute(*features);
    const float angle_step = pcl_safe_angle_step(params.ppf_angle_step_deg);
    im.ppf_search = std::make_shared<pcl::PPFHashMapSearch>(angle_step, static_cast<float>(step));
    im.ppf_search->setInputFeatureCloud(features);
  }
}

PclReferenceEstimator::~PclReferenceEstimator() = default;
PclReferenceEstimator::PclReferenceEstimator(PclReferenceEstimator&&) noexcept = default;
PclReferenceEstimator& PclReferenceEstimator::operator=(PclReferenceEstimator&&) noexcept = default;

const ViewDatabase& PclReferenceEstimator::database() const { return impl_->db; }
const PclReferenceParams& PclReferenceEstimator::params() const { return impl_->params; }

PclReferenceResult PclReferenceEstimator::estimate(const std::vector<Segment>& segments, const Pose& T_world_camera,
                                                   const std::vector<Eigen::Vector3f>& points_camera) const {
  const auto& im = *impl_;
  const auto& K = im.intrinsics;
  if (points_camera.size() != static_cast<std::size_t>(K.width) * static_cast<std::size_t>(K.height))
    throw InputError("points_camera", "size", "has " + std::to_string(points_camera.size()) + " points for a " +
                                                  std::to_string(K.width) + " x " + std::to_string(K.height) + " image");
  PclReferenceResult result;
  if (segments.empty()) return result;
  const Eigen::Matrix4f T_camera_world = T_world_camera.inverse().matrix().cast<float>();
  std::vector<std::vector<Eigen::Vector3f>> segment_camera(segments.size());
  for (std::size_t s = 0; s < segments.size(); ++s)
    for (const auto& p : segments[s].points) segment_camera[s].push_back((T_camera_world * p.homogeneous()).head<3>());

  auto t0 = Clock::now();
  auto hypotheses = im.hypotheses_of(segment_camera);
  result.hypotheses = static_cast<int>(hypotheses.size());
  result.descriptor_seconds = seconds_since(t0);
  if (hypotheses.empty()) return result;
  t0 = Clock::now();
  im.refine_all(segment_camera, hypotheses);
  result.icp_seconds = seconds_since(t0);
  t0 = Clock::now();
  const auto verified = im.verify(segment_camera, hypotheses, points_camera);
  result.verification_seconds = seconds_since(t0);

  const Eigen::Isometry3d T_wc = T_world_camera;
  for (std::size_t h = 0; h < hypotheses.size() && h < verified.size(); ++h) {
    if (!verified[h]) continue;
    const auto& hyp = hypotheses[h];
    Detection d;
    d.segment_id = segments[static_cast<std::size_t>(hyp.segment)].id;
    d.view = hyp.view;
    Pose T_camera_object = Pose::Identity();
    T_camera_object.matrix() = hyp.T_camera_object.cast<double>();
    T_camera_object.linear() = Eigen::Quaterniond(T_camera_object.linear()).normalized().toRotationMatrix();
    d.T_world_object = T_wc * T_camera_object;
    std::tie(d.inlier_ratio, d.rmse) = im.inliers(segment_camera[static_cast<std::size_t>(hyp.segment)], hyp.T_camera_object);
    d.score = d.inlier_ratio;
    result.detections.push_back(d);
  }
  return result;
}

}  // namespace binpick::eval
