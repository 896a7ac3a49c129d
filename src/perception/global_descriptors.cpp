#include "binpick/perception/global_descriptors.hpp"

#include <pcl/features/crh.h>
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

  for (std::size_t i = 0; i < signatures.size(); ++i) {
    CvfhSignature s;
    std::copy(std::begin(signatures[i].histogram), std::end(signatures[i].histogram), s.begin());
    pcl::CRHEstimation<pcl::PointXYZ, pcl::Normal, pcl::Histogram<90>> crh;
    crh.setInputCloud(clean_cloud);
    crh.setInputNormals(clean_normals);
    Eigen::Vector4f c(centroids[i].x(), centroids[i].y(), centroids[i].z(), 1.0f);
    crh.setCentroid(c);
    pcl::PointCloud<pcl::Histogram<90>> histogram;
    crh.compute(histogram);
    if (histogram.size() != 1) continue;
    CrhHistogram h;
    std::copy(std::begin(histogram[0].histogram), std::end(histogram[0].histogram), h.begin());
    out.signatures.push_back(s);
    out.centroids.push_back(centroids[i]);
    out.roll_histograms.push_back(h);
  }
  return out;
}

}  // namespace binpick::perception
