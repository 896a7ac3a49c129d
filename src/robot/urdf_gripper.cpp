#include "binpick/robot/urdf_gripper.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

#include <Eigen/Geometry>

#include "binpick/error.hpp"

namespace binpick::robot {
namespace {

// The link that heads the rigid body `link` belongs to (the first link up the tree that a
// joint moves, or the root).
std::string body_head(const RobotModel& robot, std::string link) {
  while (robot.driving_joint(link) < 0 && !robot.parent_link(link).empty()) link = robot.parent_link(link);
  return link;
}

std::string vec(const Vec3& v) {
  char text[96];
  std::snprintf(text, sizeof text, "(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z());
  return text;
}

struct Extent {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 sum = Vec3::Zero();
  int n = 0;
  void add(const Vec3& p) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); sum += p; ++n; }
  Vec3 centroid() const { return sum / std::max(n, 1); }
};

// The finger links' vertices in the tool frame at q, per side (0: -x, 1: +x), and per link.
struct FingerPoints {
  Extent side[2], all;
  std::vector<Extent> link;
};

// In the frame R_tool_frame (axes in the tool frame, origin the tool's), at q. The sides hold
// the points at z >= z_min only: the fingers' distal part, where the pads are (a finger's mount
// near the palm may reach across the closing line, beside the other finger's).
FingerPoints finger_points(const RobotModel& robot, const std::string& tool_link, const UrdfGripper& g,
                           const std::vector<std::vector<Vec3>>& vertices, const Eigen::VectorXd& q,
                           const Mat3& R_tool_frame = Mat3::Identity(), double z_min = -std::numeric_limits<double>::infinity()) {
  FingerPoints out;
  const Pose T_frame_root = Pose(R_tool_frame.transpose()) * robot.forward(tool_link, q).inverse();
  for (std::size_t k = 0; k < g.finger_links.size(); ++k) {
    const Pose T_frame_link = T_frame_root * robot.forward(g.finger_links[k], q);
    Extent e;
    for (const Vec3& v : vertices[k]) {
      const Vec3 p = T_frame_link * v;
      e.add(p);
      if (!g.side.empty() && p.z() >= z_min) out.side[g.side[k] > 0 ? 1 : 0].add(p);
      out.all.add(p);
    }
    out.link.push_back(e);
  }
  return out;
}

Eigen::VectorXd fingers_at(const UrdfGripper& g, Eigen::VectorXd q, double s) {
  for (std::size_t i = 0; i < g.finger_joints.size(); ++i) q[g.finger_joints[i]] = g.q_open[i] + s * (g.q_closed[i] - g.q_open[i]);
  return q;
}

constexpr int kGapSamples = UrdfGripper::kGapSamples;

double gap(const FingerPoints& f) { return f.side[1].lo.x() - f.side[0].hi.x(); }

// The finger links: hung by a joint from the hand's rigid body (off the tool's chain), and
// below them; each with the index of its finger's root link.
struct FingerTree {
  std::map<std::string, int> group;  // finger link -> its finger root's index in roots
  std::vector<std::string> roots;
};

FingerTree collect_fingers(const RobotModel& robot, const std::string& tool_link, const std::string& hand, const UrdfGripperParams& params,
                           const std::string& source, UrdfGripper& g) {
  const std::vector<int> chain = robot.chain_joints(tool_link);
  const auto& joints = robot.joints();
  const auto named = [&](int j) {
    return params.finger_joints.empty() ||
           std::find(params.finger_joints.begin(), params.finger_joints.end(), joints[static_cast<std::size_t>(j)].name) !=
               params.finger_joints.end();
  };
  FingerTree tree;
  auto& group = tree.group;
  auto& roots = tree.roots;
  for (const std::string& link : robot.links()) {
    const std::string& parent = robot.parent_link(link);
    if (parent.empty()) continue;
    const int j = robot.driving_joint(link);
    if (group.count(parent)) {
      group[link] = group[parent];
    } else if (j >= 0 && std::find(chain.begin(), chain.end(), j) == chain.end() && named(j) && body_head(robot, parent) == hand) {
      group[link] = static_cast<int>(roots.size());
      roots.push_back(link);
    } else {
      continue;
    }
    g.finger_links.push_back(link);
    if (j >= 0 && std::find(g.finger_joints.begin(), g.finger_joints.end(), j) == g.finger_joints.end()) g.finger_joints.push_back(j);
  }
  for (const std::string& name : params.finger_joints) {
    const auto it = std::find_if(joints.begin(), joints.end(), [&](const Joint& j) { return j.name == name; });
    if (it == joints.end() || std::find(g.finger_joints.begin(), g.finger_joints.end(), int(it - joints.begin())) == g.finger_joints.end())
      throw InputError(source, "gripper.finger_joints",
                       "'" + name + "' is not a movable joint hanging from " + tool_link + "'s rigid body (" + hand + ")");
  }
  return tree;
}

// Which limit opens each joint: the one with the wider spread of the finger links across the
// closing line, the others at mid-range; each finger link's side. The closing line (returned,
// not normalized, outward for the +x side): the largest motion of a finger root.
Vec3 open_and_sides(const RobotModel& robot, const std::string& tool_link, const FingerTree& tree,
                    const std::vector<std::vector<Vec3>>& vertices, UrdfGripper& g) {
  const auto& joints = robot.joints();
  const auto& group = tree.group;
  const auto& roots = tree.roots;
  const Eigen::VectorXd q_mid = [&] {
    Eigen::VectorXd q = robot.home();
    for (int j : g.finger_joints) q[j] = (joints[static_cast<std::size_t>(j)].lower + joints[static_cast<std::size_t>(j)].upper) / 2;
    return q;
  }();
  const auto root_centres = [&](const Eigen::VectorXd& q) {
    const auto f = finger_points(robot, tool_link, g, vertices, q);
    std::vector<Vec3> c(roots.size(), Vec3::Zero());
    std::vector<int> n(roots.size(), 0);
    for (std::size_t k = 0; k < g.finger_links.size(); ++k) {
      const int r = group.at(g.finger_links[k]);
      c[static_cast<std::size_t>(r)] += f.link[k].centroid() * f.link[k].n;
      n[static_cast<std::size_t>(r)] += f.link[k].n;
    }
    for (std::size_t r = 0; r < roots.size(); ++r) c[r] /= std::max(n[r], 1);
    return c;
  };
  const auto spread = [&](const std::vector<Vec3>& c) {
    double s = 0;
    for (const auto& a : c)
      for (const auto& b : c) s = std::max(s, (a - b).norm());
    return s;
  };
  for (int j : g.finger_joints) {
    const Joint& joint = joints[static_cast<std::size_t>(j)];
    Eigen::VectorXd lo = q_mid, hi = q_mid;
    lo[j] = joint.lower;
    hi[j] = joint.upper;
    const bool upper_opens = spread(root_centres(hi)) > spread(root_centres(lo));
    g.q_open.push_back(upper_opens ? joint.upper : joint.lower);
    g.q_closed.push_back(upper_opens ? joint.lower : joint.upper);
  }
  const Eigen::VectorXd q_open = fingers_at(g, robot.home(), 0), q_closed = fingers_at(g, robot.home(), 1);
  const auto open_centres = root_centres(q_open), closed_centres = root_centres(q_closed);
  Vec3 closing = Vec3::Zero();
  for (std::size_t r = 0; r < roots.size(); ++r) {
    const Vec3 d = open_centres[r] - closed_centres[r];  // outward, for a finger on the +x side
    if (d.norm() > closing.norm()) closing = d.x() >= 0 ? d : Vec3(-d);
  }
  for (const auto& link : g.finger_links) {
    const auto r = static_cast<std::size_t>(group.at(link));
    const Vec3 d = open_centres[r] - closed_centres[r];
    g.side.push_back((d.norm() > 1e-6 ? d.dot(closing) : open_centres[r].dot(closing)) >= 0 ? 1 : -1);
  }

  return closing;
}

// The tool frame against the fingers, fully open: the frame the fingers define (x the closing
// line, z from the hand's origin to the fingers, the origin between the fingertips) in the
// tool's, checked; then the fingers' geometry and their gap from open to closed.
void measure_fingers(const RobotModel& robot, const std::string& tool_link, const std::string& hand, Vec3 closing,
                     const std::vector<std::vector<Vec3>>& vertices, const UrdfGripperParams& params, const std::string& source,
                     UrdfGripper& g) {
  const Eigen::VectorXd q_open = fingers_at(g, robot.home(), 0);
  if (closing.norm() < 1e-6)
    throw InputError(source, "gripper.finger_joints", "the finger joints below " + tool_link + " do not move the fingers apart");
  closing.normalize();
  const Pose T_tool_hand = robot.forward(tool_link, q_open).inverse() * robot.forward(hand, q_open);
  Vec3 approach = finger_points(robot, tool_link, g, vertices, q_open).all.centroid() - T_tool_hand.translation();
  approach = (approach - approach.dot(closing) * closing).normalized();
  Mat3 R_tool_fingers;
  R_tool_fingers << closing, approach.cross(closing), approach;
  const Extent whole = finger_points(robot, tool_link, g, vertices, q_open, R_tool_fingers).all;
  const double z_distal = (whole.lo.z() + whole.hi.z()) / 2;
  const auto f = finger_points(robot, tool_link, g, vertices, q_open, R_tool_fingers, z_distal);
  const double y_lo = std::min(f.side[0].lo.y(), f.side[1].lo.y()), y_hi = std::max(f.side[0].hi.y(), f.side[1].hi.y());
  const Vec3 centre = R_tool_fingers * Vec3((f.side[0].hi.x() + f.side[1].lo.x()) / 2, (y_lo + y_hi) / 2, whole.hi.z());
  const double cos_max = std::cos(params.max_axis_deg * M_PI / 180);
  if (f.side[0].n == 0 || f.side[1].n == 0)
    throw InputError(source, "gripper.finger_joints", "the fingers below " + tool_link + " do not close from two sides");
  if (closing.x() < cos_max || approach.z() < cos_max || centre.cwiseAbs().maxCoeff() > params.tolerance) {
    const Vec3 rpy = R_tool_fingers.eulerAngles(2, 1, 0).reverse() * (180 / M_PI);
    throw InputError(source, "robot.tool_link",
                     tool_link + " does not match the fingers (" + std::to_string(g.finger_links.size()) +
                         " links moved by the finger joints): its x must lie along the closing line, its z point from the "
                         "palm to the fingertips and its origin sit between the fingertips; in " + tool_link +
                         "'s frame the closing line is along " + vec(closing) + ", the approach along " + vec(approach) +
                         " and the fingertips' centre at " + vec(centre) + " m (the frame that fits: parent " + tool_link +
                         ", xyz " + vec(centre) + ", rpy_deg " + vec(rpy) + ")");
  }
  g.geometry.max_opening = gap(f);
  g.geometry.finger_length = whole.hi.z() - whole.lo.z();
  g.geometry.finger_width = y_hi - y_lo;
  g.geometry.finger_thickness = ((f.side[0].hi.x() - f.side[0].lo.x()) + (f.side[1].hi.x() - f.side[1].lo.x())) / 2;
  for (int k = 0; k <= kGapSamples; ++k)
    g.gaps.push_back(gap(finger_points(robot, tool_link, g, vertices, fingers_at(g, q_open, double(k) / kGapSamples), R_tool_fingers, z_distal)));
  g.geometry.min_opening = std::max(0.0, g.gaps.back());
  for (int k = 1; k <= kGapSamples; ++k)
    if (!(g.gaps[k] < g.gaps[k - 1]))
      throw InputError(source, "gripper.finger_joints", "the gap between the fingers below " + tool_link +
                                                            " does not shrink steadily from open to closed");
}

}  // namespace

std::optional<UrdfGripper> find_urdf_gripper(const RobotModel& robot, const std::string& tool_link,
                                             const UrdfGripperParams& params, const std::string& source) {
  if (!robot.has_link(tool_link)) throw InputError(source, "robot.tool_link", "the URDF has no link '" + tool_link + "'");
  const std::string hand = body_head(robot, tool_link);
  UrdfGripper g;
  const FingerTree tree = collect_fingers(robot, tool_link, hand, params, source, g);
  if (g.finger_joints.empty()) return std::nullopt;
  std::sort(g.finger_joints.begin(), g.finger_joints.end());
  std::vector<std::vector<Vec3>> vertices;
  for (const auto& link : g.finger_links) vertices.push_back(robot.collision_vertices(link));
  const Vec3 closing = open_and_sides(robot, tool_link, tree, vertices, g);
  measure_fingers(robot, tool_link, hand, closing, vertices, params, source, g);
  return g;
}

double UrdfGripper::opening(const RobotModel& robot, const std::string& tool_link, const Eigen::VectorXd& q) const {
  std::vector<std::vector<Vec3>> vertices;
  for (const auto& link : finger_links) vertices.push_back(robot.collision_vertices(link));
  return gap(finger_points(robot, tool_link, *this, vertices, q, Mat3::Identity(), -geometry.finger_length / 2));
}

Eigen::VectorXd UrdfGripper::with_opening(const Eigen::VectorXd& q, double opening_m) const {
  // The gap falls steadily from open (s = 0) to closed (s = 1): interpolated in the sampled gaps.
  const double target = std::clamp(opening_m, geometry.min_opening, geometry.max_opening);
  int k = 1;
  while (k < kGapSamples && gaps[static_cast<std::size_t>(k)] > target) ++k;
  const double a = gaps[static_cast<std::size_t>(k - 1)], b = gaps[static_cast<std::size_t>(k)];
  return fingers_at(*this, q, (k - 1 + (a - target) / std::max(a - b, 1e-12)) / kGapSamples);
}

}  // namespace binpick::robot
