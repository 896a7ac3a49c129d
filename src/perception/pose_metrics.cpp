#include "binpick/perception/pose_metrics.hpp"

#include <pcl/kdtree/kdtree_flann.h>

namespace binpick::perception {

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

double pose_error(const std::vector<Eigen::Vector3f>& model, const Pose& T_a, const Pose& T_b, bool symmetric) {
  return symmetric ? adds_error(model, T_a, T_b) : add_error(model, T_a, T_b);
}

double rotation_error(const Pose& T_a, const Pose& T_b) {
  return Eigen::AngleAxisd(T_a.linear().transpose() * T_b.linear()).angle();
}

}  // namespace binpick::perception
