#include "binpick/io/cell_config.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "binpick/error.hpp"
#include "binpick/geometry/industrial_parts.hpp"
#include "binpick/geometry/sensor_profiles.hpp"
#include "binpick/io/atomic_file.hpp"
#include "binpick/io/mesh_io.hpp"
#include "yaml_reader.hpp"

namespace binpick::io {
namespace {

using detail::YamlMap;

std::set<std::string> keys_of(const std::vector<BoundParam>& fields) {
  std::set<std::string> keys;
  for (const auto& f : fields) keys.insert(f.info->name);
  return keys;
}

// Reads the fields the map has into what they are bound to, each checked against its schema;
// `given` gets "prefix.key" of each. `required`: a missing field is an error too.
void read_params(const YamlMap& m, const std::vector<BoundParam>& fields, std::set<std::string>* given = nullptr,
                 const std::string& prefix = "", bool required = false) {
  for (const auto& f : fields) {
    const std::string& key = f.info->name;
    if (!m.has(key) && !required) continue;
    ParamValue value;
    switch (f.info->kind) {
      case ParamInfo::Kind::Boolean: value = m.boolean(key, false); break;
      case ParamInfo::Kind::Integer: value = m.whole_number(key); break;
      case ParamInfo::Kind::Real: value = m.number(key); break;
      case ParamInfo::Kind::Reals: value = m.numbers(key); break;
      case ParamInfo::Kind::Choice: value = m.string(key); break;
    }
    const std::string problem = f.info->problem(value);
    if (!problem.empty()) m.fail(key, problem);
    f.set(value);
    if (given) given->insert(prefix + key);
  }
}

void emit_value(YAML::Emitter& out, const ParamValue& value) {
  if (const auto* b = std::get_if<bool>(&value)) out << *b;
  else if (const auto* i = std::get_if<long long>(&value)) out << *i;
  else if (const auto* d = std::get_if<double>(&value)) out << *d;
  else if (const auto* t = std::get_if<std::string>(&value)) out << *t;
  else out << YAML::Flow << std::get<std::vector<double>>(value);
}

// The fields as keys of the map being written; a derived one only where `given` has "prefix.key".
void emit_fields(YAML::Emitter& out, const std::vector<BoundParam>& fields, const std::set<std::string>& given = {},
                 const std::string& prefix = "") {
  for (const auto& f : fields) {
    if (!f.info->derived.empty() && !given.count(prefix + f.info->name)) continue;
    out << YAML::Key << f.info->name << YAML::Value;
    emit_value(out, f.get());
  }
}

// The fields as a block of their own.
void emit_params(YAML::Emitter& out, const std::vector<BoundParam>& fields, const std::set<std::string>& given = {},
                 const std::string& prefix = "") {
  out << YAML::BeginMap;
  emit_fields(out, fields, given, prefix);
  out << YAML::EndMap;
}

SensorConfig read_sensor(const YamlMap& m) {
  SensorConfig s;
  // A named model gives the intrinsics, ranges and noise, which the fields given override.
  s.model = m.string("model", s.model);
  const auto& known = geometry::sensor_models();
  if (std::find(known.begin(), known.end(), s.model) == known.end()) {
    std::string names;
    for (const auto& name : known) names += (names.empty() ? "" : ", ") + name;
    m.fail("model", "unknown sensor model '" + s.model + "' (known: " + names + ")");
  }
  s.camera = geometry::sensor_profile(s.model);
  const bool named = m.has("model");
  if (!named || m.has("intrinsics")) {  // all six fields, or none
    const auto fields = geometry::Intrinsics::schema().bind(s.camera.intrinsics);
    read_params(m.map("intrinsics", keys_of(fields)), fields, nullptr, "", true);
  }
  s.camera.min_range = named ? m.positive("min_range", s.camera.min_range) : m.positive("min_range");
  s.camera.max_range = named ? m.positive("max_range", s.camera.max_range) : m.positive("max_range");
  if (s.camera.max_range <= s.camera.min_range) m.fail("max_range", "must exceed min_range");
  s.T_world_camera = m.pose("pose");
  if (m.has("noise")) {
    const auto fields = geometry::NoiseParams::schema().bind(s.camera.noise);
    read_params(m.map("noise", keys_of(fields)), fields);
  }
  return s;
}

// A symmetry override (`object.symmetries`), BOP's form in metres: discrete transformations as
// 16 numbers (a 4x4 matrix, row by row), continuous ones as an axis and a point on it.
geometry::Symmetries read_symmetries(const YamlMap& m) {
  geometry::Symmetries s;
  if (m.has("discrete")) {
    const auto lists = m.number_lists("discrete");
    for (std::size_t i = 0; i < lists.size(); ++i) {
      const std::string item = "discrete[" + std::to_string(i) + "]";
      if (lists[i].size() != 16) m.fail(item, "expected 16 numbers: a 4x4 matrix, row by row");
      const Mat4 M = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(lists[i].data());
      if ((M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() > 1e-9) m.fail(item, "the last row must be 0 0 0 1");
      const Mat3 R = M.topLeftCorner<3, 3>();
      const double off = (R.transpose() * R - Mat3::Identity()).norm();
      if (off > 1e-4)
        m.fail(item, "is not a rotation: R^T R differs from the identity by " + std::to_string(off));
      if (R.determinant() < 0) m.fail(item, "is a reflection (determinant -1), not a rotation");
      Pose T = Pose::Identity();
      T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
      T.translation() = M.topRightCorner<3, 1>();
      s.discrete.push_back(T);
    }
  }
  if (m.has("continuous")) {
    for (const auto& c : m.maps("continuous", {"axis", "offset"})) {
      const Vec3 axis = c.vec3("axis");
      if (axis.norm() < 1e-9) c.fail("axis", "must not be zero");
      s.continuous.push_back({axis.normalized(), c.vec3("offset")});
    }
    if (s.continuous.size() > 1) m.fail("continuous", "at most one axis (a part turning freely about two is a ball)");
  }
  return s;
}

ObjectConfig read_object(const YamlMap& m, const std::filesystem::path& folder) {
  ObjectConfig o;
  const bool has_part = m.has("part"), has_mesh = m.has("mesh");
  if (has_part == has_mesh) m.fail("", "needs exactly one of 'part' (a generated part) or 'mesh' (a file)");
  if (has_part) {
    o.part = m.string("part");
    const auto& names = geometry::part_names();
    if (std::find(names.begin(), names.end(), o.part) == names.end()) {
      std::string known;
      for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
      m.fail("part", "unknown part '" + o.part + "' (known: " + known + ")");
    }
    if (m.has("seed")) {
      const double seed = m.number("seed");
      if (!(seed >= 0 && seed <= 9007199254740992.0) || std::floor(seed) != seed) m.fail("seed", "must be a whole number >= 0");
      o.seed = static_cast<std::uint64_t>(seed);
      try {
        geometry::make_part(o.part, o.seed);
      } catch (const InputError& e) {  // a drawn dimension the builder refuses
        m.fail("seed", std::string("gives a degenerate ") + o.part + ": " + e.what());
      }
    }
  } else {
    if (m.has("seed")) m.fail("seed", "only a generated 'part' has a seed");
    o.mesh = folder / m.string("mesh");
    if (!std::filesystem::is_regular_file(o.mesh)) m.fail("mesh", "file not found: " + o.mesh.string());
  }
  if (m.has("collision_mesh")) {
    o.collision_mesh = folder / m.string("collision_mesh");
    if (!std::filesystem::is_regular_file(o.collision_mesh))
      m.fail("collision_mesh", "file not found: " + o.collision_mesh.string());
  }
  o.scale = m.positive("scale", o.scale);
  m.boolean("symmetric", false);  // read by binpick <= 0.1 (ADD-S); symmetries are now found from the mesh
  if (m.has("symmetries")) o.symmetries = read_symmetries(m.map("symmetries", {"discrete", "continuous"}));
  o.density = m.positive("density", o.density);
  return o;
}

std::vector<GraspConfig> read_grasps(const YamlMap& m, double max_opening) {
  std::vector<GraspConfig> grasps;
  for (const auto& g : m.maps("grasps", {"position", "approach", "closing", "opening"})) {
    GraspConfig c;
    c.position = g.vec3("position");
    c.approach = g.vec3("approach");
    c.closing = g.vec3("closing");
    if (c.approach.norm() < 1e-9) g.fail("approach", "must not be zero");
    if (c.closing.norm() < 1e-9) g.fail("closing", "must not be zero");
    c.approach.normalize();
    c.closing.normalize();
    if (std::abs(c.approach.dot(c.closing)) > std::sin(0.5 * M_PI / 180)) g.fail("closing", "must be perpendicular to approach");
    c.opening = g.positive("opening");
    if (c.opening > max_opening)
      g.fail("opening", "exceeds the gripper's max_opening " + std::to_string(max_opening) + " m, got " + std::to_string(c.opening));
    grasps.push_back(c);
  }
  return grasps;
}

GripperConfig read_gripper(const YamlMap& m) {
  GripperConfig g;
  const auto fields = GripperConfig::schema().bind(g);
  auto keys = keys_of(fields);
  keys.insert("finger_joints");
  const YamlMap block = m.map("gripper", keys);
  std::set<std::string> given;
  read_params(block, fields, &given);
  for (const auto& length : geometry::kGripperLengths) g.geometry_in_file |= given.count(length.name) > 0;
  if (g.geometry.min_opening >= g.geometry.max_opening) block.fail("min_opening", "must be below max_opening");
  if (block.has("finger_joints")) g.finger_joints = block.strings("finger_joints");
  return g;
}

RobotConfig read_robot(const YamlMap& m, const std::filesystem::path& folder) {
  RobotConfig r;
  r.urdf = folder / m.string("urdf");
  if (!std::filesystem::is_regular_file(r.urdf)) m.fail("urdf", "file not found: " + r.urdf.string());
  if (m.has("packages"))
    for (const auto& [name, dir] : m.string_map("packages")) {
      r.packages.emplace_back(name, folder / dir);
      if (!std::filesystem::is_directory(r.packages.back().second))
        m.fail("packages." + name, "folder not found: " + r.packages.back().second.string());
    }
  r.T_world_base = m.pose("pose");
  if (m.has("frames"))
    for (const YamlMap& f : m.maps("frames", {"name", "parent", "pose"}))
      r.frames.push_back({f.string("name"), f.string("parent"), f.pose("pose")});
  r.sensor_link = m.string("sensor_link");
  r.tool_link = m.string("tool_link");
  if (m.has("home_deg")) r.home_deg = m.numbers("home_deg");
  if (m.has("srdf")) {
    r.srdf = folder / m.string("srdf");
    if (!std::filesystem::is_regular_file(r.srdf)) m.fail("srdf", "file not found: " + r.srdf.string());
  }
  if (m.has("home")) {
    r.home = m.string("home");
    if (r.srdf.empty()) m.fail("home", "names a group state of the SRDF, but the robot block has no 'srdf'");
    if (!r.home_deg.empty()) m.fail("home", "and home_deg both set: give one start configuration");
  }
  if (m.has("disabled_collisions")) r.disabled_collisions = m.string_pairs("disabled_collisions");
  return r;
}

void emit_vec3(YAML::Emitter& out, const char* key, const Vec3& v) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << v.x() << v.y() << v.z() << YAML::EndSeq;
}

void emit_pose(YAML::Emitter& out, const char* key, const Pose& T) {
  const Vec3 ypr = T.linear().eulerAngles(2, 1, 0) * (180.0 / M_PI);
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  emit_vec3(out, "xyz", T.translation());
  emit_vec3(out, "rpy_deg", Vec3(ypr.z(), ypr.y(), ypr.x()));
  out << YAML::EndMap;
}

CellConfig read_cell_config(const std::filesystem::path& path, bool with_robot, const std::vector<CellSection>& sections) {
  const std::string source = path.string();
  if (!std::filesystem::is_regular_file(path)) throw InputError(source, "", "cell file not found");
  std::set<std::string> keys{"format_version", "table", "bin", "sensor", "object", "robot", "gripper", "limits"};
  keys.insert(section_keys().begin(), section_keys().end());
  const YamlMap root = detail::load_yaml_file(source, keys);
  const int version = root.integer("format_version");
  if (version != kCellFormatVersion)
    root.fail("format_version", "is " + std::to_string(version) + ", this binpick reads " +
                                    std::to_string(kCellFormatVersion));
  CellConfig cell;
  cell.source = path;
  if (root.has("limits")) {
    const auto fields = InputLimits::schema().bind(cell.limits);
    read_params(root.map("limits", keys_of(fields)), fields);
  }

  const YamlMap table = root.map("table", {"size", "pose"});
  cell.table.size = table.positive_vec3("size");
  cell.table.T_world_table = table.pose("pose");

  const YamlMap bin = root.map("bin", {"inner_size", "wall_thickness", "pose"});
  cell.bin.inner_size = bin.positive_vec3("inner_size");
  cell.bin.wall_thickness = bin.positive("wall_thickness");
  cell.bin.T_world_bin = bin.pose("pose");

  cell.sensor = read_sensor(root.map("sensor", {"model", "intrinsics", "min_range", "max_range", "pose", "noise"}));
  if (root.has("gripper")) cell.gripper = read_gripper(root);
  const YamlMap object = root.map(
      "object", {"part", "seed", "mesh", "collision_mesh", "scale", "symmetric", "symmetries", "density", "grasps"});
  cell.object = read_object(object, std::filesystem::absolute(path).parent_path());
  if (object.has("grasps")) cell.object.grasps = read_grasps(object, cell.gripper.geometry.max_opening);
  for (const auto& section : sections)
    if (root.has(section.key)) read_params(root.map(section.key, keys_of(section.fields)), section.fields, &cell.given, section.key + ".");
  const auto folder = std::filesystem::absolute(path).parent_path();
  if (root.has("robot") && with_robot)
    cell.robot = read_robot(root.map("robot", {"urdf", "packages", "pose", "frames", "sensor_link", "tool_link",
                                               "home_deg", "srdf", "home", "disabled_collisions"}),
                            folder);
  return cell;
}
}  // namespace

const ParamSchema<GripperConfig>& GripperConfig::schema() {
  static const auto schema = [] {
    using P = GripperConfig;
    ParamSchema<P> s;
    s.include(&P::geometry, geometry::GripperGeometry::schema());
    s.add("grip_force", &P::grip_force, "[N] per finger (simulated trials)").above(0);
    s.add("closing_speed", &P::closing_speed,
          "[m/s] per finger, unloaded (simulated trials: a finger much faster than a real gripper's tunnels over a 4 mm plate's "
          "edge in one physics step)")
        .above(0);
    return s;
  }();
  return schema;
}

CellConfig load_cell_config(const std::filesystem::path& path, bool with_robot, const std::vector<CellSection>& sections) {
  // The readers above name the field of every error they check; a conversion yaml-cpp refuses
  // that they did not foresee still names the file and the place.
  try {
    return read_cell_config(path, with_robot, sections);
  } catch (const YAML::Exception& e) {
    throw InputError(path.string(), "", "malformed YAML at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

namespace {

void emit_sensor(YAML::Emitter& out, const SensorConfig& sensor) {
  const auto& cam = sensor.camera;
  out << YAML::Key << "sensor" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "model" << YAML::Value << sensor.model;
  auto intrinsics = cam.intrinsics;
  out << YAML::Key << "intrinsics" << YAML::Value;
  emit_params(out, geometry::Intrinsics::schema().bind(intrinsics));
  out << YAML::Key << "min_range" << YAML::Value << cam.min_range << YAML::Key << "max_range" << YAML::Value
      << cam.max_range;
  emit_pose(out, "pose", sensor.T_world_camera);
  auto noise = cam.noise;
  out << YAML::Key << "noise" << YAML::Value;
  emit_params(out, geometry::NoiseParams::schema().bind(noise));
  out << YAML::EndMap;
}

void emit_object(YAML::Emitter& out, const ObjectConfig& o) {
  out << YAML::Key << "object" << YAML::Value << YAML::BeginMap;
  if (!o.part.empty()) out << YAML::Key << "part" << YAML::Value << o.part;
  if (o.seed) out << YAML::Key << "seed" << YAML::Value << *o.seed;
  if (!o.mesh.empty()) out << YAML::Key << "mesh" << YAML::Value << o.mesh.string();
  if (!o.collision_mesh.empty()) out << YAML::Key << "collision_mesh" << YAML::Value << o.collision_mesh.string();
  out << YAML::Key << "scale" << YAML::Value << o.scale << YAML::Key << "density" << YAML::Value << o.density;
  if (o.symmetries) {
    out << YAML::Key << "symmetries" << YAML::Value << YAML::BeginMap << YAML::Key << "discrete" << YAML::Value
        << YAML::BeginSeq;
    for (const auto& T : o.symmetries->discrete) {
      out << YAML::Flow << YAML::BeginSeq;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) out << T.matrix()(r, c);
      out << YAML::EndSeq;
    }
    out << YAML::EndSeq << YAML::Key << "continuous" << YAML::Value << YAML::BeginSeq;
    for (const auto& c : o.symmetries->continuous) {
      out << YAML::Flow << YAML::BeginMap;
      emit_vec3(out, "axis", c.axis);
      emit_vec3(out, "offset", c.offset);
      out << YAML::EndMap;
    }
    out << YAML::EndSeq << YAML::EndMap;
  }
  if (!o.grasps.empty()) {
    out << YAML::Key << "grasps" << YAML::Value << YAML::BeginSeq;
    for (const auto& g : o.grasps) {
      out << YAML::Flow << YAML::BeginMap;
      emit_vec3(out, "position", g.position);
      emit_vec3(out, "approach", g.approach);
      emit_vec3(out, "closing", g.closing);
      out << YAML::Key << "opening" << YAML::Value << g.opening << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }
  out << YAML::EndMap;
}

void emit_gripper(YAML::Emitter& out, const GripperConfig& gr) {
  auto gripper = gr;
  out << YAML::Key << "gripper" << YAML::Value << YAML::BeginMap;
  emit_fields(out, GripperConfig::schema().bind(gripper));
  out << YAML::Key << "finger_joints" << YAML::Value << YAML::Flow << gr.finger_joints << YAML::EndMap;
}

void emit_robot(YAML::Emitter& out, const RobotConfig& r) {
  out << YAML::Key << "robot" << YAML::Value << YAML::BeginMap << YAML::Key << "urdf" << YAML::Value << r.urdf.string();
  out << YAML::Key << "packages" << YAML::Value << YAML::BeginMap;
  for (const auto& [name, dir] : r.packages) out << YAML::Key << name << YAML::Value << dir.string();
  out << YAML::EndMap;
  emit_pose(out, "pose", r.T_world_base);
  if (!r.frames.empty()) {
    out << YAML::Key << "frames" << YAML::Value << YAML::BeginSeq;
    for (const auto& f : r.frames) {
      out << YAML::BeginMap << YAML::Key << "name" << YAML::Value << f.name << YAML::Key << "parent" << YAML::Value << f.parent;
      emit_pose(out, "pose", f.T_parent_frame);
      out << YAML::EndMap;
    }
    out << YAML::EndSeq;
  }
  out << YAML::Key << "sensor_link" << YAML::Value << r.sensor_link << YAML::Key << "tool_link" << YAML::Value
      << r.tool_link;
  if (r.home.empty()) out << YAML::Key << "home_deg" << YAML::Value << YAML::Flow << r.home_deg;
  if (!r.srdf.empty()) out << YAML::Key << "srdf" << YAML::Value << r.srdf.string();
  if (!r.home.empty()) out << YAML::Key << "home" << YAML::Value << r.home;
  out << YAML::Key << "disabled_collisions" << YAML::Value << YAML::BeginSeq;
  for (const auto& [a, b] : r.disabled_collisions) out << YAML::Flow << YAML::BeginSeq << a << b << YAML::EndSeq;
  out << YAML::EndSeq << YAML::EndMap;
}

}  // namespace

std::string cell_config_text(const CellConfig& cell, const std::vector<CellSection>& sections) {
  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << YAML::Comment("binpick cell; lengths in metres, angles in degrees (see docs/cell.md)");
  out << YAML::BeginMap << YAML::Key << "format_version" << YAML::Value << kCellFormatVersion;
  out << YAML::Key << "table" << YAML::Value << YAML::BeginMap;
  emit_vec3(out, "size", cell.table.size);
  emit_pose(out, "pose", cell.table.T_world_table);
  out << YAML::EndMap << YAML::Key << "bin" << YAML::Value << YAML::BeginMap;
  emit_vec3(out, "inner_size", cell.bin.inner_size);
  out << YAML::Key << "wall_thickness" << YAML::Value << cell.bin.wall_thickness;
  emit_pose(out, "pose", cell.bin.T_world_bin);
  out << YAML::EndMap;

  emit_sensor(out, cell.sensor);
  emit_object(out, cell.object);
  emit_gripper(out, cell.gripper);
  if (cell.robot) emit_robot(out, *cell.robot);
  for (const auto& section : sections) {
    out << YAML::Key << section.key << YAML::Value;
    emit_params(out, section.fields, cell.given, section.key + ".");
  }
  auto limits = cell.limits;
  out << YAML::Key << "limits" << YAML::Value;
  emit_params(out, InputLimits::schema().bind(limits));
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

void save_cell_config(const CellConfig& cell, const std::filesystem::path& path, const std::vector<CellSection>& sections) {
  const std::string text = cell_config_text(cell, sections);
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream file(tmp);
    file << text;
    file.close();
    if (!file) throw IoError(path.string(), "write failed");
  });
}

namespace {

// A closed mesh is convex when no vertex lies in front of a face's plane by more than 0.5 % of
// its diameter (up to 4000 faces, evenly spread, are checked).
bool is_convex(const geometry::TriangleMesh& mesh) {
  const double tolerance = 0.005 * mesh.diameter();
  const std::size_t step = std::max<std::size_t>(1, mesh.triangles.size() / 4000);
  for (std::size_t f = 0; f < mesh.triangles.size(); f += step) {
    const auto& t = mesh.triangles[f];
    const Vec3 &a = mesh.vertices[static_cast<std::size_t>(t[0])], &b = mesh.vertices[static_cast<std::size_t>(t[1])],
               &c = mesh.vertices[static_cast<std::size_t>(t[2])];
    const Vec3 n = (b - a).cross(c - a);
    if (n.norm() < 1e-15) continue;
    const Vec3 u = n.normalized();
    for (const auto& v : mesh.vertices)
      if (u.dot(v - a) > tolerance) return false;
  }
  return true;
}

}  // namespace

geometry::ObjectModel load_object_model(const ObjectConfig& object, const InputLimits& limits) {
  geometry::ObjectModel model;
  model.density = object.density;
  if (!object.part.empty()) {
    auto part = geometry::make_part(object.part, object.seed);
    model.name = part.name;
    model.mesh = std::move(part.mesh);
    for (auto& v : model.mesh.vertices) v *= object.scale;
    for (auto p : part.primitives) {
      p.T_parent_primitive.translation() *= object.scale;
      p.size *= object.scale;
      for (auto& v : p.hull_vertices) v *= object.scale;
      model.collision.push_back(std::move(p));
    }
  } else {
    model.name = object.mesh.stem().string();
    const auto visual_parts = load_mesh_parts(object.mesh, object.scale, limits);
    for (const auto& p : visual_parts) model.mesh.append(p);
    // Physics: one convex geom per part when the collision file holds several meshes (a convex
    // decomposition such as V-HACD's), otherwise the convex hull of the whole mesh.
    const bool separate = !object.collision_mesh.empty();
    const auto parts = separate ? load_mesh_parts(object.collision_mesh, object.scale, limits) : visual_parts;
    if (parts.size() > 1 || separate)
      for (const auto& p : parts) model.collision.push_back(geometry::Primitive::convex_hull(p.vertices));
    else
      model.collision = {geometry::Primitive::convex_hull(model.mesh.vertices)};
    const bool closed = model.mesh.is_watertight() && model.mesh.volume() > 0;
    if (!closed)
      model.warnings.push_back(object.mesh.string() +
                               ": the mesh is not watertight or encloses no volume; symmetries and views use its surface");
    else if (!separate && parts.size() == 1 && !is_convex(model.mesh))
      model.warnings.push_back(object.mesh.string() +
                               ": concave, but simulated as its convex hull (one mesh and no object.collision_mesh): give "
                               "object.collision_mesh, a convex decomposition (V-HACD, say), for trials whose contacts match the part");
  }
  const double diameter = model.mesh.diameter();
  if (!(diameter >= 0.005 && diameter <= 1.0))
    model.warnings.push_back("object.scale: the part measures " + std::to_string(diameter) +
                             " m across, outside 5 mm - 1 m: binpick works in metres (a mesh in millimetres needs scale: 0.001)");
  model.symmetries = object.symmetries ? *object.symmetries : geometry::detect_symmetries(model.mesh);
  return model;
}

}  // namespace binpick::io
