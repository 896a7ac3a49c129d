#include "binpick/robot/robot_model.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include <Eigen/Geometry>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <kdl/chainiksolverpos_lma.hpp>
#include <kdl/tree.hpp>
#include <urdf_parser/urdf_parser.h>

#include "binpick/error.hpp"
#include "binpick/io/mesh_io.hpp"

namespace binpick::robot {
namespace {

using Shape = std::shared_ptr<fcl::CollisionGeometryd>;

Pose to_pose(const urdf::Pose& p) {
  Pose T = Pose::Identity();
  T.translation() = Vec3(p.position.x, p.position.y, p.position.z);
  T.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  return T;
}

KDL::Frame to_kdl(const Pose& T) {
  const Mat3& R = T.linear();
  return KDL::Frame(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)),
                    KDL::Vector(T.translation().x(), T.translation().y(), T.translation().z()));
}

fcl::Transform3d to_fcl(const Pose& T) {
  fcl::Transform3d X = fcl::Transform3d::Identity();
  X.linear() = T.linear();
  X.translation() = T.translation();
  return X;
}

Shape mesh_shape(const geometry::TriangleMesh& mesh) {
  auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  std::vector<fcl::Vector3d> vertices(mesh.vertices.begin(), mesh.vertices.end());
  std::vector<fcl::Triangle> triangles;
  for (const auto& t : mesh.triangles)
    triangles.emplace_back(static_cast<std::size_t>(t.x()), static_cast<std::size_t>(t.y()), static_cast<std::size_t>(t.z()));
  model->beginModel();
  model->addSubModel(vertices, triangles);
  model->endModel();
  model->computeLocalAABB();
  return model;
}

Shape primitive_shape(const geometry::Primitive& p, const std::string& name) {
  using S = geometry::Primitive::Shape;
  switch (p.shape) {
    case S::Box: return std::make_shared<fcl::Boxd>(2 * p.size.x(), 2 * p.size.y(), 2 * p.size.z());
    case S::Cylinder: return std::make_shared<fcl::Cylinderd>(p.size.x(), 2 * p.size.y());
    case S::Capsule: return std::make_shared<fcl::Capsuled>(p.size.x(), 2 * p.size.y());
    case S::Sphere: return std::make_shared<fcl::Sphered>(p.size.x());
    case S::ConvexHull: break;
  }
  throw InputError("parameter", "obstacle " + name, "convex hull obstacles are not supported (use boxes, cylinders, spheres)");
}

struct Geometry {
  Shape shape;
  Pose T_link_geometry = Pose::Identity();
};

struct Link {
  std::string name;
  int parent = -1;  // link index; -1 for the root
  int joint = -1;   // index into joints (movable), -1 when fixed to its parent, the root, or a mimic
  // A mimic joint (URDF <mimic>): its value is multiplier x q[mimic] + offset, mimic the index
  // into joints of the joint it follows (through any chain of mimics); -1 for none.
  int mimic = -1;
  double multiplier = 1, offset = 0;
  bool prismatic = false;
  Pose T_parent_joint = Pose::Identity();
  Vec3 axis = Vec3::UnitZ();
  int body = 0;  // rigid body: links joined by fixed joints share one
  std::vector<Geometry> geometries;
};

// The URDF's mimic joints while it is loaded: a mimic joint is not in the configuration, the
// joint it follows is resolved once all joints are known.
struct UrdfMimics {
  std::map<std::string, urdf::JointMimicSharedPtr> mimics;  // link -> the <mimic> of its joint
  std::map<std::string, std::string> joint_link;              // joint -> its child link
};

}  // namespace

struct RobotModel::Impl {
  std::string name;
  std::vector<Link> links;  // parents before children
  std::vector<std::string> link_names;
  std::map<std::string, int> link_index;
  std::vector<Joint> joints;
  std::vector<std::string> mimic_joints;
  KDL::Tree tree;
  std::vector<std::pair<int, int>> checked_pairs;  // link pairs for self-collision

  // RobotModel::load, after `name` and `tree`'s root: the links depth-first from the root
  // (parents before children, joints in that order), the joints the mimic joints follow, the
  // rigid bodies and the link pairs checked for self-collision.
  UrdfMimics add_links(const urdf::ModelInterface& model, const std::filesystem::path& urdf, const RobotModelParams& params);
  void resolve_mimics(const UrdfMimics& found, const std::filesystem::path& urdf);
  void choose_checked_pairs(const RobotModelParams& params);

  int link(const std::string& link_name, const char* what) const {
    const auto it = link_index.find(link_name);
    if (it == link_index.end()) throw InputError("parameter", what, "robot " + name + " has no link '" + link_name + "'");
    return it->second;
  }

  void check_size(const Eigen::VectorXd& q) const {
    if (q.size() != static_cast<Eigen::Index>(joints.size()) || !q.allFinite())
      throw InputError("parameter", "q", "a configuration of robot " + name + " has " + std::to_string(joints.size()) +
                                             " finite joint values, not " + std::to_string(q.size()));
  }

  std::vector<Pose> poses(const Eigen::VectorXd& q) const {
    std::vector<Pose> T(links.size(), Pose::Identity());
    for (std::size_t i = 1; i < links.size(); ++i) {
      const Link& l = links[i];
      Pose motion = Pose::Identity();
      if (l.joint >= 0 || l.mimic >= 0) {
        const double v = l.joint >= 0 ? q[l.joint] : l.multiplier * q[l.mimic] + l.offset;
        if (l.prismatic)
          motion.translation() = v * l.axis;
        else
          motion.linear() = Eigen::AngleAxisd(v, l.axis).toRotationMatrix();
      }
      T[i] = T[static_cast<std::size_t>(l.parent)] * l.T_parent_joint * motion;
    }
    return T;
  }
};

namespace {

std::filesystem::path resolve_mesh(const std::string& uri, const std::filesystem::path& urdf, const RobotModelParams& params,
                                   const std::string& link) {
  const std::string package = "package://", file = "file://";
  if (uri.rfind(package, 0) == 0) {
    const std::string rest = uri.substr(package.size());
    const std::string name = rest.substr(0, rest.find('/'));
    const auto it = params.packages.find(name);
    if (it == params.packages.end())
      throw InputError(urdf.string(), "link " + link + " mesh",
                       "package '" + name + "' of " + uri + " is not in the package map (robot.packages in the cell)");
    return it->second / rest.substr(std::min(rest.size(), name.size() + 1));
  }
  const std::filesystem::path path = uri.rfind(file, 0) == 0 ? std::filesystem::path(uri.substr(file.size())) : std::filesystem::path(uri);
  return path.is_absolute() ? path : urdf.parent_path() / path;
}

Geometry link_geometry(const urdf::Collision& c, const std::filesystem::path& urdf, const RobotModelParams& params,
                       const std::string& link) {
  Geometry g;
  g.T_link_geometry = to_pose(c.origin);
  const auto& geometry = c.geometry;
  if (!geometry) throw InputError(urdf.string(), "link " + link + " collision", "has no geometry");
  switch (geometry->type) {
    case urdf::Geometry::BOX: {
      const auto& d = static_cast<const urdf::Box&>(*geometry).dim;
      g.shape = std::make_shared<fcl::Boxd>(d.x, d.y, d.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c2 = static_cast<const urdf::Cylinder&>(*geometry);
      g.shape = std::make_shared<fcl::Cylinderd>(c2.radius, c2.length);
      break;
    }
    case urdf::Geometry::SPHERE:
      g.shape = std::make_shared<fcl::Sphered>(static_cast<const urdf::Sphere&>(*geometry).radius);
      break;
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(*geometry);
      const auto path = resolve_mesh(m.filename, urdf, params, link);
      if (!std::filesystem::exists(path))
        throw InputError(urdf.string(), "link " + link + " mesh", path.string() + " (from " + m.filename + ") does not exist");
      auto mesh = io::load_mesh(path, 1.0, params.limits);
      for (auto& v : mesh.vertices) v = v.cwiseProduct(Vec3(m.scale.x, m.scale.y, m.scale.z));
      g.shape = mesh_shape(mesh);
      break;
    }
  }
  return g;
}

// The URDF parsed, with the extra frames added to its XML as fixed joints like its own.
urdf::ModelInterfaceSharedPtr parse_urdf(const std::filesystem::path& urdf, const RobotModelParams& params) {
  if (std::filesystem::exists(urdf)) io::check_file_size(urdf, params.limits);
  std::ifstream in(urdf);
  if (!in && std::filesystem::exists(urdf)) throw IoError(urdf.string(), "cannot be read");
  if (!in) throw InputError(urdf.string(), "", "file not found");
  std::stringstream xml;
  xml << in.rdbuf();
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml.str());
  if (!model || !model->getRoot()) throw InputError(urdf.string(), "", "is not a valid URDF (urdfdom could not parse it)");
  if (!params.extra_frames.empty()) {  // added to the XML, fixed joints like the URDF's own
    std::string text = xml.str();
    std::ostringstream added;
    added.precision(17);
    std::set<std::string> names;
    for (const auto& f : params.extra_frames) {
      const std::string field = "frames." + f.name;
      if (model->getLink(f.name) || !names.insert(f.name).second)
        throw InputError("parameter", field, "robot " + model->getName() + " already has a link '" + f.name + "'");
      if (!model->getLink(f.parent) && !names.count(f.parent))
        throw InputError("parameter", field + ".parent", "robot " + model->getName() + " has no link '" + f.parent + "'");
      const Vec3 p = f.T_parent_frame.translation(), ypr = f.T_parent_frame.linear().eulerAngles(2, 1, 0);
      added << "<link name=\"" << f.name << "\"/><joint name=\"" << f.name << "_joint\" type=\"fixed\"><parent link=\""
            << f.parent << "\"/><child link=\"" << f.name << "\"/><origin xyz=\"" << p.x() << ' ' << p.y() << ' ' << p.z()
            << "\" rpy=\"" << ypr[2] << ' ' << ypr[1] << ' ' << ypr[0] << "\"/></joint>\n";
    }
    const auto end = text.rfind("</robot");
    if (end == std::string::npos) throw InputError(urdf.string(), "", "has no </robot> end tag");
    text.insert(end, added.str());
    model = urdf::parseURDF(text);
    if (!model || !model->getRoot()) throw InputError(urdf.string(), "", "is not a valid URDF with the extra frames");
  }

  return model;
}

}  // namespace

UrdfMimics RobotModel::Impl::add_links(const urdf::ModelInterface& model, const std::filesystem::path& urdf, const RobotModelParams& params) {
  // Depth-first from the root: parents before children, joints in that order. A mimic joint
  // is not in the configuration: its followed joint is resolved once all joints are known.
  UrdfMimics found;
  std::vector<std::pair<urdf::LinkConstSharedPtr, int>> stack{{model.getRoot(), -1}};
  while (!stack.empty()) {
    const auto [l, parent] = stack.back();
    stack.pop_back();
    Link link;
    link.name = l->name;
    link.parent = parent;
    if (const auto& j = l->parent_joint) {
      link.T_parent_joint = to_pose(j->parent_to_joint_origin_transform);
      link.axis = Vec3(j->axis.x, j->axis.y, j->axis.z);
      KDL::Joint kdl_joint(j->name, KDL::Joint::Fixed);
      const KDL::Frame F = to_kdl(link.T_parent_joint);
      switch (j->type) {
        case urdf::Joint::FIXED: break;
        case urdf::Joint::REVOLUTE:
        case urdf::Joint::CONTINUOUS:
        case urdf::Joint::PRISMATIC: {
          if (link.axis.norm() < 1e-9) throw InputError(urdf.string(), "joint " + j->name, "has a zero axis");
          link.axis.normalize();
          link.prismatic = j->type == urdf::Joint::PRISMATIC;
          found.joint_link[j->name] = l->name;
          if (j->mimic) {  // fixed in KDL's tree: inverse() refuses chains through it
            found.mimics[l->name] = j->mimic;
            mimic_joints.push_back(j->name);
            link.multiplier = j->mimic->multiplier;
            link.offset = j->mimic->offset;
            if (!std::isfinite(link.multiplier) || !std::isfinite(link.offset))
              throw InputError(urdf.string(), "joint " + j->name + " mimic", "multiplier and offset must be finite");
            break;
          }
          Joint joint;
          joint.name = j->name;
          joint.continuous = j->type == urdf::Joint::CONTINUOUS;
          joint.prismatic = link.prismatic;
          if (joint.continuous || !j->limits) {
            if (!joint.continuous) throw InputError(urdf.string(), "joint " + j->name, "has no <limit>");
            joint.lower = -2 * M_PI;
            joint.upper = 2 * M_PI;
          } else {
            joint.lower = j->limits->lower;
            joint.upper = j->limits->upper;
            if (!(joint.lower <= joint.upper))
              throw InputError(urdf.string(), "joint " + j->name, "has a lower limit above its upper limit");
          }
          link.joint = static_cast<int>(joints.size());
          joints.push_back(joint);
          const KDL::Vector axis = F.M * KDL::Vector(link.axis.x(), link.axis.y(), link.axis.z());
          kdl_joint = KDL::Joint(j->name, F.p, axis, link.prismatic ? KDL::Joint::TransAxis : KDL::Joint::RotAxis);
          break;
        }
        default:
          throw InputError(urdf.string(), "joint " + j->name, "floating and planar joints are not supported");
      }
      tree.addSegment(KDL::Segment(l->name, kdl_joint, F), links[static_cast<std::size_t>(parent)].name);
    }
    std::vector<urdf::CollisionSharedPtr> collisions = l->collision_array;
    if (collisions.empty() && l->collision) collisions.push_back(l->collision);
    for (const auto& c : collisions)
      if (c) link.geometries.push_back(link_geometry(*c, urdf, params, l->name));
    const int index = static_cast<int>(links.size());
    link_index[l->name] = index;
    link_names.push_back(l->name);
    links.push_back(std::move(link));
    for (auto it = l->child_links.rbegin(); it != l->child_links.rend(); ++it) stack.emplace_back(*it, index);
  }
  return found;
}

void RobotModel::Impl::resolve_mimics(const UrdfMimics& found, const std::filesystem::path& urdf) {
  // Each mimic joint follows a joint of the configuration, through any chain of mimics.
  for (const auto& [link_name, mimic] : found.mimics) {
    Link& link = links[static_cast<std::size_t>(link_index.at(link_name))];
    std::set<std::string> seen{link_name};
    std::string followed = mimic->joint_name;
    while (true) {
      const auto child = found.joint_link.find(followed);
      if (child == found.joint_link.end())
        throw InputError(urdf.string(), "joint " + followed, "is mimicked (by the joint of link " + link_name + ") but is not a movable joint of the URDF");
      if (!seen.insert(child->second).second)
        throw InputError(urdf.string(), "joint " + followed + " mimic", "the mimic chain loops");
      const Link& target = links[static_cast<std::size_t>(link_index.at(child->second))];
      if (target.prismatic != link.prismatic)
        throw InputError(urdf.string(), "joint " + followed, "a prismatic and a revolute joint cannot mimic each other");
      if (target.joint >= 0) {
        link.mimic = target.joint;
        break;
      }
      const auto& next = found.mimics.at(child->second);  // x = m1 (m2 y + o2) + o1
      link.offset += link.multiplier * next->offset;
      link.multiplier *= next->multiplier;
      followed = next->joint_name;
    }
  }
}

void RobotModel::Impl::choose_checked_pairs(const RobotModelParams& params) {
  // Rigid bodies (fixed joints) and the pairs of links that are checked for self-collision.
  for (auto& link : links)
    link.body = link.parent >= 0 && link.joint < 0 && link.mimic < 0 ? links[static_cast<std::size_t>(link.parent)].body
                                                                     : static_cast<int>(&link - links.data());
  std::set<std::pair<int, int>> skip;
  for (const auto& link : links)
    if (link.parent >= 0 && (link.joint >= 0 || link.mimic >= 0)) {
      const int a = links[static_cast<std::size_t>(link.parent)].body, b = link.body;
      skip.insert({std::min(a, b), std::max(a, b)});  // bodies joined by one joint
    }
  std::set<std::pair<int, int>> disabled;
  for (std::size_t k = 0; k < params.disabled_collisions.size(); ++k) {
    const std::string field = "disabled_collisions[" + std::to_string(k) + "]";
    const auto& [a, b] = params.disabled_collisions[k];
    const int i = link(a, field.c_str()), j = link(b, field.c_str());
    disabled.insert({std::min(i, j), std::max(i, j)});
  }
  const int n = static_cast<int>(links.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const Link &a = links[static_cast<std::size_t>(i)], &b = links[static_cast<std::size_t>(j)];
      if (a.geometries.empty() || b.geometries.empty() || a.body == b.body || disabled.count({i, j}) ||
          skip.count({std::min(a.body, b.body), std::max(a.body, b.body)}))
        continue;
      checked_pairs.emplace_back(i, j);
    }
}

RobotModel RobotModel::load(const std::filesystem::path& urdf, const RobotModelParams& params) {
  const auto model = parse_urdf(urdf, params);
  auto impl = std::make_shared<Impl>();
  impl->name = model->getName();
  impl->tree = KDL::Tree(model->getRoot()->name);
  impl->resolve_mimics(impl->add_links(*model, urdf, params), urdf);
  impl->choose_checked_pairs(params);
  RobotModel robot;
  robot.impl_ = std::move(impl);
  return robot;
}

const std::string& RobotModel::name() const { return impl_->name; }
const std::string& RobotModel::root_link() const { return impl_->link_names.front(); }
const std::vector<std::string>& RobotModel::links() const { return impl_->link_names; }
bool RobotModel::has_link(const std::string& link) const { return impl_->link_index.count(link) > 0; }
const std::vector<Joint>& RobotModel::joints() const { return impl_->joints; }
const std::vector<std::string>& RobotModel::mimic_joints() const { return impl_->mimic_joints; }

const std::string& RobotModel::parent_link(const std::string& link) const {
  static const std::string none;
  const int parent = impl_->links[static_cast<std::size_t>(impl_->link(link, "link"))].parent;
  return parent < 0 ? none : impl_->link_names[static_cast<std::size_t>(parent)];
}

int RobotModel::driving_joint(const std::string& link) const {
  const Link& l = impl_->links[static_cast<std::size_t>(impl_->link(link, "link"))];
  return l.joint >= 0 ? l.joint : l.mimic;
}

std::vector<Vec3> RobotModel::collision_vertices(const std::string& link) const {
  std::vector<Vec3> out;
  for (const Geometry& g : impl_->links[static_cast<std::size_t>(impl_->link(link, "link"))].geometries) {
    std::vector<Vec3> local;
    if (const auto* box = dynamic_cast<const fcl::Boxd*>(g.shape.get())) {
      for (int c = 0; c < 8; ++c)
        local.emplace_back((c & 1 ? 0.5 : -0.5) * box->side.x(), (c & 2 ? 0.5 : -0.5) * box->side.y(), (c & 4 ? 0.5 : -0.5) * box->side.z());
    } else if (const auto* cylinder = dynamic_cast<const fcl::Cylinderd*>(g.shape.get())) {
      for (int k = 0; k < 16; ++k)
        for (double z : {-cylinder->lz / 2, cylinder->lz / 2})
          local.emplace_back(cylinder->radius * std::cos(k * M_PI / 8), cylinder->radius * std::sin(k * M_PI / 8), z);
    } else if (const auto* sphere = dynamic_cast<const fcl::Sphered*>(g.shape.get())) {
      for (int axis = 0; axis < 3; ++axis)
        for (double sign : {-1.0, 1.0}) local.push_back(sign * sphere->radius * Vec3::Unit(axis));
      for (int c = 0; c < 8; ++c)
        local.push_back(sphere->radius / std::sqrt(3.0) * Vec3(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1));
    } else if (const auto* mesh = dynamic_cast<const fcl::BVHModel<fcl::OBBRSSd>*>(g.shape.get())) {
      local.assign(mesh->vertices, mesh->vertices + mesh->num_vertices);
    }
    for (const Vec3& v : local) out.push_back(g.T_link_geometry * v);
  }
  return out;
}

Eigen::VectorXd RobotModel::home() const {
  Eigen::VectorXd q(static_cast<Eigen::Index>(impl_->joints.size()));
  for (std::size_t i = 0; i < impl_->joints.size(); ++i)
    q[static_cast<Eigen::Index>(i)] = std::clamp(0.0, impl_->joints[i].lower, impl_->joints[i].upper);
  return q;
}

std::vector<int> RobotModel::chain_joints(const std::string& link) const {
  std::vector<int> chain;
  for (int i = impl_->link(link, "link"); i > 0; i = impl_->links[static_cast<std::size_t>(i)].parent)
    if (impl_->links[static_cast<std::size_t>(i)].joint >= 0) chain.push_back(impl_->links[static_cast<std::size_t>(i)].joint);
  std::reverse(chain.begin(), chain.end());
  return chain;
}

Pose RobotModel::forward(const std::string& link, const Eigen::VectorXd& q) const {
  const int i = impl_->link(link, "link");
  impl_->check_size(q);
  return impl_->poses(q)[static_cast<std::size_t>(i)];
}

IkResult RobotModel::inverse(const std::string& link, const Pose& T_root_link, const Eigen::VectorXd& q_current,
                             const IkParams& params) const {
  impl_->check_size(q_current);
  const std::vector<int> chain_index = chain_joints(link);
  for (int i = impl_->link(link, "link"); i > 0; i = impl_->links[static_cast<std::size_t>(i)].parent)
    if (impl_->links[static_cast<std::size_t>(i)].mimic >= 0)
      throw InputError("parameter", "link", "inverse kinematics of " + link + " passes the mimic joint of link " +
                                                impl_->links[static_cast<std::size_t>(i)].name + " (not supported)");
  IkResult result;
  result.q = q_current;
  result.position_error = result.rotation_error = std::numeric_limits<double>::infinity();
  if (chain_index.empty()) return result;
  KDL::Chain chain;
  if (!impl_->tree.getChain(root_link(), link, chain)) throw InputError("parameter", "link", "no KDL chain to " + link);
  // A start that stalls (joint steps below 1e-10 rad) stops: further iterations would not move it.
  KDL::ChainIkSolverPos_LMA solver(chain, 1e-12, params.max_iterations, 1e-10);
  const KDL::Frame target = to_kdl(T_root_link);
  const auto n = static_cast<unsigned>(chain_index.size());
  std::mt19937_64 rng(params.seed);
  std::vector<Eigen::VectorXd> solutions;
  double best_error = std::numeric_limits<double>::infinity();
  const auto& joints = impl_->joints;
  for (int start = 0; start <= params.restarts && static_cast<int>(solutions.size()) < params.solutions; ++start) {
    KDL::JntArray q0(n), q1(n);
    for (unsigned k = 0; k < n; ++k) {
      const Joint& j = joints[static_cast<std::size_t>(chain_index[k])];
      q0(k) = start == 0 ? q_current[chain_index[k]] : std::uniform_real_distribution<double>(j.lower, j.upper)(rng);
    }
    ++result.starts;
    solver.CartToJnt(q0, target, q1);
    // Revolute angles moved by whole turns into the limits, as near the current value as possible.
    Eigen::VectorXd q = q_current;
    bool within = true;
    for (unsigned k = 0; k < n; ++k) {
      const int i = chain_index[k];
      const Joint& j = joints[static_cast<std::size_t>(i)];
      double v = q1(k);
      if (!j.prismatic && std::isfinite(v)) {
        const double turns = std::round((q_current[i] - v) / (2 * M_PI));
        v += 2 * M_PI * turns;
        while (v > j.upper && v - 2 * M_PI >= j.lower) v -= 2 * M_PI;
        while (v < j.lower && v + 2 * M_PI <= j.upper) v += 2 * M_PI;
      }
      within = within && std::isfinite(v) && v >= j.lower - 1e-9 && v <= j.upper + 1e-9;
      q[i] = std::clamp(v, j.lower, j.upper);
    }
    const Pose T = forward(link, q);
    const double dp = (T.translation() - T_root_link.translation()).norm();
    const double dr = Eigen::AngleAxisd(T.linear().transpose() * T_root_link.linear()).angle();
    const bool ok = within && dp <= params.position_tolerance && dr <= params.rotation_tolerance;
    if (!ok) {
      if (solutions.empty() && dp + dr < best_error) {
        best_error = dp + dr;
        result.q = q;
        result.position_error = dp;
        result.rotation_error = dr;
      }
      continue;
    }
    const bool distinct = std::none_of(solutions.begin(), solutions.end(),
                                       [&](const Eigen::VectorXd& s) { return (s - q).cwiseAbs().maxCoeff() < 1e-3; });
    if (distinct) solutions.push_back(q);
  }
  if (solutions.empty()) return result;
  const auto nearest = std::min_element(solutions.begin(), solutions.end(), [&](const auto& a, const auto& b) {
    return (a - q_current).squaredNorm() < (b - q_current).squaredNorm();
  });
  result.found = true;
  result.q = *nearest;
  const Pose T = forward(link, result.q);
  result.position_error = (T.translation() - T_root_link.translation()).norm();
  result.rotation_error = Eigen::AngleAxisd(T.linear().transpose() * T_root_link.linear()).angle();
  return result;
}

CollisionReport RobotModel::check_collision(const Eigen::VectorXd& q, const std::vector<Obstacle>& obstacles) const {
  std::vector<int> all(impl_->joints.size());
  for (std::size_t j = 0; j < all.size(); ++j) all[j] = static_cast<int>(j);
  return check_collision(q, obstacles, all);
}

CollisionReport RobotModel::check_collision(const Eigen::VectorXd& q, const std::vector<Obstacle>& obstacles,
                                            const std::vector<int>& moving) const {
  impl_->check_size(q);
  const auto T = impl_->poses(q);
  // The links that move with `moving` (parents come before children).
  std::vector<char> moves(impl_->links.size(), 0);
  for (std::size_t i = 1; i < impl_->links.size(); ++i) {
    const Link& l = impl_->links[i];
    const int j = l.joint >= 0 ? l.joint : l.mimic;
    moves[i] = moves[static_cast<std::size_t>(l.parent)] || (j >= 0 && std::find(moving.begin(), moving.end(), j) != moving.end());
  }
  // One FCL object per link geometry at its pose, and per obstacle; bounding boxes first.
  struct Placed {
    int owner;  // link index, or -1 - obstacle index
    std::unique_ptr<fcl::CollisionObjectd> object;
  };
  std::vector<std::vector<Placed>> placed(impl_->links.size());
  std::vector<char> needed = moves;  // moves, or is checked against a link that does
  for (const auto& [i, j] : impl_->checked_pairs)
    if (moves[static_cast<std::size_t>(i)] || moves[static_cast<std::size_t>(j)])
      needed[static_cast<std::size_t>(i)] = needed[static_cast<std::size_t>(j)] = 1;
  for (std::size_t i = 0; i < impl_->links.size(); ++i)
    if (needed[i])
      for (const auto& g : impl_->links[i].geometries) {
        auto o = std::make_unique<fcl::CollisionObjectd>(g.shape, to_fcl(T[i] * g.T_link_geometry));
        o->computeAABB();
        placed[i].push_back({static_cast<int>(i), std::move(o)});
      }
  std::vector<Placed> placed_obstacles;
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    auto o = std::make_unique<fcl::CollisionObjectd>(primitive_shape(obstacles[k].shape, obstacles[k].name),
                                                     to_fcl(obstacles[k].shape.T_parent_primitive));
    o->computeAABB();
    placed_obstacles.push_back({-1 - static_cast<int>(k), std::move(o)});
  }
  const auto touch = [](const fcl::CollisionObjectd& a, const fcl::CollisionObjectd& b) {
    if (!a.getAABB().overlap(b.getAABB())) return false;
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    return fcl::collide(&a, &b, request, result) > 0;
  };
  CollisionReport report;
  for (const auto& [i, j] : impl_->checked_pairs) {
    if (!moves[static_cast<std::size_t>(i)] && !moves[static_cast<std::size_t>(j)]) continue;
    bool hit = false;
    for (const auto& a : placed[static_cast<std::size_t>(i)])
      for (const auto& b : placed[static_cast<std::size_t>(j)]) hit = hit || touch(*a.object, *b.object);
    if (hit) report.pairs.emplace_back(impl_->link_names[static_cast<std::size_t>(i)], impl_->link_names[static_cast<std::size_t>(j)]);
  }
  // The root's rigid body never moves: it stands on (touches) the table in every configuration.
  for (std::size_t i = 0; i < placed.size(); ++i)
    for (std::size_t k = 0; k < placed_obstacles.size() && impl_->links[i].body != 0 && moves[i]; ++k) {
      bool hit = false;
      for (const auto& a : placed[i]) hit = hit || touch(*a.object, *placed_obstacles[k].object);
      if (hit) report.pairs.emplace_back(impl_->link_names[i], obstacles[k].name);
    }
  std::sort(report.pairs.begin(), report.pairs.end());
  report.colliding = !report.pairs.empty();
  return report;
}

}  // namespace binpick::robot
