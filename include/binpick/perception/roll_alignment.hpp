#pragma once
/// @file
/// Camera-roll alignment of two Camera Roll Histograms (Aldoma et al., ICCV 2011 3dRR
/// workshop), the phase correlation PCL's CRHAlignment computes. binpick has its own because
/// PCL 1.13's CRHAlignment::computeRollAngle reads uninitialised memory (valgrind reports it
/// in its FFT buffers): the same histograms give different peaks from call to call, which
/// breaks reproducibility; it also leaks its buffers on every call. tests/test_estimator.cpp
/// checks this version against known camera rolls.

#include <vector>

#include <Eigen/Core>

#include "binpick/perception/global_descriptors.hpp"

namespace binpick::perception {

/// Roll angles [rad] in [0, 2 pi) that rotate the view's histogram onto the segment's: the
/// peaks of their phase correlation over 180 roll samples (2 degrees apart) that reach
/// `accept` times the best, at least 10 degrees apart, best first, at most max_peaks.
std::vector<double> crh_roll_peaks(const CrhHistogram& segment, const CrhHistogram& view, int max_peaks = 5,
                                   double accept = 0.8);

/// The transform mapping the view's camera coordinates to the segment's: the view
/// centroid's direction onto the segment centroid's, rolled by `roll` about that direction,
/// and the centroids made to coincide.
Eigen::Matrix4d roll_transform(const Eigen::Vector3d& centroid_segment, const Eigen::Vector3d& centroid_view,
                               double roll);

}  // namespace binpick::perception
