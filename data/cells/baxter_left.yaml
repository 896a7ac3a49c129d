# Baxter's left arm with its electric parallel gripper (narrow extended fingers, 1.6-5.8 cm),
# its description as Rethink Robotics published it (data/third_party/robots/example-robot-data,
# BSD): two arms, a head, a mimic finger joint, and an SRDF. The cell adds only two frames: a
# depth camera on the left hand and the tool frame between the fingertips. A 40 x 30 x 15 cm
# bin on a table in front of the robot; L-brackets in it unless --object replaces them.
# Lengths in metres, angles in degrees. Every field is described in README.md.
format_version: 1

table:
  size: [0.8, 0.8, 0.05]                          # length, width, thickness
  pose: {xyz: [0, 0, 0], rpy_deg: [0, 0, 0]}      # centre of the top surface

bin:
  inner_size: [0.40, 0.30, 0.15]                  # inner length, width, wall height
  wall_thickness: 0.01
  pose: {xyz: [0, 0, 0.01], rpy_deg: [0, 0, 0]}   # centre of the inner bottom surface

sensor:
  intrinsics: {width: 640, height: 480, fx: 525.0, fy: 525.0, cx: 319.5, cy: 239.5}
  min_range: 0.3
  max_range: 2.0
  pose: {xyz: [0, 0, 0.70], rpy_deg: [180, 0, 0]}  # the first view: optical z down into the bin
  noise:
    enabled: true
    axial_a: 0.0012
    axial_b: 0.0019
    axial_z0: 0.4
    lateral_px: 0.5
    disparity_step_px: 0.125
    baseline: 0.075
    projector_shadow: true

object:
  part: l_bracket
  density: 2700

grasp_selection:
  # No grasp model is trained with this gripper: without one, grasps whose fingers sweep no
  # point of another object go first, then the highest (README, "Grasp selection").
  without_model: clear_fingers_first

robot:
  urdf: ../third_party/robots/example-robot-data/robots/baxter_description/urdf/baxter.urdf
  packages: {example-robot-data: ../third_party/robots/example-robot-data}
  srdf: ../third_party/robots/example-robot-data/robots/baxter_description/srdf/baxter_manipulation.srdf
  pose: {xyz: [-0.60, -0.25, 0.25], rpy_deg: [0, 0, 0]}  # the base (torso) facing the bin, the left shoulder over its middle
  frames:
    - {name: depth_camera, parent: left_hand_link, pose: {xyz: [0.09, 0, 0.03], rpy_deg: [0, 0, 0]}}
    - {name: tool, parent: left_gripper_base_link, pose: {xyz: [0, 0, 0.13785], rpy_deg: [0, 0, 90]}}
  sensor_link: depth_camera
  tool_link: tool
  home: neutral
