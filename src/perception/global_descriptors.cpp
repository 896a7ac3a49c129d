#include "binpick/perception/global_descriptors.hpp"
#include "internal/pcl_cloud.hpp"

#include <cmath>
#include <complex>

#include <pcl/features/cvfh.h>
#include <pcl/features/normal_3d.h>
#include <pcl/features/our_cvfh.h>
#include <pcl/search/kdtree.h>

namespace binpick::perception {
namespace {

using Normals = pcl::PointCloud<pcl::Normal>;
using Signatures = pcl::PointCloud<pcl::VFHSignature308>;
using Centroids = std::vector<Eigen::Vector3f, Eigen::aligned_allocator<Eigen::Vector3f>>;

// CVFH and OUR-CVFH share their interface: run either one.
template <typename Estimator>
void run_cvfh(const std::shared_ptr<Cloud>& cloud, const std::shared_ptr<Normals>& normals,
              const std::shared_ptr<pcl::search::KdTree<pcl::PointXYZ>>& tree, const DescriptorParams& p,
              Signatures& signatures, Centroids& centroids) {
  Estimator e;
  e.setInputCloud(cloud);
  e.setInputNormals(normals);
  e.setSearchMethod(tree);
  e.setClusterTolerance(static_cast<float>(p.cluster_tolerance));
  e.setEPSAngleThreshold(static_cast<float>(p.eps_angle_deg * M_PI / 180.0));
  e.setCurvatureThreshold(static_cast<float>(p.curvature_threshold));
  e.setMinPoints(static_cast<std::size_t>(p.min_region_points));
  e.setNormalizeBins(false);
  e.compute(signatures);
  e.getCentroidClusters(centroids);
}

}  // namespace

std::optional<CrhHistogram> camera_roll_histogram(const std::vector<Eigen::Vector3f>& normals_camera,
                                                  const Eigen::Vector3f& centroid_camera) {
  constexpr int kBins = 90, kBinDegrees = 360 / kBins;
  // The rotation taking the centroid's direction onto the optical axis (PCL's construction).
  const Eigen::Vector3f towards_camera = (-centroid_camera).normalized();
  Eigen::Vector3f axis = towards_camera.cross(Eigen::Vector3f::UnitZ());
  const float angle = static_cast<float>(-std::asin(std::min(1.0f, axis.norm())));
  axis.normalize();
  const Eigen::Matrix3f R = Eigen::AngleAxisf(angle, axis).toRotationMatrix();
  std::array<float, kBins> spatial{};
  float total = 0;
  for (const auto& n_camera : normals_camera) {
    const Eigen::Vector3f n = R * n_camera;
    const int bin = static_cast<int>(((std::atan2(n.y(), n.x()) + M_PI) * 180 / M_PI) / kBinDegrees) % kBins;
    const float w = std::sqrt(n.y() * n.y() + n.x() * n.x());
    total += w;
    spatial[static_cast<std::size_t>(bin)] += w;
  }
  if (!(total > 0)) return std::nullopt;
  for (auto& v : spatial) v /= total;
  // The real DFT, bins 0 .. kBins / 2.
  std::array<std::complex<double>, kBins / 2 + 1> freq{};
  for (int k = 0; k <= kBins / 2; ++k)
    for (int n = 0; n < kBins; ++n) freq[static_cast<std::size_t>(k)] += static_cast<double>(spatial[static_cast<std::size_t>(n)]) * std::polar(1.0, -2 * M_PI * k * n / kBins);
  CrhHistogram h{};
  h[0] = 1.0f;  // the DC of a normalized histogram (PCL divides by it)
  for (int i = 1, k = 1; i < kBins / 2; ++i, k += 2) {
    h[static_cast<std::size_t>(k)] = static_cast<float>(freq[static_cast<std::size_t>(i)].real());
    h[static_cast<std::size_t>(k + 1)] = static_cast<float>(freq[static_cast<std::size_t>(i)].imag());
  }
  h[kBins - 1] = static_cast<float>(freq[kBins / 2].real());
  return h;
}

GlobalDescriptors compute_global_descriptors(const std::vector<Eigen::Vector3f>& points_camera,
                                             const DescriptorParams& params) {
  GlobalDescriptors out;
  auto cloud = std::make_shared<Cloud>();
  for (const auto& p : points_camera)
    if (p.allFinite()) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  if (cloud->size() < static_cast<std::size_t>(std::max(params.min_region_points, 3))) return out;

  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  auto normals = std::make_shared<Normals>();
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(cloud);
  ne.setSearchMethod(tree);
  ne.setRadiusSearch(params.normal_radius);
  ne.setViewPoint(0.0f, 0.0f, 0.0f);  // normals towards the camera
  ne.compute(*normals);
  // CVFH skips points with NaN normals poorly: drop them with their points.
  auto clean_cloud = std::make_shared<Cloud>();
  auto clean_normals = std::make_shared<Normals>();
  for (std::size_t i = 0; i < cloud->size(); ++i)
    if (std::isfinite((*normals)[i].normal_x) && std::isfinite((*normals)[i].curvature)) {
      clean_cloud->push_back((*cloud)[i]);
      clean_normals->push_back((*normals)[i]);
    }
  if (clean_cloud->size() < static_cast<std::size_t>(std::max(params.min_region_points, 3))) return out;
  tree->setInputCloud(clean_cloud);

  Signatures signatures;
  Centroids centroids;
  if (params.our_cvfh)
    run_cvfh<pcl::OURCVFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::VFHSignature308>>(clean_cloud, clean_normals, tree,
                                                                                        params, signatures, centroids);
  else
    run_cvfh<pcl::CVFHEstimation<pcl::PointXYZ, pcl::Normal, pcl::VFHSignature308>>(clean_cloud, clean_normals, tree,
                                                                                     params, signatures, centroids);
  if (signatures.size() != centroids.size()) return out;  // PCL found no smooth region

  std::vector<Eigen::Vector3f> normal_vectors;
  for (const auto& n : *clean_normals) normal_vectors.emplace_back(n.normal_x, n.normal_y, n.normal_z);
  for (std::size_t i = 0; i < signatures.size(); ++i) {
    CvfhSignature s;
    std::copy(std::begin(signatures[i].histogram), std::end(signatures[i].histogram), s.begin());
    const auto h = camera_roll_histogram(normal_vectors, centroids[i]);
    if (!h) continue;
    out.signatures.push_back(s);
    out.centroids.push_back(centroids[i]);
    out.roll_histograms.push_back(*h);
  }
  return out;
}

}  // namespace binpick::perception
