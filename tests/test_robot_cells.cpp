// Cells with vendors' robots (data/cells/ur5.yaml, baxter_left.yaml): frames added by the cell,
// the SRDF's pairs and home state, the gripper taken from the URDF and checked against the
// cell's gripper block, bad input naming the file and the field.
#include <fstream>
#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "binpick/error.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/pipeline/view_planning.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace bp = binpick::pipeline;
using binpick::Vec3;

namespace {

const std::filesystem::path kCells = binpick::test::kDataDir / "cells";

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// The shipped cell `name` with `from` replaced by `to`, written beside the shipped ones (its
// relative paths still resolve) under a name of the test's own.
struct EditedCell {
  std::filesystem::path path;
  EditedCell(const std::string& name, const std::string& from, const std::string& to) {
    std::string text = read_text(kCells / (name + ".yaml"));
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    path = std::filesystem::temp_directory_path() / ("binpick-test-cell-" + name + "-" + std::to_string(std::hash<std::string>()(to)) + ".yaml");
    // Relative paths of the shipped cell, made absolute.
    for (std::string::size_type p = 0; (p = text.find("../", p)) != std::string::npos;)
      text.replace(p, 3, (binpick::test::kDataDir / "").string()), p += binpick::test::kDataDir.string().size();
    std::ofstream(path) << text;
  }
  ~EditedCell() { std::filesystem::remove(path); }
};

// The InputError's source and field, or "(no error)".
std::pair<std::string, std::string> error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const binpick::InputError& e) {
    return {e.source(), e.field()};
  }
  return {"", "(no error)"};
}

}  // namespace

TEST(RobotCells, BaxtersGripperComesFromItsUrdf) {
  const auto cell = bp::load_cell(kCells / "baxter_left.yaml");
  const auto& g = cell.gripper.geometry;  // RealRobots.BaxtersLeftGripperMeasuredFromItsUrdf
  EXPECT_NEAR(g.max_opening, 0.016 + 2 * 0.020833, 1e-6);
  EXPECT_NEAR(g.min_opening, 0.016, 1e-6);
  EXPECT_NEAR(g.finger_width, 0.042, 1e-6);
  EXPECT_EQ(cell.gripper.finger_joints, std::vector<std::string>{"l_gripper_l_finger_joint"});
  const auto placement = bp::robot_placement(cell);
  ASSERT_TRUE(placement.gripper.has_value());
  // Home is the SRDF's "neutral" state: every joint at zero.
  EXPECT_LT(placement.q_current.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_FALSE(placement.robot.check_collision(placement.q_current).colliding);
  // The camera frame the cell adds: 9 cm along the hand's x, 3 cm along its z.
  const auto T_hand_camera = placement.robot.forward("left_hand_link", placement.q_current).inverse() *
                             placement.robot.forward("depth_camera", placement.q_current);
  EXPECT_LT((T_hand_camera.translation() - Vec3(0.09, 0, 0.03)).norm(), 1e-9);
}

TEST(RobotCells, FramesSrdfAndHomeSurviveSaveAndLoad) {
  const auto cell = binpick::pipeline::read_cell(kCells / "baxter_left.yaml");
  const binpick::test::TempDir dir;
  binpick::pipeline::save_cell(cell, dir.path() / "cell.yaml");
  const auto back = binpick::pipeline::read_cell(dir.path() / "cell.yaml");
  ASSERT_TRUE(back.robot.has_value());
  EXPECT_EQ(back.robot->srdf, cell.robot->srdf);
  EXPECT_EQ(back.robot->home, "neutral");
  EXPECT_TRUE(back.robot->home_deg.empty());
  ASSERT_EQ(back.robot->frames.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.robot->frames[i].name, cell.robot->frames[i].name);
    EXPECT_EQ(back.robot->frames[i].parent, cell.robot->frames[i].parent);
    EXPECT_TRUE(back.robot->frames[i].T_parent_frame.isApprox(cell.robot->frames[i].T_parent_frame, 1e-9));
  }
}

TEST(RobotCells, Ur5sFixedFingersKeepTheCellsGripperBlock) {
  const auto cell = bp::load_cell(kCells / "ur5.yaml");
  EXPECT_DOUBLE_EQ(cell.gripper.geometry.max_opening, 0.055);
  EXPECT_DOUBLE_EQ(cell.gripper.geometry.finger_length, 0.05);
  const auto placement = bp::robot_placement(cell);
  EXPECT_FALSE(placement.gripper.has_value()) << "the URDF's finger boxes are fixed to tool0";
  EXPECT_FALSE(placement.robot.check_collision(placement.q_current).colliding);
}

TEST(RobotCells, ProjectArmsGripperBlockAgreesWithItsUrdf) {
  const auto file = binpick::pipeline::read_cell(kCells / "default.yaml");
  const auto cell = bp::load_cell(kCells / "default.yaml");
  EXPECT_NEAR(cell.gripper.geometry.max_opening, file.gripper.geometry.max_opening, 1e-9);
  EXPECT_NEAR(cell.gripper.geometry.finger_length, file.gripper.geometry.finger_length, 1e-9);
  EXPECT_NEAR(cell.gripper.geometry.finger_width, file.gripper.geometry.finger_width, 1e-9);
  EXPECT_NEAR(cell.gripper.geometry.finger_thickness, file.gripper.geometry.finger_thickness, 1e-9);
  EXPECT_EQ(cell.gripper.finger_joints, file.gripper.finger_joints);
}

TEST(RobotCells, BadRobotInputNamesTheFileAndTheField) {
  const auto load = [](const EditedCell& c) { return [&c] { bp::load_cell(c.path); }; };
  {
    const EditedCell c("default", "max_opening: 0.10", "max_opening: 0.08");
    EXPECT_EQ(error_of(load(c)), (std::pair{c.path.string(), std::string("gripper.max_opening")}));
  }
  {
    const EditedCell c("baxter_left", "xyz: [0, 0, 0.13785], rpy_deg: [0, 0, 90]", "xyz: [0, 0, 0.13785], rpy_deg: [0, 0, 0]");
    EXPECT_EQ(error_of(load(c)), (std::pair{c.path.string(), std::string("robot.tool_link")}));
  }
  {
    const EditedCell c("baxter_left", "xyz: [0, 0, 0.13785]", "xyz: [0, 0, 0.12]");  // 1.8 cm short of the tips
    EXPECT_EQ(error_of(load(c)), (std::pair{c.path.string(), std::string("robot.tool_link")}));
  }
  {
    const EditedCell c("baxter_left", "parent: left_hand_link", "parent: left_paw");
    EXPECT_EQ(error_of(load(c)), (std::pair{c.path.string(), std::string("robot.frames.depth_camera.parent")}));
  }
  {
    const EditedCell c("baxter_left", "home: neutral", "home: folded");
    const auto [source, field] = error_of(load(c));
    EXPECT_NE(source.find("baxter_manipulation.srdf"), std::string::npos) << source;
    EXPECT_EQ(field, "group_state");
  }
  {
    const EditedCell c("baxter_left", "tool_link: tool", "tool_link: tool\n  disabled_collisions: [[left_paw, head]]");
    EXPECT_EQ(error_of(load(c)), (std::pair{c.path.string(), std::string("robot.disabled_collisions[0]")}));
  }
  {
    const EditedCell c("baxter_left", "home: neutral", "home: neutral\n  home_deg: [0]");
    EXPECT_EQ(error_of(load(c)), (std::pair{c.path.string(), std::string("robot.home")}));
  }
  {
    const EditedCell c("ur5", "srdf: ../", "srdf: ../nowhere/");
    EXPECT_EQ(error_of(load(c)), (std::pair{c.path.string(), std::string("robot.srdf")}));
  }
}

TEST(RobotCells, AnSrdfNamingAnUnknownLinkIsItsError) {
  const binpick::test::TempDir dir;
  const auto srdf = dir.path() / "bad.srdf";
  std::ofstream(srdf) << "<robot name='ur5'><disable_collisions link1='base_link' link2='left_paw'/></robot>";
  const EditedCell c("ur5", "srdf: ../third_party/robots/example-robot-data/robots/ur_description/srdf/ur5_gripper.srdf",
                     "srdf: " + srdf.string());
  EXPECT_EQ(error_of([&] { bp::load_cell(c.path); }), (std::pair{srdf.string(), std::string("disable_collisions[0]")}));
}

TEST(RobotCells, AModelRecordsItsGripperAndNamesWhatDiffers) {
  binpick::geometry::GripperGeometry trained, used;
  used.max_opening = 0.0577;
  used.min_opening = 0.016;
  EXPECT_EQ(binpick::planning::gripper_difference(trained, trained), "");
  const std::string difference = binpick::planning::gripper_difference(trained, used);
  EXPECT_NE(difference.find("max_opening 0.100 m trained, 0.058 m here"), std::string::npos) << difference;
  EXPECT_NE(difference.find("min_opening 0.000 m trained, 0.016 m here"), std::string::npos) << difference;
  EXPECT_EQ(difference.find("finger_length"), std::string::npos) << difference;
}
