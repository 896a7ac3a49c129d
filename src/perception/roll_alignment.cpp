#include "binpick/perception/roll_alignment.hpp"

#include <algorithm>
#include <cmath>
#include <complex>

#include <Eigen/Geometry>

namespace binpick::perception {
namespace {

// PCL's CRH layout: [0] DC, then (re, im) of frequencies 1..44, then [89] Nyquist.
std::complex<double> coefficient(const CrhHistogram& h, int f) {
  if (f == 0) return {h[0], 0.0};
  if (f == 45) return {h[89], 0.0};
  return {h[static_cast<std::size_t>(2 * f - 1)], h[static_cast<std::size_t>(2 * f)]};
}

// Rotation taking direction d onto +z.
Eigen::Matrix3d to_z(const Eigen::Vector3d& d) {
  return Eigen::Quaterniond::FromTwoVectors(d.normalized(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace

std::vector<double> crh_roll_peaks(const CrhHistogram& segment, const CrhHistogram& view, int max_peaks, double accept) {
  constexpr int kSamples = 180;
  // Phase correlation: corr(phi) = sum_f Re(S_f conj(V_f) e^{i f phi}) / |S_f V_f|, which
  // peaks where the segment's histogram is the view's shifted by phi.
  std::vector<std::complex<double>> product(46);
  for (int f = 0; f <= 45; ++f) {
    const std::complex<double> p = coefficient(segment, f) * std::conj(coefficient(view, f));
    product[static_cast<std::size_t>(f)] = std::abs(p) > 1e-12 ? p / std::abs(p) : std::complex<double>(0.0, 0.0);
  }
  std::vector<std::pair<double, int>> scored(kSamples);
  for (int j = 0; j < kSamples; ++j) {
    const double phi = 2.0 * M_PI * j / kSamples;
    double c = product[0].real();
    for (int f = 1; f < 45; ++f) c += 2.0 * (product[static_cast<std::size_t>(f)] * std::polar(1.0, f * phi)).real();
    c += (product[45] * std::polar(1.0, 45 * phi)).real();
    scored[static_cast<std::size_t>(j)] = {c, j};
  }
  std::sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) {
    return a.first > b.first || (a.first == b.first && a.second < b.second);
  });
  std::vector<double> peaks;
  std::vector<int> taken;
  for (const auto& entry : scored) {
    const int j = entry.second;  // (a lambda may not capture a structured binding before C++20)
    if (entry.first < accept * scored[0].first || static_cast<int>(peaks.size()) >= max_peaks) break;
    const bool near = std::any_of(taken.begin(), taken.end(), [&](int t) {
      const int d = std::abs(t - j);
      return std::min(d, kSamples - d) <= 5;
    });
    if (near) continue;
    taken.push_back(j);
    peaks.push_back(2.0 * M_PI * j / kSamples);
  }
  return peaks;
}

Eigen::Matrix4d roll_transform(const Eigen::Vector3d& centroid_segment, const Eigen::Vector3d& centroid_view,
                               double roll) {
  const Eigen::Matrix3d R = to_z(centroid_segment).transpose() * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()) *
                            to_z(centroid_view);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = centroid_segment - R * centroid_view;
  return T;
}

}  // namespace binpick::perception
