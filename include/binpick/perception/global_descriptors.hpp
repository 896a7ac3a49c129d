#pragma once
/// @file
/// Global descriptors of a partial view (paper Sec. 4.1, after Aldoma et al. 2011): CVFH (or
/// OUR-CVFH) signatures, one per smooth region with its centroid, and a Camera Roll
/// Histogram per centroid. Computed with PCL (the roll histogram by our own code, the same
/// computation); the PCL types stay in src/.

#include <array>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "binpick/types.hpp"

namespace binpick::perception {

using CvfhSignature = std::array<float, 308>;  ///< pcl::VFHSignature308
using CrhHistogram = std::array<float, 90>;    ///< pcl::Histogram<90>

struct DescriptorParams {
  double normal_radius = 0.01;        ///< [m] normal estimation radius
  bool our_cvfh = false;              ///< OUR-CVFH instead of CVFH
  double cluster_tolerance = 0.01;    ///< [m] CVFH smooth-region clustering distance
  double eps_angle_deg = 7.5;         ///< [deg] CVFH normal deviation within a smooth region
  double curvature_threshold = 0.025; ///< CVFH: points above it are excluded from regions
  int min_region_points = 50;         ///< CVFH: smallest smooth region
};

/// The descriptors of one view; all in the frame of the view's camera (origin = viewpoint).
struct GlobalDescriptors {
  std::vector<CvfhSignature> signatures;
  std::vector<Eigen::Vector3f> centroids;  ///< one per signature
  std::vector<CrhHistogram> roll_histograms;  ///< one per signature, about its centroid

  std::size_t size() const { return signatures.size(); }
};

/// The Camera Roll Histogram (Aldoma et al. 2011) of a view's normals (camera frame) about a
/// centroid, as PCL's CRHEstimation computes it: the normals turned so that the centroid's
/// direction is the optical axis, their angles about it binned in 90 bins weighted by their
/// length across it, normalized, then the real DFT in PCL's layout (DC, 44 real/imaginary
/// pairs, Nyquist). Ours because PCL's leaks its FFT plan on every call. Nothing when no
/// normal has a component across the axis.
std::optional<CrhHistogram> camera_roll_histogram(const std::vector<Eigen::Vector3f>& normals_camera,
                                                  const Eigen::Vector3f& centroid_camera);

/// Computes the descriptors of a cloud given in its camera frame (viewpoint at the origin).
/// Finite points only are used; fewer than min_region_points points give no descriptor.
GlobalDescriptors compute_global_descriptors(const std::vector<Eigen::Vector3f>& points_camera,
                                             const DescriptorParams& params);

}  // namespace binpick::perception
