#include "binpick/planning/grasp_selection.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>

#include "binpick/error.hpp"
#include "binpick/detail/parallel.hpp"

namespace binpick::planning {

std::string to_string(GraspRejection r) {
  switch (r) {
    case GraspRejection::None: return "none";
    case GraspRejection::Approach: return "approach";
    case GraspRejection::PredictedFailure: return "predicted_failure";
    case GraspRejection::FailedBefore: return "failed_before";
    case GraspRejection::Unreachable: return "unreachable";
    case GraspRejection::Collision: return "collision";
    case GraspRejection::NotChecked: return "not_checked";
  }
  return "unknown";
}

GraspSelector::GraspSelector(RobotPlacement robot, geometry::Bin bin, geometry::Table table, SweptVolume volume,
                             GraspSelectionParams params, std::optional<SweptVolumeDiscriminator> discriminator)
    : robot_(std::move(robot)), bin_(std::move(bin)), volume_(std::move(volume)), params_(params), discriminator_(std::move(discriminator)) {
  if (robot_.tool_link.empty() || !robot_.robot.has_link(robot_.tool_link))
    throw InputError("parameter", "robot.tool_link", "robot " + robot_.robot.name() + " has no tool link '" + robot_.tool_link + "'");
  if (robot_.q_current.size() == 0) robot_.q_current = robot_.robot.home();
  robot_.robot.forward(robot_.tool_link, robot_.q_current);  // throws for a configuration of the wrong size
  GraspSelectionParams::schema().validate(params_, "grasp_selection.");
  if (discriminator_ && discriminator_->feature_size() != volume_.feature_size())
    throw InputError("parameter", "model", "the discriminator takes " + std::to_string(discriminator_->feature_size()) +
                                               " features, the swept volume gives " + std::to_string(volume_.feature_size()));
  obstacles_ = cell_obstacles(bin_, table, robot_.T_world_base);
  moving_joints_ = robot_.robot.chain_joints(robot_.tool_link);  // the fingers hang from it
}

GraspSelector::Reach GraspSelector::reach(const Pose& T_world_tool, double opening, const Eigen::VectorXd& q_start,
                                          const Eigen::VectorXd* q_given) const {
  Reach r;
  if (q_given) {
    r.q = *q_given;
  } else {
    const auto ik = robot_.robot.inverse(robot_.tool_link, robot_.T_world_base.inverse() * T_world_tool, q_start, params_.ik);
    if (!ik.found) {
      r.rejection = GraspRejection::Unreachable;
      r.reason = "no IK solution within the joint limits (closest: " + std::to_string(ik.position_error * 1000) + " mm off)";
      return r;
    }
    r.q = ik.q;
  }
  if (robot_.gripper) r.q = robot_.gripper->with_opening(r.q, opening);
  const auto collision = robot_.robot.check_collision(r.q, obstacles_, moving_joints_);
  if (collision.colliding) {
    r.rejection = GraspRejection::Collision;
    r.collision_pairs = collision.pairs;
    for (const auto& [a, b] : collision.pairs) r.reason += (r.reason.empty() ? "" : ", ") + a + " / " + b;
  }
  return r;
}

bool GraspSelector::reach(GraspCandidate& c, const Eigen::VectorXd* q_guess) const {
  auto r = reach(c.T_world_tool, c.opening, robot_.q_current, q_guess);
  c.q = std::move(r.q);
  if (r.rejection == GraspRejection::None) return true;
  c.rejection = r.rejection;
  c.reason = std::move(r.reason);
  c.collision_pairs = std::move(r.collision_pairs);
  return false;
}

std::optional<Eigen::VectorXd> GraspSelector::wrist_half_turn(const Eigen::VectorXd& q, const Pose& T_world_tool) const {
  // The last revolute joint before the tool, turned by half a turn either way within its
  // limits, when that is the pose (a wrist joint about the approach): no IK needed.
  const auto chain = robot_.robot.chain_joints(robot_.tool_link);
  for (auto j = chain.rbegin(); j != chain.rend(); ++j) {
    const auto& joint = robot_.robot.joints()[static_cast<std::size_t>(*j)];
    if (joint.prismatic) continue;
    for (double turn : {M_PI, -M_PI}) {
      Eigen::VectorXd turned = q;
      turned[*j] += turn;
      if (turned[*j] < joint.lower || turned[*j] > joint.upper) continue;
      const Pose T = robot_.T_world_base * robot_.robot.forward(robot_.tool_link, turned);
      if ((T.translation() - T_world_tool.translation()).norm() < 1e-6 &&
          Eigen::AngleAxisd(T.linear().transpose() * T_world_tool.linear()).angle() < 1e-6)
        return turned;
    }
    break;
  }
  return std::nullopt;
}

bool GraspSelector::check_robot(GraspCandidate& c) const {
  if (reach(c)) return true;
  if (c.rejection != GraspRejection::Collision) return false;
  // The fingers are symmetric, the wrist is not (the camera sits on one side): the same grasp
  // half a turn about its approach may clear what this one hits.
  GraspCandidate other = c;
  other.T_world_tool = c.T_world_tool * Eigen::AngleAxisd(M_PI, Vec3::UnitZ());
  other.feature = volume_.half_turned(c.feature);
  other.half_turned = true;
  other.rejection = GraspRejection::None;
  other.reason.clear();
  if (discriminator_) {
    other.probability = discriminator_->probability(other.feature.values);
    other.index = grasp_index(params_, other.probability, other.height, other.feature.approach_angle, other.clearance);
    if (other.probability < params_.min_probability) return false;
  }
  const auto q_turned = wrist_half_turn(c.q, other.T_world_tool);
  if (!reach(other, q_turned ? &*q_turned : nullptr)) {
    c.reason += "; half a turn about the approach: " + other.reason;
    return false;
  }
  c = std::move(other);
  return true;
}

namespace {

// T turned by `angle` about its closing line (the tool's x through the contacts, contact_depth
// behind the tips).
Pose turned(const Pose& T, double angle, double contact_depth) {
  const Vec3 line = T * Vec3(0, 0, -contact_depth);
  return Pose(Eigen::Translation3d(line)) * Eigen::AngleAxisd(angle, Vec3(T.linear().col(0))) * Pose(Eigen::Translation3d(-line)) * T;
}

}  // namespace

void GraspSelector::turn_towards_down(GraspCandidate& c, const Grasp& grasp, const perception::NearestNeighbors& object_world) const {
  const Vec3 x = c.T_world_tool.linear().col(0), z = c.T_world_tool.linear().col(2);
  const Vec3 down = -bin_.T_world_bin.linear().col(2);
  const Vec3 target = down - down.dot(x) * x;  // straight down, as far as turning about x allows
  if (target.norm() < 1e-6) return;            // closing vertically: every approach is horizontal
  const double angle = std::atan2(z.cross(target.normalized()).dot(x), z.dot(target.normalized()));
  // Of the turns towards down in 10-degree steps, the largest that keeps the fingers and the
  // palm clear of the object.
  for (int step = static_cast<int>(std::ceil(std::abs(angle) / (10 * M_PI / 180))); step > 0; --step) {
    const Pose T = turned(c.T_world_tool, std::copysign(std::min(std::abs(angle), step * 10 * M_PI / 180), angle), grasp.contact_depth);
    if (gripper_clear(T, volume_.gripper(), c.opening, object_world, 0.001)) {
      c.T_world_tool = T;
      return;
    }
  }
}

namespace {

// Each detected object at its pose: its model points as a kd-tree and their centroid, the same
// at each alternative pose, its own scene points, and its top over the bin depth.
struct PosedObject {
  std::optional<perception::NearestNeighbors> target;
  Vec3 centroid = Vec3::Zero();
  std::vector<perception::NearestNeighbors> alternative_targets;
  std::vector<Vec3> alternative_centroids;
  std::vector<bool> is_target;  ///< per scene point
  double height = 0;            ///< [x the bin depth], in [0, 1]
};

std::vector<PosedObject> posed_objects(const std::vector<DetectedObject>& objects, const std::vector<Eigen::Vector3f>& model_points,
                                       const perception::NearestNeighbors& scene, const SweptVolume& volume, const geometry::Bin& bin,
                                       int num_threads) {
  const Pose T_bin_world = bin.T_world_bin.inverse();
  std::vector<PosedObject> posed(objects.size());
  binpick::detail::parallel_for(static_cast<int>(objects.size()), num_threads, [&](int k) {
    const auto o = static_cast<std::size_t>(k);
    auto& mine = posed[o];
    std::vector<Eigen::Vector3f> points;
    double top = -1e18;
    for (const auto& p : model_points) {
      points.push_back((objects[o].T_world_object * p.cast<double>()).cast<float>());
      top = std::max(top, (T_bin_world * points.back().cast<double>()).z());
    }
    mine.height = std::clamp(top / bin.inner_size.z(), 0.0, 1.0);
    mine.target.emplace(points);
    mine.centroid = centroid_of(points);
    mine.is_target = volume.target_points(scene, *mine.target);
    for (const Pose& T : objects[o].alternatives) {
      std::vector<Eigen::Vector3f> at_alternative;
      for (const auto& p : model_points) at_alternative.push_back((T * p.cast<double>()).cast<float>());
      mine.alternative_targets.emplace_back(at_alternative);
      mine.alternative_centroids.push_back(centroid_of(at_alternative));
    }
  });
  return posed;
}

// Fingertips below the bottom: the grasp backed off along its approach (the contacts move
// towards the tips), while the contacts stay on the pads and the pads on the object (a plate
// or a washer lying flat is taken by the lowest millimetres of the pads). Its grip when it
// was backed off.
std::optional<Grip> back_off_from_bottom(GraspCandidate& c, const Grasp& grasp, const PosedObject& object, const Pose& T_bin_world,
                                         const geometry::GripperGeometry& gripper, const GraspSelectionParams& p) {
  double lowest = 1e18;
  for (double x : {c.opening / 2, c.opening / 2 + gripper.finger_thickness})
    for (double sx : {-1.0, 1.0})
      for (double sy : {-1.0, 1.0})
        lowest = std::min(lowest, (T_bin_world * (c.T_world_tool * Vec3(sx * x, sy * gripper.finger_width / 2, 0))).z());
  const double up = -(T_bin_world.linear() * c.T_world_tool.linear().col(2)).z();  // of the way back
  if (!(lowest < p.bottom_clearance && up > 1e-6)) return std::nullopt;
  const double backoff = (p.bottom_clearance - lowest) / up;
  if (backoff > (grasp.contact_depth > 0 ? grasp.contact_depth : p.max_backoff)) return std::nullopt;
  Pose backed = c.T_world_tool;
  backed.translation() -= backoff * c.T_world_tool.linear().col(2);
  const Grip grip = grip_of(*object.target, object.centroid, backed, c.opening, gripper, -Vec3::UnitZ());
  if (grip.pad_depth < p.min_pad_overlap) return std::nullopt;
  c.backoff = backoff;
  c.T_world_tool = backed;
  return grip;
}

// Whether the grasp holds the object at each of its alternative poses too: the open gripper
// clear of it and the pads on it.
bool holds_at_alternatives(const GraspCandidate& c, const PosedObject& object, const geometry::GripperGeometry& gripper, double min_pad_overlap) {
  for (std::size_t a = 0; a < object.alternative_targets.size(); ++a) {
    const auto& target = object.alternative_targets[a];
    if (!gripper_clear(c.T_world_tool, gripper, c.opening, target, 0.001) ||
        grip_of(target, object.alternative_centroids[a], c.T_world_tool, c.opening, gripper, -Vec3::UnitZ()).pad_depth < min_pad_overlap)
      return false;
  }
  return true;
}

}  // namespace

std::vector<GraspCandidate> GraspSelector::candidates(const std::vector<DetectedObject>& objects, const std::vector<Grasp>& grasps,
                                                      const std::vector<Eigen::Vector3f>& model_points,
                                                      const std::vector<Eigen::Vector3f>& scene_world) const {
  if (model_points.empty()) throw InputError("parameter", "model_points", "the object model has no points");
  std::vector<GraspCandidate> all;
  if (objects.empty()) return all;
  // An empty scene: a tree of one point far away, so that every swept volume is empty.
  const perception::NearestNeighbors scene(scene_world.empty() ? std::vector<Eigen::Vector3f>{Eigen::Vector3f::Constant(1e3f)} : scene_world,
                                           params_.num_threads);
  const Pose T_bin_world = bin_.T_world_bin.inverse();
  Eigen::AlignedBox3f model_box;
  for (const auto& p : model_points) model_box.extend(p);
  const double object_size = model_box.diagonal().norm();
  const auto posed = posed_objects(objects, model_points, scene, volume_, bin_, params_.num_threads);
  const std::vector<double> turns = params_.turn_towards_down ? params_.turns_deg : std::vector<double>{0.0};
  const auto grasp_of = [&](std::size_t o, std::size_t g) -> const Grasp& {
    return g < grasps.size() ? grasps[g] : objects[o].own_grasps[g - grasps.size()];
  };
  std::vector<std::size_t> object_of;  // of each candidate
  for (std::size_t o = 0; o < objects.size(); ++o)
    for (std::size_t g = 0; g < grasps.size() + objects[o].own_grasps.size(); ++g)
      for (double turn : turns) {
        GraspCandidate c;
        c.object_id = objects[o].id;
        c.grasp = static_cast<int>(g);
        c.turn_deg = turn;
        c.T_world_tool = objects[o].T_world_object * grasp_of(o, g).T_object_tool;
        c.opening = grasp_of(o, g).opening;
        c.height = posed[o].height;
        all.push_back(c);
        object_of.push_back(o);
      }
  const double max_approach = params_.max_approach_deg * M_PI / 180;
  const auto& p = params_;
  const auto& gripper = volume_.gripper();
  binpick::detail::parallel_for(static_cast<int>(all.size()), p.num_threads, [&](int k) {
    auto& c = all[static_cast<std::size_t>(k)];
    const auto& object = posed[object_of[static_cast<std::size_t>(k)]];
    const auto& grasp = grasp_of(object_of[static_cast<std::size_t>(k)], static_cast<std::size_t>(c.grasp));
    if (p.turn_towards_down) {
      turn_towards_down(c, grasp, *object.target);
      if (c.turn_deg != 0) {
        c.T_world_tool = turned(c.T_world_tool, c.turn_deg * M_PI / 180, grasp.contact_depth);
        if (!gripper_clear(c.T_world_tool, gripper, c.opening, *object.target, 0.001)) {
          c.rejection = GraspRejection::Collision;
          c.reason = "the open gripper would hit the object itself";
        }
      }
    }
    auto grip = back_off_from_bottom(c, grasp, object, T_bin_world, gripper, p);
    if (!grip) grip = grip_of(*object.target, object.centroid, c.T_world_tool, c.opening, gripper, -Vec3::UnitZ());  // world z is up
    c.feature = volume_.feature(scene, object.is_target, c.T_world_tool, c.opening, {grasp.contact_quality, object_size, *grip});
    c.holds_for_alternatives = holds_at_alternatives(c, object, gripper, p.min_pad_overlap);
    c.clearance = swept_clearance(c.feature, volume_.cell_count());
    if (discriminator_) c.probability = discriminator_->probability(c.feature.values);
    c.index = grasp_index(p, c.probability, c.height, c.feature.approach_angle, c.clearance);
    if (c.rejection != GraspRejection::None) return;  // the turn hits the object itself
    if (c.feature.approach_angle > max_approach) {
      c.rejection = GraspRejection::Approach;
      c.reason = "approach " + std::to_string(c.feature.approach_angle * 180 / M_PI) + " deg from straight down (max " +
                 std::to_string(p.max_approach_deg) + ")";
    } else if (discriminator_ && c.probability < p.min_probability) {
      c.rejection = GraspRejection::PredictedFailure;
      c.reason = "predicted success " + std::to_string(c.probability) + " < " + std::to_string(p.min_probability);
    }
  });
  return all;
}

GraspChoice GraspSelector::choose(const std::vector<DetectedObject>& objects, const std::vector<Grasp>& grasps,
                                  const std::vector<Eigen::Vector3f>& model_points,
                                  const std::vector<Eigen::Vector3f>& scene_world,
                                  const std::vector<std::pair<int, int>>& failed) const {
  GraspChoice choice;
  auto all = candidates(objects, grasps, model_points, scene_world);
  for (auto& c : all)
    if (c.rejection == GraspRejection::None && std::find(failed.begin(), failed.end(), std::make_pair(c.object_id, c.grasp)) != failed.end()) {
      c.rejection = GraspRejection::FailedBefore;
      c.reason = "this grasp of this object failed before";
    }
  const auto& p = params_;
  // Rank: grasps that hold under every alternative pose first; then by the index with a
  // discriminator, or the baseline's highest object's grasps in order.
  std::vector<std::size_t> order(all.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (all[a].holds_for_alternatives != all[b].holds_for_alternatives) return all[a].holds_for_alternatives;
    if (discriminator_) return all[a].index > all[b].index;
    const bool clear_a = all[a].feature.points_in_volume == 0, clear_b = all[b].feature.points_in_volume == 0;
    if (p.without_model == ModelFreeRank::ClearFingersFirst && clear_a != clear_b) return clear_a;
    return all[a].height > all[b].height;
  });
  std::vector<std::size_t> open;
  for (std::size_t i : order)
    if (all[i].rejection == GraspRejection::None) open.push_back(i);
  // IK and collision, a fixed batch at a time in rank order, until one is feasible.
  bool found = false;
  std::size_t next = 0;
  while (!found && next < open.size()) {
    const std::size_t end = std::min(open.size(), next + static_cast<std::size_t>(p.check_batch));
    binpick::detail::parallel_for(static_cast<int>(end - next), p.num_threads,
                         [&](int k) { check_robot(all[open[next + static_cast<std::size_t>(k)]]); });
    for (std::size_t i = next; i < end; ++i) found |= all[open[i]].rejection == GraspRejection::None;
    next = end;
  }
  for (std::size_t i = next; i < open.size(); ++i) {
    all[open[i]].rejection = GraspRejection::NotChecked;
    all[open[i]].reason = "a higher-ranked grasp is feasible";
  }
  // Feasible first, then the unchecked, then the rejected, each in rank order.
  const auto group = [](GraspRejection r) { return r == GraspRejection::None ? 0 : r == GraspRejection::NotChecked ? 1 : 2; };
  std::vector<GraspCandidate> ranked;
  for (int g = 0; g < 3; ++g)
    for (std::size_t i : order)
      if (group(all[i].rejection) == g) ranked.push_back(all[i]);
  choice.candidates = std::move(ranked);
  return choice;
}

const ParamSchema<GraspSelectionParams>& GraspSelectionParams::schema() {
  static const auto schema = [] {
    using P = GraspSelectionParams;
    ParamSchema<P> s;
    s.add("without_model", &P::without_model,
          {{"highest", ModelFreeRank::Highest}, {"clear_fingers_first", ModelFreeRank::ClearFingersFirst}},
          "the ranking without a discriminator: the highest object first (the paper's baseline), or grasps whose fingers "
          "sweep no other object's points first");
    s.add("min_probability", &P::min_probability, "grasps predicted below this are not taken").within(0, 1);
    s.add("max_approach_deg", &P::max_approach_deg, "[deg] approaches further than this from straight down are not tried")
        .within(0, 180);
    s.add("weight_probability", &P::weight_probability, "the index function's weight of the predicted probability").at_least(0);
    s.add("weight_height", &P::weight_height, "... of the object's height in the pile (over the bin depth)").at_least(0);
    s.add("weight_verticality", &P::weight_verticality, "... of the cosine of the approach angle").at_least(0);
    s.add("weight_clearance", &P::weight_clearance, "... of 1 - the occupied share of the swept volume's cells").at_least(0);
    s.add("check_batch", &P::check_batch, "ranked grasps checked (IK, collision) at a time").at_least(1).code_only();
    return s;
  }();
  return schema;
}

}  // namespace binpick::planning
