// RobotModel: forward kinematics against hand-computed poses, IK round trips (project arm,
// UR5, Nextage), collisions against analytic geometry, bad URDFs.
#include <cmath>
#include <fstream>
#include <functional>
#include <random>

#include <gtest/gtest.h>

#include "binpick/error.hpp"
#include "binpick/robot/robot_model.hpp"
#include "binpick/robot/srdf.hpp"
#include "binpick/robot/urdf_gripper.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace br = binpick::robot;
using binpick::Pose;
using binpick::Vec3;

namespace {

const std::filesystem::path kArm = binpick::test::kDataDir / "robots" / "binpick_arm.urdf";

double angle_between(const Pose& a, const Pose& b) { return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle(); }

Eigen::VectorXd random_configuration(const br::RobotModel& robot, std::mt19937_64& rng, double margin = 0.2) {
  Eigen::VectorXd q = robot.home();
  for (std::size_t i = 0; i < robot.joints().size(); ++i) {
    const auto& j = robot.joints()[i];
    const double m = j.prismatic ? 0.0 : margin;
    const double lo = std::max(j.lower, -M_PI) + m, hi = std::min(j.upper, M_PI) - m;
    q[static_cast<Eigen::Index>(i)] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

// FK(IK(FK(q))) for random q from a different start: within 0.1 mm and 0.01 degrees.
void expect_ik_round_trips(const br::RobotModel& robot, const std::string& link, int trials, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  int found = 0;
  for (int t = 0; t < trials; ++t) {
    const Eigen::VectorXd q = random_configuration(robot, rng);
    const Pose target = robot.forward(link, q);
    const auto ik = robot.inverse(link, target, robot.home());
    if (!ik.found) continue;
    ++found;
    const Pose reached = robot.forward(link, ik.q);
    EXPECT_LT((reached.translation() - target.translation()).norm(), 1e-4) << link << " trial " << t;
    EXPECT_LT(angle_between(reached, target) * 180 / M_PI, 0.01) << link << " trial " << t;
    for (std::size_t i = 0; i < robot.joints().size(); ++i) {
      EXPECT_GE(ik.q[static_cast<Eigen::Index>(i)], robot.joints()[i].lower - 1e-9);
      EXPECT_LE(ik.q[static_cast<Eigen::Index>(i)], robot.joints()[i].upper + 1e-9);
    }
  }
  EXPECT_GE(found, trials * 9 / 10) << link << ": reachable targets (they came from FK) not solved";
}

}  // namespace

TEST(RobotModel, ProjectArmKinematicsMatchTheUrdf) {
  const auto robot = br::RobotModel::load(kArm);
  EXPECT_EQ(robot.name(), "binpick_arm");
  EXPECT_EQ(robot.root_link(), "base_link");
  ASSERT_EQ(robot.joints().size(), 8u);  // six arm joints, two prismatic fingers
  EXPECT_TRUE(robot.joints()[6].prismatic);
  EXPECT_EQ(robot.chain_joints("tool_link"), (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(robot.chain_joints("left_finger"), (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(robot.chain_joints("link_2"), (std::vector<int>{0, 1}));
  // Straight up at zero: tool_link at 0.1 + 0.1 + 0.45 + 0.4 + 0.07 + 0.07 + 0.02 + 0.11 = 1.32 m,
  // its closing axis x along the flange's y.
  const Pose home_tool = robot.forward("tool_link", robot.home());
  EXPECT_LT((home_tool.translation() - Vec3(0, 0, 1.32)).norm(), 1e-12);
  EXPECT_LT((home_tool.linear().col(0) - Vec3::UnitY()).norm(), 1e-12);
  // Each finger's inner face 5 cm from the tool axis when open; closing 2 cm moves it to 3 cm.
  Eigen::VectorXd closed = robot.home();
  closed[6] = 0.02;
  EXPECT_LT((robot.forward("left_finger", robot.home()).translation() - Vec3(0, 0.054, 1.25)).norm(), 1e-12);
  EXPECT_LT((robot.forward("left_finger", closed).translation() - Vec3(0, 0.034, 1.25)).norm(), 1e-12);
  EXPECT_LT((robot.forward("camera_link", robot.home()).translation() - Vec3(0.08, 0, 1.23)).norm(), 1e-12);
  // Joint 2 at +90 degrees lays the arm along +x (rotation about +y turns +z into +x).
  Eigen::VectorXd q = robot.home();
  q[1] = M_PI / 2;
  EXPECT_LT((robot.forward("tool_link", q).translation() - Vec3(1.12, 0, 0.2)).norm(), 1e-12);
  // ... and joint 6 turns the camera, 8 cm off the flange axis, about it.
  q[1] = 0;
  q[5] = M_PI / 2;
  const Pose camera = robot.forward("camera_link", q);
  EXPECT_LT((camera.translation() - Vec3(0, 0.08, 1.23)).norm(), 1e-12);
  EXPECT_LT((camera.linear() * Vec3::UnitX() - Vec3::UnitY()).norm(), 1e-12);
  // IK from a configuration returns that configuration (the nearest solution).
  std::mt19937_64 rng(3);
  for (int t = 0; t < 20; ++t) {
    const Eigen::VectorXd r = random_configuration(robot, rng);
    const auto ik = robot.inverse("tool_link", robot.forward("tool_link", r), r);  // from r itself
    ASSERT_TRUE(ik.found);
    EXPECT_LT((ik.q - r).cwiseAbs().maxCoeff(), 1e-6) << "the current configuration is the nearest solution";
  }
  EXPECT_THROW(robot.forward("no_such_link", robot.home()), binpick::InputError);
  EXPECT_THROW(robot.forward("tool_link", Eigen::VectorXd::Zero(3)), binpick::InputError);
}

TEST(RobotModel, ProjectArmIkRoundTripsAndUnreachableTargets) {
  const auto robot = br::RobotModel::load(kArm);
  expect_ik_round_trips(robot, "tool_link", 40, 5);
  expect_ik_round_trips(robot, "camera_link", 20, 6);
  Pose far = Pose::Identity();
  far.translation() = Vec3(2.5, 0, 0.5);  // beyond the 1.32 m reach
  const auto ik = robot.inverse("tool_link", far, robot.home());
  EXPECT_FALSE(ik.found);
  EXPECT_GT(ik.position_error, 1.0);
}

TEST(RobotModel, CollisionsOfTheProjectArm) {
  const auto robot = br::RobotModel::load(kArm);
  EXPECT_FALSE(robot.check_collision(robot.home()).colliding);
  // A box around the raised gripper, and one far away.
  std::vector<br::Obstacle> obstacles{{"near_box", binpick::geometry::Primitive::box(Vec3(0.05, 0.05, 0.05))},
                                      {"far_box", binpick::geometry::Primitive::box(Vec3(0.05, 0.05, 0.05))}};
  obstacles[0].shape.T_parent_primitive.translation() = Vec3(0, 0, 1.25);
  obstacles[1].shape.T_parent_primitive.translation() = Vec3(2, 2, 0);
  const auto report = robot.check_collision(robot.home(), obstacles);
  EXPECT_TRUE(report.colliding);
  for (const auto& [link, obstacle] : report.pairs) EXPECT_EQ(obstacle, "near_box");
  // The forearm folded down onto the upper arm: link_3 and link_2 are joined by one joint
  // (never checked), but the wrist reaches the shoulder.
  Eigen::VectorXd folded = robot.home();
  folded[2] = 2.6;
  folded[4] = 2.0;
  const auto self = robot.check_collision(folded);
  EXPECT_TRUE(self.colliding);
  for (const auto& [a, b] : self.pairs) EXPECT_FALSE(a == "link_2" && b == "link_3");
}

TEST(RobotModel, SelfCollisionOfAHandBuiltChain) {
  // a -(fixed)- a2, a -(revolute z)- b -(revolute z)- c: c's box overlaps a's box only when
  // the joints turn it back over a.
  binpick::test::TempDir dir;
  const auto urdf = dir.path() / "chain.urdf";
  std::ofstream(urdf) << R"(<robot name="chain">
    <link name="a"><collision><geometry><box size="0.2 0.2 0.2"/></geometry></collision></link>
    <link name="b"><collision><origin xyz="0.25 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
    <link name="c"><collision><origin xyz="0.25 0 0"/><geometry><sphere radius="0.05"/></geometry></collision></link>
    <joint name="ab" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0.3 0 0"/><axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
    <joint name="bc" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
  </robot>)";
  const auto robot = br::RobotModel::load(urdf);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(2);
  EXPECT_FALSE(robot.check_collision(q).colliding);  // c's sphere at x = 1.05
  q[0] = M_PI;  // b turned back: c's sphere at x = 0.3 - 0.75 = -0.45, beyond a (|x| <= 0.1)
  EXPECT_FALSE(robot.check_collision(q).colliding);
  q[1] = M_PI;  // c turned back over b: its sphere at x = 0.3 - 0.5 + 0.25 = 0.05, inside a
  const auto report = robot.check_collision(q);
  ASSERT_TRUE(report.colliding);
  EXPECT_EQ(report.pairs, (std::vector<std::pair<std::string, std::string>>{{"a", "c"}}));
  br::RobotModelParams disabled;
  // Checking only what moves with a joint: c moves with both, a with neither.
  EXPECT_FALSE(robot.check_collision(q, {}, {}).colliding);
  EXPECT_EQ(robot.check_collision(q, {}, {1}).pairs, report.pairs);
  const br::Obstacle at_b{"at_b", binpick::geometry::Primitive::sphere(0.06, Pose(Eigen::Translation3d(0.55, 0, 0)))};
  EXPECT_TRUE(robot.check_collision(Eigen::VectorXd::Zero(2), {at_b}).colliding);  // b's box spans x in [0.5, 0.6]
  EXPECT_FALSE(robot.check_collision(Eigen::VectorXd::Zero(2), {at_b}, {1}).colliding) << "b does not move with joint bc";
  EXPECT_TRUE(robot.check_collision(Eigen::VectorXd::Zero(2), {at_b}, {0}).colliding);
  disabled.disabled_collisions = {{"c", "a"}};
  EXPECT_FALSE(br::RobotModel::load(urdf, disabled).check_collision(q).colliding);
  disabled.disabled_collisions = {{"c", "nowhere"}};
  EXPECT_THROW(br::RobotModel::load(urdf, disabled), binpick::InputError);
}

namespace {
// A wrist turning a palm with two prismatic fingers along y; the second mimics the first
// (multiplier -1, offset `offset2`), or another joint (`followed2`, with an extra <mimic> on
// the first finger when `loop`).
std::string gripper_urdf(const std::string& followed2 = "f1", double offset2 = 0.002, bool loop = false) {
  const std::string finger = "<collision><geometry><box size='0.01 0.01 0.04'/></geometry></collision>";
  return R"(<robot name="hand">
    <link name="base"/><link name="palm"/>
    <link name="finger1">)" + finger + R"(</link><link name="finger2">)" + finger + R"(</link>
    <joint name="wrist" type="revolute"><parent link="base"/><child link="palm"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
    <joint name="f1" type="prismatic"><parent link="palm"/><child link="finger1"/><origin xyz="0 0.04 0.05"/><axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/>)" +
         (loop ? "<mimic joint='f2'/>" : "") + R"(</joint>
    <joint name="f2" type="prismatic"><parent link="palm"/><child link="finger2"/><origin xyz="0 -0.04 0.05"/><axis xyz="0 -1 0"/><limit lower="-0.04" upper="0" effort="1" velocity="1"/><mimic joint=")" +
         followed2 + "\" multiplier='-1' offset='" + std::to_string(offset2) + R"('/></joint>
  </robot>)";
}
}  // namespace

TEST(RobotModel, MimicJointsFollowTheJointTheyMimic) {
  binpick::test::TempDir dir;
  const auto urdf = dir.path() / "hand.urdf";
  std::ofstream(urdf) << gripper_urdf();
  const auto robot = br::RobotModel::load(urdf);
  ASSERT_EQ(robot.joints().size(), 2u) << "the mimic joint is not in the configuration";
  EXPECT_EQ(robot.joints()[0].name, "wrist");
  EXPECT_EQ(robot.joints()[1].name, "f1");
  Eigen::VectorXd q(2);
  q << 0.7, 0.01;  // the wrist turned, finger 1 moved 1 cm in along -y
  const Pose palm = Pose(Eigen::Translation3d(0, 0, 0.1)) * Eigen::AngleAxisd(0.7, Vec3::UnitZ());
  // finger 2 at -1 x 0.01 + 0.002 along -y: 8 mm in along +y from its origin
  const Vec3 finger1 = palm * Vec3(0, 0.04 - 0.01, 0.05), finger2 = palm * Vec3(0, -0.04 + 0.008, 0.05);
  EXPECT_LT((robot.forward("finger1", q).translation() - finger1).norm(), 1e-12);
  EXPECT_LT((robot.forward("finger2", q).translation() - finger2).norm(), 1e-12);
  // The fingers are bodies of their own: closed onto each other they collide.
  EXPECT_FALSE(robot.check_collision(q).colliding);
  q[1] = 0.04;  // finger 1 at y = 0, finger 2 at y = -0.04 + 0.038 = -0.002: boxes 1 cm wide overlap
  const auto report = robot.check_collision(q);
  ASSERT_TRUE(report.colliding);
  EXPECT_EQ(report.pairs, (std::vector<std::pair<std::string, std::string>>{{"finger1", "finger2"}}));
  // A chain of mimics composes: f2 mimics m, which mimics f1 with multiplier 2, offset 0.001.
  std::string chained = gripper_urdf("m");
  chained.insert(chained.find("</robot>"),
                 "<link name='m_link'/><joint name='m' type='prismatic'><parent link='palm'/><child link='m_link'/><axis xyz='1 0 0'/>"
                 "<limit lower='0' upper='1' effort='1' velocity='1'/><mimic joint='f1' multiplier='2' offset='0.001'/></joint>");
  std::ofstream(urdf) << chained;
  const auto composed = br::RobotModel::load(urdf);
  ASSERT_EQ(composed.joints().size(), 2u);
  q << 0.0, 0.01;  // m = 0.021, f2 = -0.021 + 0.002 = -0.019 along -y: 19 mm along +y
  EXPECT_LT((composed.forward("finger2", q).translation() - Vec3(0, -0.04 + 0.019, 0.15)).norm(), 1e-12);
  EXPECT_LT((composed.forward("m_link", q).translation() - Vec3(0.021, 0, 0.1)).norm(), 1e-12);
  EXPECT_THROW(composed.inverse("finger2", composed.forward("finger2", q), q), binpick::InputError);
  EXPECT_TRUE(composed.inverse("palm", composed.forward("palm", q), q).found);
}

namespace {
std::string error_field(const std::function<void()>& f) {
  try {
    f();
  } catch (const binpick::InputError& e) {
    return e.field();
  }
  return "(no error)";
}

binpick::geometry::FixedFrame frame(const std::string& name, const std::string& parent, const Vec3& xyz, double yaw = 0) {
  return {name, parent, Pose(Eigen::Translation3d(xyz) * Eigen::AngleAxisd(yaw, Vec3::UnitZ()))};
}
}  // namespace

TEST(UrdfGripper, ProjectArmsFingersMeasuredFromTheUrdf) {
  // binpick_arm.urdf: fingers 8 mm thick, 2 cm wide, 7 cm long, 10 cm apart, each closing 5 cm.
  const auto robot = br::RobotModel::load(kArm);
  const auto g = br::find_urdf_gripper(robot, "tool_link", {}, "cell.yaml");
  ASSERT_TRUE(g.has_value());
  ASSERT_EQ(g->finger_joints.size(), 2u);
  EXPECT_EQ(robot.joints()[static_cast<std::size_t>(g->finger_joints[0])].name, "left_finger_joint");
  EXPECT_EQ(robot.joints()[static_cast<std::size_t>(g->finger_joints[1])].name, "right_finger_joint");
  EXPECT_NEAR(g->geometry.max_opening, 0.10, 1e-9);
  EXPECT_NEAR(g->geometry.min_opening, 0.0, 1e-9);
  EXPECT_NEAR(g->geometry.finger_length, 0.07, 1e-9);
  EXPECT_NEAR(g->geometry.finger_width, 0.02, 1e-9);
  EXPECT_NEAR(g->geometry.finger_thickness, 0.008, 1e-9);
  const Eigen::VectorXd q = g->with_opening(robot.home(), 0.06);  // each finger 2 cm in
  for (int j : g->finger_joints) EXPECT_NEAR(q[j], 0.02, 1e-9);
  EXPECT_NEAR(g->opening(robot, "tool_link", g->with_opening(robot.home(), 0.0437)), 0.0437, 1e-9);
  // A tool frame turned about z (x across the closing line), or 1 cm short of the tips.
  br::RobotModelParams params;
  params.extra_frames = {frame("turned", "gripper_base", Vec3(0, 0, 0.11)), frame("short", "gripper_base", Vec3(0, 0, 0.10), M_PI / 2)};
  const auto framed = br::RobotModel::load(kArm, params);
  EXPECT_EQ(error_field([&] { br::find_urdf_gripper(framed, "turned", {}, "cell.yaml"); }), "robot.tool_link");
  EXPECT_EQ(error_field([&] { br::find_urdf_gripper(framed, "short", {}, "cell.yaml"); }), "robot.tool_link");
  br::UrdfGripperParams named;
  named.finger_joints = {"joint_3"};
  EXPECT_EQ(error_field([&] { br::find_urdf_gripper(robot, "tool_link", named, "cell.yaml"); }), "gripper.finger_joints");
  EXPECT_EQ(error_field([&] { br::find_urdf_gripper(robot, "nowhere", {}, "cell.yaml"); }), "robot.tool_link");
}

TEST(UrdfGripper, MimicFingerAndExtraFrames) {
  // gripper_urdf(): finger 1 at y = 0.04 closing along -y by f1; finger 2 at y = -0.04 - 0.002
  // + f1 (its mimic's offset), fingers 1 cm thick, 4 cm long from z = 0.13 to 0.17 (the palm at
  // z = 0.1). Inner faces at 0.035 - f1 and -0.037 + f1: a gap of 0.072 - 2 f1, centred at y = -0.001.
  binpick::test::TempDir dir;
  const auto urdf = dir.path() / "hand.urdf";
  std::ofstream(urdf) << gripper_urdf();
  br::RobotModelParams params;
  params.extra_frames = {frame("tool", "palm", Vec3(0, -0.001, 0.07), M_PI / 2)};
  const auto robot = br::RobotModel::load(urdf, params);
  EXPECT_LT((robot.forward("tool", robot.home()).translation() - Vec3(0, -0.001, 0.17)).norm(), 1e-12);
  const auto g = br::find_urdf_gripper(robot, "tool", {}, "cell.yaml");
  ASSERT_TRUE(g.has_value());
  ASSERT_EQ(g->finger_joints.size(), 1u);
  EXPECT_EQ(robot.joints()[static_cast<std::size_t>(g->finger_joints[0])].name, "f1");
  EXPECT_EQ(g->finger_links, (std::vector<std::string>{"finger1", "finger2"}));
  EXPECT_NEAR(g->geometry.max_opening, 0.072, 1e-9);
  EXPECT_NEAR(g->geometry.min_opening, 0.0, 1e-9);  // -0.008: the fingers would pass each other
  EXPECT_NEAR(g->geometry.finger_length, 0.04, 1e-9);
  EXPECT_NEAR(g->geometry.finger_width, 0.01, 1e-9);
  EXPECT_NEAR(g->geometry.finger_thickness, 0.01, 1e-9);
  EXPECT_NEAR(g->with_opening(robot.home(), 0.05)[g->finger_joints[0]], 0.011, 1e-9);
  // Frames the URDF cannot take: a name it has, a parent it lacks.
  params.extra_frames = {frame("palm", "base", Vec3::Zero())};
  EXPECT_EQ(error_field([&] { br::RobotModel::load(urdf, params); }), "frames.palm");
  params.extra_frames = {frame("tool", "nowhere", Vec3::Zero())};
  EXPECT_EQ(error_field([&] { br::RobotModel::load(urdf, params); }), "frames.tool.parent");
  // Nothing movable below the tool: no gripper in the URDF.
  std::ofstream(urdf) << R"(<robot name="arm"><link name="a"/><link name="b"/><joint name="j" type="revolute"><parent link="a"/>
    <child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>)";
  EXPECT_FALSE(br::find_urdf_gripper(br::RobotModel::load(urdf), "b", {}, "cell.yaml").has_value());
}

TEST(RobotModel, BadUrdfsAreErrorsNamingTheProblem) {
  binpick::test::TempDir dir;
  const auto expect_error = [&](const std::string& xml, const std::string& fragment, const br::RobotModelParams& p = {}) {
    const auto path = dir.path() / "bad.urdf";
    std::ofstream(path) << xml;
    try {
      br::RobotModel::load(path, p);
      ADD_FAILURE() << "no error for " << xml;
    } catch (const binpick::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error("<robot name='x'><link name='a'>", "not a valid URDF");
  expect_error("not xml at all", "not a valid URDF");
  const std::string mesh = "<robot name='m'><link name='a'><collision><geometry><mesh filename='%s'/></geometry></collision></link></robot>";
  const auto with = [&](const std::string& uri) { return mesh.substr(0, mesh.find("%s")) + uri + mesh.substr(mesh.find("%s") + 2); };
  expect_error(with("missing.stl"), "does not exist");
  expect_error(with("package://nowhere/a.stl"), "package 'nowhere'");
  expect_error(gripper_urdf("nowhere"), "joint nowhere");
  expect_error(gripper_urdf("f1", 0.002, true), "loops");
  expect_error(gripper_urdf("wrist"), "prismatic and a revolute");
  EXPECT_THROW(br::RobotModel::load(dir.path() / "absent.urdf"), binpick::InputError);
}

TEST(RealRobots, Ur5IkRoundTripsAndMeshCollisions) {
  BINPICK_REQUIRE_REAL_DATA("robots/example-robot-data");
  br::RobotModelParams params;
  params.packages["example-robot-data"] = external_path;
  const auto robot = br::RobotModel::load(external_path / "robots/ur_description/urdf/ur5_robot.urdf", params);
  ASSERT_EQ(robot.joints().size(), 6u);
  expect_ik_round_trips(robot, "tool0", 30, 7);
  EXPECT_FALSE(robot.check_collision(robot.home()).colliding);  // stretched out along the base
  // Without the package map the STL collision meshes cannot be found.
  EXPECT_THROW(br::RobotModel::load(external_path / "robots/ur_description/urdf/ur5_robot.urdf"), binpick::InputError);
}

TEST(RealRobots, BaxterAsShippedWithItsMimicFingers) {
  // Baxter's description as published: two arms, a head, DAE meshes, and electric grippers
  // whose right finger mimics the left one (multiplier -1).
  BINPICK_REQUIRE_REAL_DATA("robots/example-robot-data");
  br::RobotModelParams params;
  params.packages["example-robot-data"] = external_path;
  const auto robot = br::RobotModel::load(external_path / "robots/baxter_description/urdf/baxter.urdf", params);
  for (const auto& j : robot.joints()) EXPECT_NE(j.name, "l_gripper_r_finger_joint") << "a mimic joint is not in the configuration";
  const auto left = robot.chain_joints("l_gripper_l_finger");
  ASSERT_FALSE(left.empty());
  EXPECT_EQ(robot.joints()[static_cast<std::size_t>(left.back())].name, "l_gripper_l_finger_joint");
  Eigen::VectorXd q = robot.home();
  const auto base = [&] { return robot.forward("left_gripper_base_link", q).inverse(); };
  const Vec3 open_l = (base() * robot.forward("l_gripper_l_finger", q)).translation();
  const Vec3 open_r = (base() * robot.forward("l_gripper_r_finger", q)).translation();
  q[left.back()] = 0.02;  // the left finger 2 cm along the base's +y, the right one 2 cm along -y
  EXPECT_LT(((base() * robot.forward("l_gripper_l_finger", q)).translation() - open_l - Vec3(0, 0.02, 0)).norm(), 1e-9);
  EXPECT_LT(((base() * robot.forward("l_gripper_r_finger", q)).translation() - open_r + Vec3(0, 0.02, 0)).norm(), 1e-9);
  expect_ik_round_trips(robot, "left_gripper_base_link", 10, 3);
}

TEST(RealRobots, BaxtersLeftGripperMeasuredFromItsUrdf) {
  // Baxter's electric gripper with its narrow extended fingers, closing along the gripper
  // base's y: pads 6.5 mm thick whose inner faces sit 8 mm off the centre line plus the finger
  // joint's travel (0 to 20.833 mm), bars 13.5 mm thick reaching z = 0.13785, mounts 5 cm long
  // across the centre line near the palm; the tip pads 4.2 cm wide.
  BINPICK_REQUIRE_REAL_DATA("robots/example-robot-data");
  br::RobotModelParams params;
  params.packages["example-robot-data"] = external_path;
  params.extra_frames = {frame("tool", "left_gripper_base_link", Vec3(0, 0, 0.13785), M_PI / 2)};
  const auto robot = br::RobotModel::load(external_path / "robots/baxter_description/urdf/baxter.urdf", params);
  const auto g = br::find_urdf_gripper(robot, "tool", {}, "baxter.yaml");
  ASSERT_TRUE(g.has_value());
  ASSERT_EQ(g->finger_joints.size(), 1u);
  EXPECT_EQ(robot.joints()[static_cast<std::size_t>(g->finger_joints[0])].name, "l_gripper_l_finger_joint");
  EXPECT_NEAR(g->geometry.max_opening, 0.016 + 2 * 0.020833, 1e-6);
  EXPECT_NEAR(g->geometry.min_opening, 0.016, 1e-6);
  EXPECT_NEAR(g->geometry.finger_length, 0.13785 - 0.0198, 1e-6);
  EXPECT_NEAR(g->geometry.finger_width, 0.042, 1e-6);
  EXPECT_NEAR(g->geometry.finger_thickness, 0.0145, 1e-6);
  EXPECT_NEAR(g->with_opening(robot.home(), 0.03)[g->finger_joints[0]], 0.007, 1e-6);
  // Baxter's own endpoint frame: z right, 5 mm short of the tips, x across the closing line.
  EXPECT_EQ(error_field([&] { br::find_urdf_gripper(robot, "left_gripper", {}, "baxter.yaml"); }), "robot.tool_link");
}

TEST(Srdf, DisabledPairsAndGroupStatesOfAHandWrittenFile) {
  binpick::test::TempDir dir;
  const auto urdf = dir.path() / "hand.urdf", srdf = dir.path() / "hand.srdf";
  std::ofstream(urdf) << gripper_urdf();
  std::ofstream(srdf) << R"(<robot name="hand">
    <group_state name="open" group="all"><joint name="wrist" value="0.5"/><joint name="hand/f1" value="0.01"/><joint name="f2" value="-0.008"/></group_state>
    <disable_collisions link1="finger1" link2="finger2" reason="Never"/>
  </robot>)";
  const auto s = br::load_srdf(srdf);
  EXPECT_EQ(s.robot, "hand");
  ASSERT_EQ(s.disabled_collisions.size(), 1u);
  br::RobotModelParams params;
  params.disabled_collisions = s.disabled_collisions;
  const auto robot = br::RobotModel::load(urdf, params);
  const Eigen::VectorXd q = br::group_state_configuration(robot, s, "open", robot.home(), srdf.string());
  EXPECT_DOUBLE_EQ(q[0], 0.5);
  EXPECT_DOUBLE_EQ(q[1], 0.01);  // "hand/f1": the robot's name as a prefix; f2 (a mimic) skipped
  Eigen::VectorXd closed = q;
  closed[1] = 0.04;  // the fingers overlap (MimicJointsFollowTheJointTheyMimic), but the pair is disabled
  EXPECT_FALSE(robot.check_collision(closed).colliding);
  const auto error_of = [&](const std::string& state) {
    try {
      br::group_state_configuration(robot, s, state, robot.home(), srdf.string());
    } catch (const binpick::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of("closed").find("known: open"), std::string::npos) << error_of("closed");
  std::ofstream(srdf) << R"(<robot name="hand"><group_state name="far"><joint name="f1" value="0.5"/></group_state>
    <group_state name="odd"><joint name="elbow" value="0"/></group_state></robot>)";
  const auto bad = br::load_srdf(srdf);
  EXPECT_THROW(br::group_state_configuration(robot, bad, "far", robot.home(), srdf.string()), binpick::InputError);
  EXPECT_THROW(br::group_state_configuration(robot, bad, "odd", robot.home(), srdf.string()), binpick::InputError);
  for (const std::string text : {"<robot><disable_collisions link1='a'/></robot>", "<robot><group_state name='s'><joint name='j'/></group_state></robot>",
                                 "<robot", "<other/>"}) {
    std::ofstream(srdf) << text;
    EXPECT_THROW(br::load_srdf(srdf), binpick::InputError) << text;
  }
  EXPECT_THROW(br::load_srdf(dir.path() / "absent.srdf"), binpick::InputError);
}

TEST(RealRobots, BaxtersSrdfAsShipped) {
  // Baxter's manipulation SRDF: 398 disabled pairs, and a "neutral" state whose joints carry
  // the robot's name as a prefix ("baxter/left_s0").
  BINPICK_REQUIRE_REAL_DATA("robots/example-robot-data");
  const auto s = br::load_srdf(external_path / "robots/baxter_description/srdf/baxter_manipulation.srdf");
  EXPECT_EQ(s.disabled_collisions.size(), 398u);
  br::RobotModelParams params;
  params.packages["example-robot-data"] = external_path;
  params.disabled_collisions = s.disabled_collisions;
  const auto robot = br::RobotModel::load(external_path / "robots/baxter_description/urdf/baxter.urdf", params);
  ASSERT_EQ(s.group_states.count("neutral"), 1u);
  const Eigen::VectorXd q = br::group_state_configuration(robot, s, "neutral", robot.home(), "baxter_manipulation.srdf");
  EXPECT_EQ(q.size(), static_cast<Eigen::Index>(robot.joints().size()));
  EXPECT_FALSE(robot.check_collision(q).colliding) << "the neutral pose is collision-free with the SRDF's pairs";
}

TEST(RealRobots, NextageBothArmsIkRoundTrips) {
  // The paper's robot: the sensor on one wrist, the hand on the other, one chest joint shared.
  BINPICK_REQUIRE_REAL_DATA("robots/nextage_description");
  br::RobotModelParams params;
  params.packages["nextage_description"] = external_path;
  const auto robot = br::RobotModel::load(external_path / "urdf/NextageOpen.urdf", params);
  EXPECT_EQ(robot.joints().size(), 15u);
  const auto right = robot.chain_joints("RARM_JOINT5_Link"), left = robot.chain_joints("LARM_JOINT5_Link");
  ASSERT_EQ(right.size(), 7u);  // chest + 6
  EXPECT_EQ(right.front(), left.front());
  expect_ik_round_trips(robot, "RARM_JOINT5_Link", 20, 8);
  expect_ik_round_trips(robot, "LARM_JOINT5_Link", 20, 9);
}
