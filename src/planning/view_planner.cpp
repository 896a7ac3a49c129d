#include "binpick/planning/view_planner.hpp"

#include <algorithm>
#include <cmath>
#include <optional>

#include <Eigen/Geometry>

#include "binpick/error.hpp"
#include "binpick/geometry/polyhedron.hpp"
#include "binpick/planning/occupancy_map.hpp"
#include "binpick/detail/parallel.hpp"

namespace binpick::planning {

std::string to_string(Rejection r) {
  switch (r) {
    case Rejection::None: return "none";
    case Rejection::BelowBottom: return "below_bottom";
    case Rejection::Unreachable: return "unreachable";
    case Rejection::Collision: return "collision";
  }
  return "unknown";
}

Mat3 look_rotation(const Vec3& view, const geometry::Bin& bin, double roll_deg) {
  const Vec3 z = view.normalized();
  const Vec3 down = -bin.T_world_bin.linear().col(2);
  Vec3 y = down - down.dot(z) * z;  // world down on the image plane: the image is upright
  if (y.norm() < 1e-6) y = z.cross(Vec3(bin.T_world_bin.linear().col(0)));  // straight down: x along the bin's x
  y.normalize();
  Mat3 R;
  R.col(0) = y.cross(z);
  R.col(1) = y;
  R.col(2) = z;
  return R * Eigen::AngleAxisd(roll_deg * M_PI / 180.0, Vec3::UnitZ()).toRotationMatrix();
}

ViewPlanner::ViewPlanner(RobotPlacement robot, geometry::Bin bin, geometry::Table table, geometry::DepthCameraParams camera,
                         ViewPlannerParams params)
    : robot_(std::move(robot)), bin_(std::move(bin)), table_(std::move(table)), camera_(camera), params_(std::move(params)) {
  ViewPlannerParams::schema().validate(params_, "view_planning.");
  if (!(params_.bottom_cell > 0)) throw InputError("parameter", "view_planning.bottom_cell", "must be > 0");
  if (!robot_.robot.has_link(robot_.sensor_link))
    throw InputError("parameter", "robot.sensor_link", "robot " + robot_.robot.name() + " has no link '" + robot_.sensor_link + "'");
  if (robot_.q_current.size() == 0) robot_.q_current = robot_.robot.home();
  robot_.robot.forward(robot_.sensor_link, robot_.q_current);  // throws for a configuration of the wrong size
  obstacles_ = cell_obstacles(bin_, table_, robot_.T_world_base);
  moving_joints_ = robot_.robot.chain_joints(robot_.sensor_link);
  filtered_ = filtered();
}

std::vector<robot::Obstacle> cell_obstacles(const geometry::Bin& bin, const geometry::Table& table, const Pose& T_world_base) {
  const Pose T_base_world = T_world_base.inverse();
  const char* names[] = {"bin_bottom", "bin_wall_+x", "bin_wall_-x", "bin_wall_+y", "bin_wall_-y"};
  const auto boxes = bin.boxes();
  std::vector<robot::Obstacle> obstacles;
  for (std::size_t i = 0; i < boxes.size(); ++i) obstacles.push_back({names[i], boxes[i]});
  obstacles.push_back({"table", table.box()});
  for (auto& o : obstacles) o.shape.T_parent_primitive = T_base_world * o.shape.T_parent_primitive;
  return obstacles;
}

std::vector<Vec3> view_directions(int faces) {
  auto normals = geometry::regular_polyhedron_face_normals(faces);
  const auto up = std::max_element(normals.begin(), normals.end(), [](const Vec3& a, const Vec3& b) { return a.z() < b.z(); });
  const Mat3 R = Eigen::Quaterniond::FromTwoVectors(*up, Vec3::UnitZ()).toRotationMatrix();
  for (auto& n : normals) n = R * n;
  return normals;
}

std::vector<ViewCandidate> ViewPlanner::candidates() const {
  const Pose& T_world_bin = bin_.T_world_bin;
  const Vec3 centre = T_world_bin.translation();
  const double tilt = params_.neighbour_deg * M_PI / 180.0;
  std::vector<ViewCandidate> out;
  for (std::size_t k = 0; k < params_.extra_views.size(); ++k) {
    ViewCandidate c;
    c.face = -1;
    c.neighbour = static_cast<int>(k);
    c.T_world_camera = params_.extra_views[k];
    c.distance = (c.T_world_camera.translation() - centre).norm();
    out.push_back(c);
  }
  const auto normals = view_directions(params_.faces);
  for (std::size_t f = 0; f < normals.size(); ++f) {
    // The face normal, then `neighbours` directions tilted around it at even azimuths.
    const Vec3& n0 = normals[f];
    const Vec3 a = (std::abs(n0.z()) > 0.9 ? Vec3::UnitX() : Vec3::UnitZ()).cross(n0).normalized(), b = n0.cross(a);
    for (int k = 0; k <= params_.neighbours; ++k) {
      const double azimuth = 2 * M_PI * (k - 1) / std::max(1, params_.neighbours);
      const Vec3 n_bin = k == 0 ? n0 : Vec3(std::cos(tilt) * n0 + std::sin(tilt) * (std::cos(azimuth) * a + std::sin(azimuth) * b));
      for (double l : params_.distances)
        for (double roll : params_.rolls_deg) {
          ViewCandidate c;
          c.face = static_cast<int>(f);
          c.neighbour = k;
          c.distance = l;
          c.roll_deg = roll;
          const Vec3 n = T_world_bin.linear() * n_bin;
          c.T_world_camera.translation() = centre + l * n;
          c.T_world_camera.linear() = look_rotation(-n, bin_, roll);
          out.push_back(c);
        }
    }
  }
  return out;
}

double ViewPlanner::visible_bottom_area(const Pose& T_world_camera) const {
  const auto walls = bin_.boxes();  // bottom and walls
  const Vec3 eye = T_world_camera.translation();
  const Pose T_camera_world = T_world_camera.inverse();
  const auto& K = camera_.intrinsics;
  const double cell = params_.bottom_cell, lx = bin_.inner_size.x(), ly = bin_.inner_size.y();
  const int nx = std::max(1, static_cast<int>(std::round(lx / cell))), ny = std::max(1, static_cast<int>(std::round(ly / cell)));
  int visible = 0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j) {
      const Vec3 p = bin_.T_world_bin * Vec3(-lx / 2 + (i + 0.5) * lx / nx, -ly / 2 + (j + 0.5) * ly / ny, 0.0);
      const Vec3 q = T_camera_world * p;
      if (q.z() < camera_.min_range || q.z() > camera_.max_range) continue;
      const double u = K.fx * q.x() / q.z() + K.cx, v = K.fy * q.y() / q.z() + K.cy;
      if (u < -0.5 || v < -0.5 || u > K.width - 0.5 || v > K.height - 0.5) continue;
      // The walls hide it, and the bottom itself from a camera below it.
      if (std::any_of(walls.begin(), walls.end(), [&](const auto& w) { return segment_hits_box(eye, p, w); })) continue;
      ++visible;
    }
  return visible * (lx / nx) * (ly / ny);
}

ViewPlan ViewPlanner::plan_first_trial() const {
  return filter_and_score([](const ViewCandidate& c) { return c.visible_bottom; });
}

ViewPlan ViewPlanner::plan_later_trial(const OccupancyMap& map, const std::vector<geometry::TriangleMesh>& objects_world,
                                       const RevealPredictionParams& prediction) const {
  const RevealPredictor predictor(map, objects_world, camera_, prediction);
  ViewPlan plan;
  plan.candidates = filtered_;
  plan.bottom_area = bin_.inner_size.x() * bin_.inner_size.y();
  plan.occluded_cells = predictor.occluded_cells();
  std::vector<RevealPrediction> predicted(plan.candidates.size());
  binpick::detail::parallel_for(static_cast<int>(plan.candidates.size()), params_.num_threads, [&](int k) {
    ViewCandidate& c = plan.candidates[static_cast<std::size_t>(k)];
    if (c.rejection != Rejection::None) return;
    predicted[static_cast<std::size_t>(k)] = predictor.predict(c.T_world_camera);
    c.score = static_cast<double>(predicted[static_cast<std::size_t>(k)].revealed_cells.size());
    c.object_cells = predicted[static_cast<std::size_t>(k)].object_cells;
  });
  // Beyond the paper: of the candidates that keep most of the recognized objects in view, the
  // one that reveals the most.
  int most_object_cells = 0;
  for (const auto& c : plan.candidates)
    if (c.rejection == Rejection::None) most_object_cells = std::max(most_object_cells, c.object_cells);
  const double needed = params_.min_object_share * most_object_cells;
  for (std::size_t k = 0; k < plan.candidates.size(); ++k) {
    const auto& c = plan.candidates[k];
    if (c.rejection != Rejection::None || c.object_cells < needed) continue;
    const auto* best = plan.best >= 0 ? &plan.candidates[static_cast<std::size_t>(plan.best)] : nullptr;
    if (!best || c.score > best->score || (c.score == best->score && c.visible_bottom > best->visible_bottom)) plan.best = static_cast<int>(k);
  }
  // Beyond the paper: the arm leaves the cell's sensor pose only for a clear predicted gain.
  int best_extra = -1;
  for (std::size_t k = 0; k < params_.extra_views.size(); ++k) {
    const auto& c = plan.candidates[k];
    if (c.rejection == Rejection::None && c.object_cells >= needed &&
        (best_extra < 0 || c.score > plan.candidates[static_cast<std::size_t>(best_extra)].score))
      best_extra = static_cast<int>(k);
  }
  if (best_extra >= 0 && plan.candidates[static_cast<std::size_t>(plan.best)].score <=
                             (1 + params_.switch_gain) * plan.candidates[static_cast<std::size_t>(best_extra)].score + params_.switch_cells)
    plan.best = best_extra;
  if (plan.found()) plan.revealed_cells = std::move(predicted[static_cast<std::size_t>(plan.best)].revealed_cells);
  return plan;
}

std::vector<ViewCandidate> ViewPlanner::filtered() const {
  auto candidates = this->candidates();
  const Pose T_base_world = robot_.T_world_base.inverse();
  const Pose T_bin_world = bin_.T_world_bin.inverse();
  // One face per task, its candidates in order: each IK starts from the last solution found on
  // the face (a pose a few centimetres or degrees away), and takes it when that start converges;
  // else it searches from the current configuration and random starts.
  std::vector<std::size_t> face_begin{0};
  for (std::size_t k = 1; k <= candidates.size(); ++k)
    if (k == candidates.size() || candidates[k].face != candidates[k - 1].face) face_begin.push_back(k);
  robot::IkParams warm = params_.ik;
  warm.restarts = 0;
  warm.solutions = 1;
  binpick::detail::parallel_for(static_cast<int>(face_begin.size()) - 1, params_.num_threads, [&](int f) {
    std::optional<Eigen::VectorXd> q_warm;
    for (std::size_t k = face_begin[static_cast<std::size_t>(f)]; k < face_begin[static_cast<std::size_t>(f) + 1]; ++k) {
      ViewCandidate& c = candidates[k];
      if ((T_bin_world * c.T_world_camera.translation()).z() < params_.min_height) {
        c.rejection = Rejection::BelowBottom;
        c.reason = "less than " + std::to_string(params_.min_height) + " m above the bin bottom";
        continue;
      }
      const Pose T_base_camera = T_base_world * c.T_world_camera;
      robot::IkResult ik;
      if (q_warm) ik = robot_.robot.inverse(robot_.sensor_link, T_base_camera, *q_warm, warm);
      if (!ik.found) ik = robot_.robot.inverse(robot_.sensor_link, T_base_camera, robot_.q_current, params_.ik);
      if (!ik.found) {
        c.rejection = Rejection::Unreachable;
        c.reason = "no IK solution within the joint limits (closest: " + std::to_string(ik.position_error * 1000) + " mm off)";
        continue;
      }
      c.q = ik.q;
      q_warm = ik.q;
      const auto collision = robot_.robot.check_collision(ik.q, obstacles_, moving_joints_);
      if (collision.colliding) {
        c.rejection = Rejection::Collision;
        for (const auto& [a, b] : collision.pairs) c.reason += (c.reason.empty() ? "" : ", ") + a + " / " + b;
        continue;
      }
      c.visible_bottom = visible_bottom_area(c.T_world_camera);
    }
  });
  return candidates;
}

ViewPlan ViewPlanner::filter_and_score(const std::function<double(const ViewCandidate&)>& score) const {
  ViewPlan plan;
  plan.candidates = filtered_;
  plan.bottom_area = bin_.inner_size.x() * bin_.inner_size.y();
  binpick::detail::parallel_for(static_cast<int>(plan.candidates.size()), params_.num_threads, [&](int k) {
    ViewCandidate& c = plan.candidates[static_cast<std::size_t>(k)];
    if (c.rejection == Rejection::None) c.score = score(c);
  });
  const auto better = [](const ViewCandidate& a, const ViewCandidate& b) {
    return a.score > b.score || (a.score == b.score && a.visible_bottom > b.visible_bottom);
  };
  for (std::size_t k = 0; k < plan.candidates.size(); ++k)
    if (plan.candidates[k].rejection == Rejection::None &&
        (plan.best < 0 || better(plan.candidates[k], plan.candidates[static_cast<std::size_t>(plan.best)])))
      plan.best = static_cast<int>(k);
  return plan;
}

const ParamSchema<ViewPlannerParams>& ViewPlannerParams::schema() {
  static const auto schema = [] {
    using P = ViewPlannerParams;
    ParamSchema<P> s;
    s.add("faces", &P::faces, "the regular polyhedron whose face normals are the view directions").one_of({4, 6, 8, 12, 20});
    s.add("distances", &P::distances, "[m] the sensor's distances from the bin bottom's centre").above(0).at_most(10).non_empty();
    s.add("rolls_deg", &P::rolls_deg, "[deg] rotations about the optical axis tried at each pose").non_empty();
    s.add("neighbours", &P::neighbours, "extra directions per face, tilted neighbour_deg from its normal").within(0, 12);
    s.add("neighbour_deg", &P::neighbour_deg, "[deg] their tilt").within(0, 45);
    s.add("min_object_share", &P::min_object_share,
          "later views see at least this share of the recognized objects the best candidate for them sees")
        .within(0, 1);
    s.add("switch_gain", &P::switch_gain,
          "later views leave the cell's sensor pose only to reveal more than (1 + this) x its occluded cells ...")
        .at_least(0);
    s.add("switch_cells", &P::switch_cells, "... plus this many").at_least(0);
    s.add("min_height", &P::min_height, "[m] candidates below this height over the bin bottom are dropped").at_least(0);
    return s;
  }();
  return schema;
}

}  // namespace binpick::planning
