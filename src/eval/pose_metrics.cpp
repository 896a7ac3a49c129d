#include "binpick/eval/pose_metrics.hpp"
#include "internal/pcl_cloud.hpp"

#include <limits>

#include <pcl/kdtree/kdtree_flann.h>

namespace binpick::eval {

double add_error(const std::vector<Eigen::Vector3f>& model, const Pose& T_a, const Pose& T_b) {
  if (model.empty()) return 0.0;
  double sum = 0.0;
  for (const auto& p : model) sum += (T_a * p.cast<double>() - T_b * p.cast<double>()).norm();
  return sum / static_cast<double>(model.size());
}

double adds_error(const std::vector<Eigen::Vector3f>& model, const Pose& T_a, const Pose& T_b) {
  if (model.empty()) return 0.0;
  auto target = std::make_shared<Cloud>();
  for (const auto& p : model) {
    const Vec3 q = T_b * p.cast<double>();
    target->push_back(pcl::PointXYZ(static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())));
  }
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
  tree.setInputCloud(target);
  std::vector<int> index(1);
  std::vector<float> d2(1);
  double sum = 0.0;
  for (const auto& p : model) {
    const Vec3 q = T_a * p.cast<double>();
    tree.nearestKSearch(pcl::PointXYZ(static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())), 1,
                        index, d2);
    sum += std::sqrt(static_cast<double>(d2[0]));
  }
  return sum / static_cast<double>(model.size());
}

SymmetricError add_symmetric_error(const std::vector<Eigen::Vector3f>& model, const Pose& T_est, const Pose& T_truth,
                                   const std::vector<Pose>& symmetries) {
  SymmetricError best{add_error(model, T_est, T_truth), T_truth};
  const double n = static_cast<double>(std::max<std::size_t>(model.size(), 1));
  for (const auto& S : symmetries) {
    const Pose T = T_truth * S;
    double sum = 0.0;
    for (const auto& p : model) {
      sum += (T_est * p.cast<double>() - T * p.cast<double>()).norm();
      if (sum >= best.error * n) break;  // this copy is no nearer
    }
    if (sum < best.error * n) best = {sum / n, T};
  }
  return best;
}

double mssd_error(const std::vector<Vec3>& vertices, const Pose& T_est, const Pose& T_truth,
                  const std::vector<Pose>& symmetries) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& S : symmetries) {
    const Pose T = T_truth * S;
    double worst = 0.0;
    for (const auto& v : vertices) {
      worst = std::max(worst, (T_est * v - T * v).norm());
      if (worst >= best) break;
    }
    best = std::min(best, worst);
  }
  return best;
}

double mspd_error(const std::vector<Vec3>& vertices, const geometry::Intrinsics& k, const Pose& T_camera_est,
                  const Pose& T_camera_truth, const std::vector<Pose>& symmetries) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& S : symmetries) {
    const Pose T = T_camera_truth * S;
    double worst = 0.0;
    for (const auto& v : vertices) {
      worst = std::max(worst, (k.project(T_camera_est * v) - k.project(T * v)).norm());
      if (worst >= best) break;
    }
    best = std::min(best, worst);
  }
  return best;
}

double rotation_error(const Pose& T_a, const Pose& T_b) {
  return Eigen::AngleAxisd(T_a.linear().transpose() * T_b.linear()).angle();
}

}  // namespace binpick::eval
