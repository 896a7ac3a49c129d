#include "binpick/sim/bin_physics.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <numeric>
#include <optional>
#include <sstream>
#include <string>

#include <Eigen/Eigenvalues>
#include <mujoco/mujoco.h>

#include "binpick/error.hpp"
#include "internal/random.hpp"

namespace binpick::sim {
namespace {

constexpr char kModelFile[] = "bincell.xml";

// MuJoCo's default warning handler appends to MUJOCO_LOG.TXT in the working directory;
// binpick reports on stderr instead, and checks mjData's warning counters itself.
void install_mujoco_warning_handler() {
  static const bool installed = [] {
    mju_user_warning = [](const char* message) { std::fprintf(stderr, "binpick: MuJoCo warning: %s\n", message); };
    return true;
  }();
  (void)installed;
}

const Vec3 kParking(0.0, 0.0, 5.0);  // where the gripper waits, far above the cell
// Where objects taken out of the cell are kept (without collisions) until the next rebuild.
const mjtNum kObjectParking[7] = {0.0, 0.0, -5.0, 1.0, 0.0, 0.0, 0.0};

std::string vec(const Vec3& v) {
  std::ostringstream s;
  s.precision(17);
  s << v.x() << ' ' << v.y() << ' ' << v.z();
  return s.str();
}

std::string quat(const Mat3& R) {
  const Eigen::Quaterniond q(R);
  std::ostringstream s;
  s.precision(17);
  s << q.w() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z();
  return s.str();
}

std::string pose_attributes(const Pose& T) {
  return "pos=\"" + vec(T.translation()) + "\" quat=\"" + quat(T.linear()) + "\"";
}

// A <geom> for a primitive; hull primitives refer to the mesh asset `mesh_name`.
std::string geom_xml(const geometry::Primitive& p, const std::string& mesh_name, const std::string& extra) {
  using Shape = geometry::Primitive::Shape;
  std::ostringstream g;
  g.precision(17);
  g << "<geom " << pose_attributes(p.T_parent_primitive) << ' ' << extra << ' ';
  switch (p.shape) {
    case Shape::Box: g << "type=\"box\" size=\"" << vec(p.size) << '"'; break;
    case Shape::Cylinder: g << "type=\"cylinder\" size=\"" << p.size.x() << ' ' << p.size.y() << '"'; break;
    case Shape::Capsule: g << "type=\"capsule\" size=\"" << p.size.x() << ' ' << p.size.y() << '"'; break;
    case Shape::Sphere: g << "type=\"sphere\" size=\"" << p.size.x() << '"'; break;
    case Shape::ConvexHull: g << "type=\"mesh\" mesh=\"" << mesh_name << '"'; break;
  }
  g << "/>\n";
  return g.str();
}

Pose free_joint_pose(const mjtNum* qpos) {
  Pose T = Pose::Identity();
  T.translation() = Vec3(qpos[0], qpos[1], qpos[2]);
  T.linear() = Eigen::Quaterniond(qpos[3], qpos[4], qpos[5], qpos[6]).normalized().toRotationMatrix();
  return T;
}

// Points on a primitive's surface (in its parent frame), enough for its extents.
std::vector<Vec3> primitive_points(const geometry::Primitive& p) {
  using Shape = geometry::Primitive::Shape;
  std::vector<Vec3> local;
  switch (p.shape) {
    case Shape::Box:
      for (int i = 0; i < 8; ++i)
        local.emplace_back((i & 1 ? 1 : -1) * p.size.x(), (i & 2 ? 1 : -1) * p.size.y(), (i & 4 ? 1 : -1) * p.size.z());
      break;
    case Shape::Cylinder:
    case Shape::Capsule: {
      const double half = p.size.y() + (p.shape == Shape::Capsule ? p.size.x() : 0.0);
      for (int k = 0; k < 16; ++k)
        for (double z : {-half, half})
          local.emplace_back(p.size.x() * std::cos(k * M_PI / 8), p.size.x() * std::sin(k * M_PI / 8), z);
      break;
    }
    case Shape::Sphere:
      for (int k = 0; k < 3; ++k)
        for (double s : {-1.0, 1.0}) local.push_back(s * p.size.x() * Vec3::Unit(k));
      break;
    case Shape::ConvexHull: local = p.hull_vertices; break;
  }
  for (auto& v : local) v = p.T_parent_primitive * v;
  return local;
}

// A top-down grasp of one convex part: centre of its footprint's principal rectangle,
// closing across the rectangle's narrow side.
struct TopGrasp {
  Vec3 centre;                // footprint centre, at the fingertip height
  Eigen::Vector2d closing;    // horizontal unit closing direction
  double width = 0.0;         // [m] extent along `closing`
  double top = 0.0;           // [m] highest point of the part
};

TopGrasp footprint_grasp(const std::vector<Vec3>& points) {
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& p : points) mean += p.head<2>();
  mean /= static_cast<double>(points.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : points) cov += (p.head<2>() - mean) * (p.head<2>() - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Matrix2d axes = eig.eigenvectors();  // column 0: narrowest direction
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e18), hi = -lo;
  double zlo = 1e18, zhi = -1e18;
  for (const auto& p : points) {
    const Eigen::Vector2d q = axes.transpose() * (p.head<2>() - mean);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
    zlo = std::min(zlo, p.z());
    zhi = std::max(zhi, p.z());
  }
  TopGrasp g;
  const Eigen::Vector2d c = mean + axes * ((lo + hi) / 2);
  // Fingertips a quarter of the way up the part: below the equator of a lying cylinder.
  g.centre = Vec3(c.x(), c.y(), zlo + 0.25 * (zhi - zlo));
  g.closing = axes.col(0);
  g.width = hi.x() - lo.x();
  g.top = zhi;
  return g;
}

// Tool frame of a top-down grasp: z down, x the closing direction.
Pose top_down_tool(const TopGrasp& g) {
  Pose T = Pose::Identity();
  const Vec3 x(g.closing.x(), g.closing.y(), 0.0), z(0, 0, -1);
  T.linear().col(0) = x;
  T.linear().col(1) = z.cross(x);
  T.linear().col(2) = z;
  T.translation() = g.centre;
  return T;
}

// Surface samples of a mesh: vertices, edge midpoints and triangle centroids.
std::vector<Vec3> surface_samples(const geometry::TriangleMesh& mesh) {
  std::vector<Vec3> points = mesh.vertices;
  for (const auto& t : mesh.triangles) {
    const Vec3 &a = mesh.vertices[t[0]], &b = mesh.vertices[t[1]], &c = mesh.vertices[t[2]];
    points.push_back((a + b + c) / 3);
    points.push_back((a + b) / 2);
    points.push_back((b + c) / 2);
    points.push_back((c + a) / 2);
  }
  return points;
}

// True when an open finger of the grasp would come down on the object itself.
bool fingers_hit_object(const TopGrasp& g, double opening, const GripperParams& gp,
                        const std::vector<Vec3>& samples_world) {
  const Pose T_tool_world = top_down_tool(g).inverse();
  const double margin = 0.001;
  for (const auto& p_world : samples_world) {
    const Vec3 p = T_tool_world * p_world;
    const bool across = std::abs(p.x()) > opening / 2 - margin && std::abs(p.x()) < opening / 2 + gp.finger_thickness + margin;
    if (across && std::abs(p.y()) < gp.finger_width / 2 + margin && p.z() < margin) return true;
  }
  return false;
}

// The grasp the simulated robot uses: over the highest convex part whose width fits the
// gripper and where the open fingers come down clear of the object itself; over the whole
// object when no part qualifies.
TopGrasp plan_top_grasp(const geometry::ObjectModel& object, const Pose& T_world_object, const GripperParams& gp,
                        double margin) {
  std::vector<Vec3> samples = surface_samples(object.mesh);
  for (auto& p : samples) p = T_world_object * p;
  std::optional<TopGrasp> best;
  for (const auto& part : object.collision) {
    auto points = primitive_points(part);
    for (auto& p : points) p = T_world_object * p;
    const TopGrasp g = footprint_grasp(points);
    const double opening = std::min(gp.max_opening, g.width + margin);
    if (g.width + margin > gp.max_opening || fingers_hit_object(g, opening, gp, samples)) continue;
    if (!best || g.top > best->top) best = g;
  }
  if (best) return *best;
  std::vector<Vec3> points;
  for (const auto& v : object.mesh.vertices) points.push_back(T_world_object * v);
  return footprint_grasp(points);
}

}  // namespace

struct BinPhysics::Impl {
  geometry::Bin bin;
  geometry::Table table;
  geometry::ObjectModel object;
  PhysicsParams params;

  // The model's objects, in id order: body k+1 = states[k]. Objects taken out are parked
  // (no collisions, pinned far below the cell) until the next build(), which drops them:
  // rebuilding the model per pick cost a fifth of a trial.
  std::vector<ObjectState> states;
  std::vector<std::size_t> parked;  // indices into states
  double buffer_scale = 1.0;        // of the contact and constraint buffers (mjcf())
  mjModel* model = nullptr;
  mjData* data = nullptr;

  ~Impl() { release(); }

  void release() {
    if (data) mj_deleteData(data);
    if (model) mj_deleteModel(model);
    data = nullptr;
    model = nullptr;
  }

  std::string mjcf() const {
    const auto& gp = params.gripper;
    std::ostringstream x;
    x.precision(17);
    const int n = static_cast<int>(states.size());
    // MuJoCo 2.2's data holds njmax x njmax matrices, and it sizes the solver's stack from
    // njmax squared by default (6.8 GB for 100 objects, zeroed by every mj_makeData: 12 s per
    // rebuild). Measured here: at most 37 constraint rows per object (a 20-object pile, the
    // gripper in it; 15 in a 100-object pile), the stack 4.05 mjNums per row and degree of
    // freedom. check_stable() refuses a run that filled either buffer. Contacts grow with the
    // primitives per object (measured with three); a plate with many holes has a dozen, and
    // flat ones stacked touch with many at once: settle() doubles buffer_scale when full.
    const double per_object = buffer_scale * std::max(1.0, static_cast<double>(object.collision.size()) / 3.0);
    const long njmax = 1000 + std::lround(40 * per_object * n), nv = 6 * n + 8;  // free objects, the free gripper and two fingers
    const long nstack = std::min(5 * njmax * nv + 100000, long{std::numeric_limits<int>::max()});
    x << "<mujoco model=\"binpick_cell\">\n<compiler angle=\"radian\" autolimits=\"true\"/>\n"
      << "<option timestep=\"" << params.timestep << "\" cone=\"elliptic\" jacobian=\"sparse\" noslip_iterations=\"3\"/>\n"
      << "<size nconmax=\"" << 100 + std::lround(30 * per_object * n) << "\" njmax=\"" << njmax << "\" nstack=\"" << nstack << "\"/>\n"
      << "<default><geom condim=\"6\" friction=\"" << params.friction << " 0.005 " << params.rolling_friction << "\" solref=\"0.004 1\"/></default>\n<asset>\n";
    for (std::size_t p = 0; p < object.collision.size(); ++p) {
      if (object.collision[p].shape != geometry::Primitive::Shape::ConvexHull) continue;
      x << "<mesh name=\"part" << p << "\" vertex=\"";
      for (const auto& v : object.collision[p].hull_vertices) x << vec(v) << ' ';
      x << "\"/>\n";
    }
    x << "</asset>\n<worldbody>\n";
    x << geom_xml(table.box(), "", "name=\"table\"");
    // The bin bottom is a plane: MuJoCo gives plane contacts several points (boxes and meshes
    // against boxes get one in 2.2), so objects lying on the bottom rest instead of rocking.
    const auto boxes = bin.boxes();
    x << "<geom type=\"plane\" size=\"" << vec(Vec3(bin.inner_size.x() / 2, bin.inner_size.y() / 2, 0.01)) << "\" "
      << pose_attributes(bin.T_world_bin) << "/>\n";
    for (std::size_t b = 1; b < boxes.size(); ++b) x << geom_xml(boxes[b], "", "");  // boxes[0]: the bottom
    for (const auto& s : states) {
      x << "<body name=\"object" << s.id << "\" " << pose_attributes(s.T_world_object) << ">\n<freejoint/>\n";
      for (std::size_t p = 0; p < object.collision.size(); ++p)
        x << geom_xml(object.collision[p], "part" + std::to_string(p), "density=\"" + std::to_string(object.density) + "\"");
      x << "</body>\n";
    }
    // The gripper: a free body welded to a kinematic (mocap) target, so that it moves with
    // real velocities (friction can carry a grasped object), with two sliding,
    // force-limited fingers. Its frame is the tool centre point between the fingertips.
    const double half_gap = gp.max_opening / 2, travel = (gp.max_opening - gp.min_opening) / 2, t = gp.finger_thickness;
    const Vec3 finger_half(t / 2, gp.finger_width / 2, gp.finger_length / 2);
    x << "<body name=\"gripper_target\" mocap=\"true\" pos=\"" << vec(kParking) << "\"/>\n"
      << "<body name=\"gripper\" pos=\"" << vec(kParking) << "\">\n<freejoint name=\"gripper\"/>\n"
      << "<geom type=\"box\" size=\"" << vec(Vec3(half_gap + t, gp.finger_width / 2, 0.01)) << "\" pos=\"0 0 "
      << -gp.finger_length - 0.01 << "\" contype=\"2\" conaffinity=\"2\" density=\"2000\"/>\n";
    // Each finger collides as a stack of boxes, short at the tip and doubling towards the palm:
    // MuJoCo 2.2 finds box-mesh contacts along the line between the two centres (MPR), and from
    // the centre of one long finger box that line runs steeply down into a small part lying
    // under it, so that the finger slid through the part sideways.
    std::vector<double> segments;  // lengths from the tip
    for (double length = t / 2, left = gp.finger_length; left > 0; length *= 2) {
      segments.push_back(left > 2 * length ? length : left);
      left -= segments.back();
    }
    for (int side : {-1, 1}) {
      const char* name = side < 0 ? "finger_l" : "finger_r";
      x << "<body name=\"" << name << "\" pos=\"" << side * (half_gap + t / 2) << " 0 " << -gp.finger_length / 2
        << "\">\n<joint name=\"" << name << "\" type=\"slide\" axis=\"" << -side << " 0 0\" range=\"0 " << travel
        << "\" damping=\"20\"/>\n";
      double from_tip = 0;  // the finger body's frame is at the finger's middle, z towards the tip
      for (double length : segments) {
        // The tip segment carries the rubber pad (MuJoCo takes the larger friction of a pair).
        const std::string pad = from_tip == 0 ? " friction=\"" + std::to_string(gp.pad_friction) + " 0.005 " +
                                                    std::to_string(params.rolling_friction) + "\"" : "";
        x << "<geom type=\"box\" size=\"" << vec(Vec3(finger_half.x(), finger_half.y(), length / 2)) << "\" pos=\"0 0 "
          << gp.finger_length / 2 - from_tip - length / 2 << "\" density=\"2000\"" << pad << "/>\n";
        from_tip += length;
      }
      x << "</body>\n";
    }
    x << "</body>\n</worldbody>\n"
      << "<equality><weld body1=\"gripper_target\" body2=\"gripper\" solref=\"0.01 1\"/></equality>\n<actuator>\n";
    for (const char* name : {"finger_l", "finger_r"})
      x << "<position joint=\"" << name << "\" kp=\"3000\" ctrllimited=\"true\" ctrlrange=\"0 " << travel
        << "\" forcelimited=\"true\" forcerange=\"" << -gp.grip_force << ' ' << gp.grip_force << "\"/>\n";
    x << "</actuator>\n</mujoco>\n";
    return x.str();
  }

  bool is_parked(std::size_t k) const { return std::find(parked.begin(), parked.end(), k) != parked.end(); }

  // The model of the objects in the cell (the parked ones dropped), from their states.
  void build() {
    release();
    std::vector<ObjectState> present;
    for (std::size_t k = 0; k < states.size(); ++k)
      if (!is_parked(k)) present.push_back(states[k]);
    states = std::move(present);
    parked.clear();
    const std::string xml = mjcf();
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    if (mj_makeEmptyFileVFS(vfs.get(), kModelFile, static_cast<int>(xml.size())) != 0)
      throw Error("MuJoCo: cannot create the in-memory model file");
    std::memcpy(vfs->filedata[vfs->nfile - 1], xml.data(), xml.size());
    char error[1000] = "";
    {
      // MuJoCo 2.2's XML loader keeps the last parsed model in a global.
      static std::mutex loader;
      const std::lock_guard<std::mutex> lock(loader);
      model = mj_loadXML(kModelFile, vfs.get(), error, sizeof(error));
    }
    mj_deleteVFS(vfs.get());
    if (model == nullptr) throw Error(std::string("MuJoCo: cannot compile the cell model: ") + error);
    if (model->nv != 6 * static_cast<int>(states.size()) + 8) throw Error("MuJoCo: the cell model's degrees of freedom differ from mjcf()'s count");
    data = mj_makeData(model);
    mj_forward(model, data);
  }

  // MuJoCo resets the state when the accelerations blow up, and drops the contacts and
  // constraints its buffers cannot hold; never let either pass silently.
  bool buffers_full() const {
    return data->warning[mjWARN_CONTACTFULL].number > 0 || data->warning[mjWARN_CNSTRFULL].number > 0;
  }

  void check_stable() const {
    if (data->warning[mjWARN_BADQACC].number > 0)
      throw Error("MuJoCo: the simulation became unstable (bad accelerations) at t = " + std::to_string(data->time) +
                  " s; try a smaller physics timestep");
    if (buffers_full())
      throw Error("MuJoCo: more contacts or constraints than the cell model holds (nconmax " + std::to_string(model->nconmax) +
                  ", njmax " + std::to_string(model->njmax) + ")");
  }

  int body_of(int id) const {
    for (std::size_t k = 0; k < states.size(); ++k)
      if (states[k].id == id && !is_parked(k)) return static_cast<int>(k) + 1;  // body 0 is the world
    throw InputError("parameter", "id", "object " + std::to_string(id) + " is not in the cell");
  }

  std::vector<Pose> current_poses() const {
    std::vector<Pose> poses;
    for (std::size_t k = 0; k < states.size(); ++k)
      poses.push_back(free_joint_pose(data->qpos + model->jnt_qposadr[model->body_jntadr[k + 1]]));
    return poses;
  }

  void read_states() {
    const auto poses = current_poses();
    for (std::size_t k = 0; k < states.size(); ++k) states[k].T_world_object = poses[k];
  }

  // Rest is judged by displacement over windows of rest_hold_time, not by instantaneous
  // velocities: contact chatter makes single-step velocities spike while nothing moves.
  bool moved_less_than(const std::vector<Pose>& a, const std::vector<Pose>& b, double seconds) const {
    for (std::size_t k = 0; k < a.size(); ++k) {
      const double d = (a[k].translation() - b[k].translation()).norm();
      const double angle = Eigen::AngleAxisd(a[k].linear().transpose() * b[k].linear()).angle();
      if (d > params.rest_linear_speed * seconds || angle > params.rest_angular_speed * seconds) return false;
    }
    return true;
  }

  // Runs the cell from the state build() made (and the velocities given it) until at rest; a
  // run that filled MuJoCo's buffers is run again from there with twice the buffers (up to 8x).
  SettleResult settle() {
    const std::vector<ObjectState> initial = states;
    const std::vector<std::size_t> initial_parked = parked;
    const std::vector<mjtNum> velocities(data->qvel, data->qvel + model->nv);
    for (;;) {
      const SettleResult r = run_to_rest();
      if (!buffers_full() || buffer_scale >= 8) {
        check_stable();
        read_states();
        return r;
      }
      buffer_scale *= 2;
      states = initial;
      parked = initial_parked;
      build();  // without the parked objects: their velocities are left out, the gripper's kept
      int to = 0;
      for (std::size_t k = 0; k < initial.size(); ++k)
        if (std::find(initial_parked.begin(), initial_parked.end(), k) == initial_parked.end())
          std::copy_n(velocities.begin() + static_cast<long>(6 * k), 6, data->qvel + 6 * to++);
      std::copy(velocities.end() - 8, velocities.end(), data->qvel + model->nv - 8);
    }
  }

  // Takes object k out of the cell: no more collisions, pinned at kObjectParking.
  void park(std::size_t k) {
    parked.push_back(k);
    const int body = static_cast<int>(k) + 1;
    for (int g = model->body_geomadr[body]; g < model->body_geomadr[body] + model->body_geomnum[body]; ++g)
      model->geom_contype[g] = model->geom_conaffinity[g] = 0;
    pin_parked();
    mj_forward(model, data);
  }

  void pin_parked() {
    for (std::size_t k : parked) {
      const int joint = model->body_jntadr[k + 1];
      std::copy_n(kObjectParking, 7, data->qpos + model->jnt_qposadr[joint]);
      std::fill_n(data->qvel + model->jnt_dofadr[joint], 6, 0.0);
    }
  }

  void step() {
    mj_step(model, data);
    pin_parked();
  }

  SettleResult run_to_rest() {
    SettleResult r;
    const int window = std::max(1, static_cast<int>(std::lround(params.rest_hold_time / params.timestep)));
    auto start = current_poses();
    for (int n = 1; r.sim_time < params.max_settle_time; ++n) {
      step();
      r.sim_time += params.timestep;
      if (n % window != 0) continue;
      auto now = current_poses();
      if (moved_less_than(start, now, params.rest_hold_time)) {
        r.at_rest = true;
        break;
      }
      start = std::move(now);
    }
    return r;
  }

  // Where the gripper should be: the weld pulls it there.
  void set_gripper(const Pose& T_world_tool) {
    const Eigen::Quaterniond q(T_world_tool.linear());
    const mjtNum pose[7] = {T_world_tool.translation().x(), T_world_tool.translation().y(),
                            T_world_tool.translation().z(), q.w(), q.x(), q.y(), q.z()};
    std::copy_n(pose, 3, data->mocap_pos);
    std::copy_n(pose + 3, 4, data->mocap_quat);
  }

  // Puts the gripper there at once, at rest (for moves through free space).
  void teleport_gripper(const Pose& T_world_tool) {
    set_gripper(T_world_tool);
    const int joint = mj_name2id(model, mjOBJ_JOINT, "gripper");
    std::copy_n(data->mocap_pos, 3, data->qpos + model->jnt_qposadr[joint]);
    std::copy_n(data->mocap_quat, 4, data->qpos + model->jnt_qposadr[joint] + 3);
    std::fill_n(data->qvel + model->jnt_dofadr[joint], 6, 0.0);
    mj_forward(model, data);
  }

  // Whether a finger touches anything (after mj_forward).
  bool fingers_touch() const {
    const int finger_l = mj_name2id(model, mjOBJ_BODY, "finger_l"), finger_r = mj_name2id(model, mjOBJ_BODY, "finger_r");
    for (int c = 0; c < data->ncon; ++c)
      for (int geom : {data->contact[c].geom1, data->contact[c].geom2})
        if (model->geom_bodyid[geom] == finger_l || model->geom_bodyid[geom] == finger_r) return true;
    return false;
  }

  // Where along the straight move from -> to the physics must start: 2 cm before the first
  // point (in 5 mm steps) where a finger would touch something. Before it the gripper moves
  // through free space, which needs no simulation (it was most of a trial's steps).
  Pose free_space_end(const Pose& from, const Pose& to) {
    constexpr double kStep = 0.005, kBackOff = 0.02;
    const Vec3 line = to.translation() - from.translation();
    const double length = line.norm();
    const auto at = [&](double s) {
      Pose T = to;
      T.translation() = from.translation() + (length > 0 ? s / length : 0.0) * line;
      return T;
    };
    double touch = length;
    for (double s = 0; s < length; s += kStep) {
      teleport_gripper(at(s));
      if (fingers_touch()) {
        touch = s;
        break;
      }
    }
    return at(std::max(0.0, touch - kBackOff));
  }

  // The fingers at once at `gap` and at rest, held there (in free space).
  void open_fingers(double gap) {
    set_fingers(gap);
    for (const char* name : {"finger_l", "finger_r"}) {
      const int joint = mj_name2id(model, mjOBJ_JOINT, name);
      data->qpos[model->jnt_qposadr[joint]] = data->ctrl[0];
      data->qvel[model->jnt_dofadr[joint]] = 0.0;
    }
  }

  // Fingers open and at rest, the gripper at kParking.
  void park_gripper() {
    open_fingers(params.gripper.max_opening);
    Pose T = Pose::Identity();
    T.translation() = kParking;
    teleport_gripper(T);
  }

  // Moves the gripper in a straight line at the gripper speed, stepping the physics, and
  // records the objects its fingers touch. Returns false when a finger is blocked. A `press`
  // makes the move force-controlled along the vertical, as a robot pressing a part down does:
  // the target rises while the fingers press harder than press->force and sinks back towards
  // the line while they press less; press->lift carries the rise from one move to the next.
  struct Press {
    double force;     // [N]
    double lift = 0;  // [m] above the commanded line
  };
  bool move_gripper(const Pose& from, const Pose& to, std::vector<int>& touched, double block_force, Press* press = nullptr) {
    const double length = (to.translation() - from.translation()).norm();
    const double step_length = params.gripper.speed * params.timestep;
    const int steps = std::max(1, static_cast<int>(length / step_length));
    for (int s = 1; s <= steps; ++s) {
      Pose T = to;
      T.translation() = from.translation() + (to.translation() - from.translation()) * (double(s) / steps);
      if (press) T.translation().z() += press->lift;
      set_gripper(T);
      step();
      const double force = finger_contacts(touched);
      if (force > block_force) return false;
      if (press) press->lift = std::max(0.0, press->lift + std::clamp(force / press->force - 1, -1.0, 1.0) * step_length);
    }
    return true;
  }

  // Records touched object ids; returns the largest normal force on a finger [N].
  double finger_contacts(std::vector<int>& touched) const {
    const int finger_l = mj_name2id(model, mjOBJ_BODY, "finger_l"), finger_r = mj_name2id(model, mjOBJ_BODY, "finger_r");
    double max_force = 0.0;
    for (int c = 0; c < data->ncon; ++c) {
      const mjContact& con = data->contact[c];
      const int b1 = model->geom_bodyid[con.geom1], b2 = model->geom_bodyid[con.geom2];
      const bool f1 = b1 == finger_l || b1 == finger_r, f2 = b2 == finger_l || b2 == finger_r;
      if (f1 == f2) continue;
      const int other = f1 ? b2 : b1;
      mjtNum force[6];
      mj_contactForce(model, data, c, force);
      max_force = std::max(max_force, std::abs(force[0]));
      if (other >= 1 && other <= static_cast<int>(states.size())) {
        const int id = states[other - 1].id;
        if (std::find(touched.begin(), touched.end(), id) == touched.end()) touched.push_back(id);
      }
    }
    return max_force;
  }

  void set_fingers(double gap) {
    const auto& g = params.gripper;
    const double q = std::clamp((g.max_opening - gap) / 2, 0.0, (g.max_opening - g.min_opening) / 2);
    data->ctrl[0] = data->ctrl[1] = q;
  }

  // Closes the fingers from `opening` as a gripper's speed control does: the position targets
  // move at closing_speed (each finger's force limited by the actuators), then squeeze 0.2 s.
  void close_fingers(double opening, std::vector<int>& touched) {
    const double travel = 0.5 * opening, from = data->ctrl[0], speed = params.gripper.closing_speed;
    for (double t = 0; t < travel / speed + 0.2; t += params.timestep) {
      data->ctrl[0] = data->ctrl[1] = std::min(from + speed * t, from + travel);
      step();
      finger_contacts(touched);
    }
  }

  void run(double seconds, std::vector<int>* touched = nullptr) {
    for (double t = 0; t < seconds; t += params.timestep) {
      step();
      if (touched) finger_contacts(*touched);
    }
  }

  // How many fingers (0, 1, 2) touch the body now.
  int fingers_on(int body) const {
    const int finger_l = mj_name2id(model, mjOBJ_BODY, "finger_l"), finger_r = mj_name2id(model, mjOBJ_BODY, "finger_r");
    bool left = false, right = false;
    for (int c = 0; c < data->ncon; ++c) {
      const int b1 = model->geom_bodyid[data->contact[c].geom1], b2 = model->geom_bodyid[data->contact[c].geom2];
      left |= (b1 == finger_l && b2 == body) || (b2 == finger_l && b1 == body);
      right |= (b1 == finger_r && b2 == body) || (b2 == finger_r && b1 == body);
    }
    return left + right;
  }

  // Runs `phase` (a grasp or a drag: it steps from the state as it is and returns its
  // result) and, when MuJoCo's accelerations blew up in it (a gear's teeth squeezed between
  // the pads while it is held), runs it again from its start with half the step, up to twice,
  // as MuJoCo advises. The step is restored after, also when the phase throws.
  template <class Phase>
  auto with_smaller_steps_if_unstable(Phase phase) {
    const double timestep = params.timestep;
    const std::unique_ptr<mjData, void (*)(mjData*)> before(mj_copyData(nullptr, model, data), mj_deleteData);
    const auto restore_step = [&] { params.timestep = model->opt.timestep = timestep; };
    try {
      for (int attempt = 0;; ++attempt) {
        auto result = phase();
        if (data->warning[mjWARN_BADQACC].number == 0 || attempt == 2) {
          restore_step();
          return result;
        }
        mj_copyData(data, model, before.get());
        data->warning[mjWARN_BADQACC].number = 0;
        params.timestep /= 2;
        model->opt.timestep = params.timestep;
      }
    } catch (...) {
      restore_step();
      throw;
    }
  }

  // One grasp trial (grasp_and_lift(), with smaller steps if unstable); a held target (or any,
  // with take_out_anyway) leaves the cell, the rest settles.
  PickResult trial(int id, const Pose& start, const Pose& T_world_tool, double opening, bool take_out_anyway) {
    PickResult result = with_smaller_steps_if_unstable([&] { return grasp_and_lift(id, start, T_world_tool, opening); });
    check_stable();

    // Take the target out (when held, or anyway), keep everything else where the trial left
    // it, park the gripper, and let the rest settle.
    if (result.held || take_out_anyway) park(static_cast<std::size_t>(body_of(id) - 1));
    park_gripper();
    result.settle = settle();
    return result;
  }

  // The open gripper from `start` straight to T_world_tool, close with the force limit, lift
  // straight up, hold. Held: the target rose by more than half the lift and both fingers
  // still touch it.
  PickResult grasp_and_lift(int id, const Pose& start, const Pose& T_world_tool, double opening) {
    const auto& gp = params.gripper;
    const int body = body_of(id);
    PickResult result;
    result.target_id = id;
    result.opening = opening;
    open_fingers(opening);
    teleport_gripper(start);
    const Pose approach = free_space_end(start, T_world_tool);
    teleport_gripper(approach);
    move_gripper(approach, T_world_tool, result.touched, 200.0);
    result.T_world_tool = T_world_tool;
    result.T_world_tool.translation() = Vec3(data->mocap_pos[0], data->mocap_pos[1], data->mocap_pos[2]);
    close_fingers(opening, result.touched);
    const double z_before = data->xpos[3 * body + 2];
    Pose lifted = result.T_world_tool;
    lifted.translation().z() += gp.lift_height;
    move_gripper(result.T_world_tool, lifted, result.touched, 1e9);
    run(0.3, &result.touched);  // hold
    result.held = data->xpos[3 * body + 2] - z_before > 0.5 * gp.lift_height && fingers_on(body) == 2;
    result.touched.erase(std::remove(result.touched.begin(), result.touched.end(), id), result.touched.end());
    std::sort(result.touched.begin(), result.touched.end());
    return result;
  }
};

PushResult BinPhysics::push(int id, const std::vector<Pose>& T_world_tool_path) {
  auto& im = *impl_;
  const int body = im.body_of(id);  // throws for an unknown id
  if (T_world_tool_path.size() < 2) throw InputError("parameter", "path", "a push needs at least two poses");
  for (std::size_t i = 0; i < T_world_tool_path.size(); ++i)
    if (!T_world_tool_path[i].matrix().allFinite()) throw InputError("parameter", "path[" + std::to_string(i) + "]", "must be finite");
  constexpr double kBlockForce = 100.0;  // [N]
  // [N] the pads' downward force (a force-controlled drag): through pads of friction 1.2 on a
  // part lying on friction 0.7, it pulls a part of up to about 1 kg
  constexpr double kPressForce = 15.0;
  PushResult result;
  result.target_id = id;
  const Vec3 before = im.states[static_cast<std::size_t>(body - 1)].T_world_object.translation();
  const double rim = (im.bin.T_world_bin * Vec3(0, 0, im.bin.inner_size.z())).z() + 0.03;
  const auto above = [&](const Pose& T) {
    Pose up = T;
    up.translation().z() = std::max(T.translation().z(), rim);
    return up;
  };
  result = im.with_smaller_steps_if_unstable([&] {
    PushResult r = result;
    im.open_fingers(0.0);
    // A robot dragging under force control is stiff but along the pressing direction: the
    // weld that stands for the arm's compliance in grasps is made stiff (its time constant two
    // steps, MuJoCo's least) so that the fingers do not swing back and ride over the part.
    const double weld_time = im.model->eq_solref[0];
    im.model->eq_solref[0] = 2 * im.params.timestep;
    const Pose& first = T_world_tool_path.front();
    const Pose start = above(first);
    im.teleport_gripper(start);
    const Pose approach = im.free_space_end(start, first);
    im.teleport_gripper(approach);
    Impl::Press press{kPressForce};
    bool clear = im.move_gripper(approach, first, r.touched, kBlockForce, &press);
    for (std::size_t i = 1; clear && i < T_world_tool_path.size(); ++i)
      clear = im.move_gripper(T_world_tool_path[i - 1], T_world_tool_path[i], r.touched, kBlockForce, &press);
    r.blocked = !clear;
    im.model->eq_solref[0] = weld_time;
    Pose here = T_world_tool_path.back();
    here.translation() = Vec3(im.data->mocap_pos[0], im.data->mocap_pos[1], im.data->mocap_pos[2]);
    im.move_gripper(here, above(here), r.touched, 1e9);
    return r;
  });
  im.check_stable();
  im.park_gripper();
  result.settle = im.settle();
  std::sort(result.touched.begin(), result.touched.end());
  for (std::size_t k = 0; k < im.states.size(); ++k)
    if (im.states[k].id == id && !im.is_parked(k)) result.moved = (im.states[k].T_world_object.translation() - before).norm();
  return result;
}

BinPhysics::BinPhysics(geometry::Bin bin, geometry::Table table, geometry::ObjectModel object, PhysicsParams params)
    : impl_(std::make_unique<Impl>()) {
  install_mujoco_warning_handler();
  auto require_positive = [](double value, const char* field) {
    if (!(value > 0.0) || !std::isfinite(value))
      throw InputError("parameter", field, "must be a positive finite number, got " + std::to_string(value));
  };
  require_positive(params.timestep, "physics.timestep");
  require_positive(params.max_settle_time, "physics.max_settle_time");
  require_positive(params.rest_hold_time, "physics.rest_hold_time");
  require_positive(params.gripper.max_opening, "gripper.max_opening");
  require_positive(params.gripper.finger_length, "gripper.finger_length");
  require_positive(params.gripper.finger_width, "gripper.finger_width");
  require_positive(params.gripper.finger_thickness, "gripper.finger_thickness");
  require_positive(params.gripper.grip_force, "gripper.grip_force");
  require_positive(params.gripper.speed, "gripper.speed");
  require_positive(params.gripper.closing_speed, "gripper.closing_speed");
  if (!(params.friction >= 0.0) || !(params.rolling_friction >= 0.0))
    throw InputError("parameter", "physics.friction", "friction coefficients must be >= 0");
  if (object.collision.empty()) throw InputError("parameter", "object.collision", "the object has no collision geometry");
  if (object.mesh.empty()) throw InputError("parameter", "object.mesh", "the object mesh is empty");
  impl_->bin = std::move(bin);
  impl_->table = std::move(table);
  impl_->object = std::move(object);
  impl_->params = params;
}

BinPhysics::~BinPhysics() = default;

const geometry::ObjectModel& BinPhysics::object_model() const { return impl_->object; }

int BinPhysics::capacity() const {
  const double object_volume = impl_->object.mesh.bounds().volume();
  const double bin_volume = impl_->bin.inner_size.prod();
  return std::max(0, static_cast<int>(0.35 * bin_volume / object_volume));
}

DropResult BinPhysics::drop(int count, std::uint64_t seed) {
  if (count < 1 || count > capacity())
    throw InputError("parameter", "count",
                     std::to_string(count) + " objects do not fit the bin (capacity " + std::to_string(capacity()) + ")");
  auto& im = *impl_;
  // Release poses: a grid of non-overlapping bounding spheres above the rim, layer by layer,
  // in a seeded order with seeded jitter and uniformly random orientations.
  double radius = 0.0;
  for (const auto& v : im.object.mesh.vertices) radius = std::max(radius, v.norm());
  const double spacing = 2.0 * radius + 0.004;
  const Vec3 inner = im.bin.inner_size;
  const int nx = std::max(1, static_cast<int>(inner.x() / spacing)), ny = std::max(1, static_cast<int>(inner.y() / spacing));
  const int layers = (count + nx * ny - 1) / (nx * ny);
  std::vector<int> slots(static_cast<std::size_t>(nx * ny * layers));
  std::iota(slots.begin(), slots.end(), 0);
  internal::Rng rng(seed);
  for (std::size_t i = slots.size(); i > 1; --i) std::swap(slots[i - 1], slots[rng.next() % i]);
  const double slack_x = std::max(0.0, inner.x() / nx - spacing) / 2, slack_y = std::max(0.0, inner.y() / ny - spacing) / 2;
  im.states.clear();
  im.parked.clear();
  for (int id = 0; id < count; ++id) {
    const int slot = slots[static_cast<std::size_t>(id)];
    const int layer = slot / (nx * ny), ix = slot % nx, iy = (slot / nx) % ny;
    const Vec3 p_bin((ix + 0.5) * inner.x() / nx - inner.x() / 2 + rng.uniform(-slack_x, slack_x),
                     (iy + 0.5) * inner.y() / ny - inner.y() / 2 + rng.uniform(-slack_y, slack_y),
                     inner.z() + radius + 0.01 + layer * spacing);
    Eigen::Quaterniond q(rng.gaussian(), rng.gaussian(), rng.gaussian(), rng.gaussian());
    q.normalize();
    Pose T = im.bin.T_world_bin * Pose(Eigen::Translation3d(p_bin));
    T.rotate(q);
    im.states.push_back({id, T});
  }
  im.build();
  DropResult result;
  result.settle = im.settle();
  // Objects that bounced out of the bin are taken away, like a robot cell operator would.
  std::vector<ObjectState> inside;
  for (const auto& s : im.states) {
    if (im.bin.contains(s.T_world_object.translation(), 0.0))
      inside.push_back(s);
    else
      result.escaped.push_back(s.id);
  }
  if (!result.escaped.empty()) {
    im.states = inside;
    im.build();
    const SettleResult again = im.settle();
    result.settle.sim_time += again.sim_time;
    result.settle.at_rest = again.at_rest;
  }
  return result;
}

SettleResult BinPhysics::place(const std::vector<Pose>& T_world_objects) {
  auto& im = *impl_;
  im.states.clear();
  im.parked.clear();
  for (std::size_t i = 0; i < T_world_objects.size(); ++i) {
    if (!T_world_objects[i].matrix().allFinite())
      throw InputError("parameter", "poses[" + std::to_string(i) + "]", "must be finite");
    im.states.push_back({static_cast<int>(i), T_world_objects[i]});
  }
  im.build();
  return im.settle();
}

PickResult BinPhysics::pick(int id) {
  auto& im = *impl_;
  const auto& gp = im.params.gripper;
  const Pose T_world_object = im.states[static_cast<std::size_t>(im.body_of(id) - 1)].T_world_object;
  constexpr double kOpeningMargin = 0.02;  // [m] finger clearance around the part on approach
  const TopGrasp grasp = plan_top_grasp(im.object, T_world_object, gp, kOpeningMargin);
  const double bottom = (im.bin.T_world_bin * Vec3::Zero()).z();
  Pose T_world_tool = top_down_tool(grasp);
  T_world_tool.translation().z() = std::max(grasp.centre.z(), bottom + gp.finger_thickness);
  Pose above = T_world_tool;
  above.translation().z() = std::max(grasp.top, bottom + im.bin.inner_size.z()) + 0.03;
  return im.trial(id, above, T_world_tool, std::min(gp.max_opening, grasp.width + kOpeningMargin), true);
}

PickResult BinPhysics::grasp(int id, const Pose& T_world_tool, double opening) {
  auto& im = *impl_;
  im.body_of(id);  // throws for an unknown id
  if (!(opening > 0) || opening > im.params.gripper.max_opening)
    throw InputError("parameter", "opening", "must be in (0, " + std::to_string(im.params.gripper.max_opening) + "] m");
  // Start back along the approach, far enough for the fingertips to clear the rim by 3 cm.
  const Vec3 back = -T_world_tool.linear().col(2);
  const double rim = (im.bin.T_world_bin * Vec3(0, 0, im.bin.inner_size.z())).z() + 0.03;
  const double up = back.z();
  const double distance = up > 0.2 ? std::clamp((rim - T_world_tool.translation().z()) / up, 0.05, 0.3) : 0.1;
  Pose start = T_world_tool;
  start.translation() += distance * back;
  return im.trial(id, start, T_world_tool, opening, false);
}

std::vector<ObjectState> BinPhysics::objects() const {
  std::vector<ObjectState> in_cell;
  for (std::size_t k = 0; k < impl_->states.size(); ++k)
    if (!impl_->is_parked(k)) in_cell.push_back(impl_->states[k]);
  return in_cell;
}

}  // namespace binpick::sim
