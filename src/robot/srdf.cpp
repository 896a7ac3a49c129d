#include "binpick/robot/srdf.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include <tinyxml.h>

#include "binpick/error.hpp"

namespace binpick::robot {
namespace {

std::string attribute(const TiXmlElement& e, const char* name, const std::string& source, const std::string& where) {
  const char* value = e.Attribute(name);
  if (!value || !*value) throw InputError(source, where, std::string("has no '") + name + "' attribute");
  return value;
}

}  // namespace

Srdf load_srdf(const std::filesystem::path& path, const io::InputLimits& limits) {
  const std::string source = path.string();
  if (!std::filesystem::exists(path)) throw InputError(source, "", "file not found");
  io::check_file_size(path, limits);
  std::ifstream in(path);
  if (!in) throw IoError(source, "cannot be read");
  std::stringstream text;
  text << in.rdbuf();
  TiXmlDocument document;
  document.Parse(text.str().c_str());
  if (document.Error()) throw InputError(source, "", std::string("is not valid XML: ") + document.ErrorDesc());
  const TiXmlElement* root = document.RootElement();
  if (!root || std::string(root->Value()) != "robot") throw InputError(source, "", "has no <robot> element");
  Srdf srdf;
  srdf.robot = root->Attribute("name") ? root->Attribute("name") : "";
  int pair = 0;
  for (const TiXmlElement* e = root->FirstChildElement("disable_collisions"); e; e = e->NextSiblingElement("disable_collisions"), ++pair) {
    const std::string where = "disable_collisions[" + std::to_string(pair) + "]";
    srdf.disabled_collisions.emplace_back(attribute(*e, "link1", source, where), attribute(*e, "link2", source, where));
  }
  for (const TiXmlElement* s = root->FirstChildElement("group_state"); s; s = s->NextSiblingElement("group_state")) {
    const std::string name = attribute(*s, "name", source, "group_state");
    auto& joints = srdf.group_states[name];
    for (const TiXmlElement* j = s->FirstChildElement("joint"); j; j = j->NextSiblingElement("joint")) {
      const std::string where = "group_state " + name;
      const std::string joint = attribute(*j, "name", source, where);
      double value = NAN;
      if (j->QueryDoubleAttribute("value", &value) != TIXML_SUCCESS || !std::isfinite(value))
        throw InputError(source, where + " joint " + joint, "has no finite 'value'");
      joints[joint] = value;
    }
  }
  return srdf;
}

Eigen::VectorXd group_state_configuration(const RobotModel& robot, const Srdf& srdf, const std::string& state,
                                          const Eigen::VectorXd& base, const std::string& source) {
  const auto found = srdf.group_states.find(state);
  if (found == srdf.group_states.end()) {
    std::string known;
    for (const auto& [name, joints] : srdf.group_states) known += (known.empty() ? "" : ", ") + name;
    throw InputError(source, "group_state", "no state '" + state + "' (known: " + (known.empty() ? "none" : known) + ")");
  }
  Eigen::VectorXd q = base;
  const std::string prefix = srdf.robot + "/";
  for (const auto& [written, value] : found->second) {
    const std::string name = !srdf.robot.empty() && written.rfind(prefix, 0) == 0 ? written.substr(prefix.size()) : written;
    const auto& mimics = robot.mimic_joints();
    if (std::find(mimics.begin(), mimics.end(), name) != mimics.end()) continue;
    const auto& joints = robot.joints();
    const auto it = std::find_if(joints.begin(), joints.end(), [&](const Joint& j) { return j.name == name; });
    if (it == joints.end())
      throw InputError(source, "group_state " + state, "joint '" + written + "' is not a movable joint of robot " + robot.name());
    if (value < it->lower || value > it->upper)
      throw InputError(source, "group_state " + state + " joint " + written,
                       std::to_string(value) + " is outside its limits [" + std::to_string(it->lower) + ", " + std::to_string(it->upper) + "]");
    q[it - joints.begin()] = value;
  }
  return q;
}

}  // namespace binpick::robot
