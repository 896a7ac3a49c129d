# A UR5 with the box-shaped parallel gripper of example-robot-data's ur5_gripper.urdf (fingers
# 5 cm long and 5.5 cm apart on tool0, fixed in the URDF), its description as published
# (data/third_party/robots/example-robot-data, BSD) with its SRDF. The cell adds a depth camera
# beside the flange and the tool frame between the fingertips; the gripper block gives the
# fingers' dimensions, as the URDF cannot move them. A 40 x 30 x 8 cm bin on a table, the arm
# beside its long side; L-brackets in it unless --object replaces them. The bin is shallower
# than the default cell's: the fingers reach 5 cm below the flange and the wrist is about 9 cm
# across, so in a 15 cm bin the wrist enters it near the walls (of top-down grasps 2 cm above
# the bottom, turned every 30 degrees over the bottom, 18 % are collision-free in a 15 cm bin,
# 77 % in this one).
# Lengths in metres, angles in degrees. Every field is described in README.md.
format_version: 1

table:
  size: [1.2, 0.8, 0.05]                          # length, width, thickness
  pose: {xyz: [0, 0, 0], rpy_deg: [0, 0, 0]}      # centre of the top surface

bin:
  inner_size: [0.40, 0.30, 0.08]                  # inner length, width, wall height
  wall_thickness: 0.01
  pose: {xyz: [0, 0, 0.01], rpy_deg: [0, 0, 0]}   # centre of the inner bottom surface

sensor:
  intrinsics: {width: 640, height: 480, fx: 525.0, fy: 525.0, cx: 319.5, cy: 239.5}
  min_range: 0.3
  max_range: 2.0
  pose: {xyz: [0, 0, 0.56], rpy_deg: [180, 0, 0]}  # the first view: optical z down into the bin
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

gripper:                     # the URDF's fixed finger boxes: 5 mm thick, 2 cm wide, 5 cm long, 5.5 cm apart
  max_opening: 0.055
  finger_length: 0.05
  finger_width: 0.02
  finger_thickness: 0.005

grasp_selection:
  # No grasp model is trained with this gripper: without one, grasps whose fingers sweep no
  # point of another object go first, then the highest (README, "Grasp selection").
  without_model: clear_fingers_first

robot:
  urdf: ../third_party/robots/example-robot-data/robots/ur_description/urdf/ur5_gripper.urdf
  packages: {example-robot-data: ../third_party/robots/example-robot-data}
  srdf: ../third_party/robots/example-robot-data/robots/ur_description/srdf/ur5_gripper.srdf
  pose: {xyz: [0, -0.40, 0], rpy_deg: [0, 0, 90]}  # on the table beside the bin's long side
  frames:
    - {name: depth_camera, parent: tool0, pose: {xyz: [0, 0.07, 0], rpy_deg: [0, 0, 0]}}
    - {name: tool, parent: tool0, pose: {xyz: [0, 0, 0.06], rpy_deg: [0, 0, 0]}}
  sensor_link: depth_camera
  tool_link: tool
  home_deg: [90, -90, 90, -90, -90, 0]   # folded above the table, the tool pointing down
