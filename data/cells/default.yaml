# The default binpick cell: a 40 x 30 x 15 cm bin on a table, a Kinect-like sensor 0.69 m
# above the bin bottom looking straight down, L-brackets in the bin.
# Lengths in metres, angles in degrees. Every field is described in README.md.
format_version: 1

table:
  size: [1.2, 0.8, 0.05]                          # length, width, thickness
  pose: {xyz: [0, 0, 0], rpy_deg: [0, 0, 0]}      # centre of the top surface

bin:
  inner_size: [0.40, 0.30, 0.15]                  # inner length, width, wall height
  wall_thickness: 0.01
  pose: {xyz: [0, 0, 0.01], rpy_deg: [0, 0, 0]}   # centre of the inner bottom surface

sensor:
  intrinsics: {width: 640, height: 480, fx: 525.0, fy: 525.0, cx: 319.5, cy: 239.5}
  min_range: 0.3
  max_range: 2.0
  pose: {xyz: [0, 0, 0.70], rpy_deg: [180, 0, 0]}  # T_world_camera: optical z down into the bin
  noise:
    enabled: true
    axial_a: 0.0012          # sigma_z(z) = axial_a + axial_b (z - axial_z0)^2
    axial_b: 0.0019
    axial_z0: 0.4
    lateral_px: 0.5
    disparity_step_px: 0.125
    baseline: 0.075
    projector_shadow: true

object:
  part: l_bracket
  symmetric: false
  density: 2700              # aluminium
  # grasps: [{position: [x, y, z], approach: [x, y, z], closing: [x, y, z], opening: m}, ...]
  #   in the object frame (tool origin between the fingertips); without it, antipodal grasps
  #   are generated from the mesh.

gripper:                     # optional block; the values shown are the defaults
  max_opening: 0.10          # finger gap fully open
  finger_length: 0.07
  finger_width: 0.02
  finger_thickness: 0.008
  grip_force: 25             # [N] per finger (simulated trials)
  closing_speed: 0.1         # [m/s] per finger, unloaded (simulated trials)
  finger_joints: [left_finger_joint, right_finger_joint]   # the URDF's finger joints (default: those below tool_link)

grasp_selection:             # optional block; the values shown are the defaults
  without_model: highest     # ranking without a model: the highest object first (the paper's baseline), or clear_fingers_first
  min_probability: 0.5       # grasps the discriminator predicts below this are not taken
  max_approach_deg: 75       # (default 60) approaches further than this from straight down are not tried
  weight_probability: 1.0    # index = sum of weight x term (README: "Grasp selection")
  weight_height: 0.5
  weight_verticality: 0.3
  weight_clearance: 0.2

recognition:                 # optional block; the values shown are the defaults
  segmenter: region_growing  # Euclidean clusters split by normals where they exceed one object, or euclidean (the paper's)
  hypotheses: cvfh+ppf      # pose hypotheses: CVFH + CRH per segment (cvfh, the paper's), point-pair features over the bin (ppf), or both
  # voxel_size: 0.002        # segmentation downsampling; unset: from the object's size
  # cluster_tolerance: 0.006  # Euclidean clustering distance; unset: 3 voxels
  keep_flat_parts: true      # parts thinner than the bottom's noise band (needs a planar bottom)
  min_inlier_ratio: 0.7      # a detection needs this fraction of its segment explained
  merge_min_distance: 0.006  # incremental steps, Algorithm 1: a current point this close to a previous one is 'near'
  merge_threshold: 0.2       # a previous segment with far/near below this is unchanged and merged
  reuse_fraction: 0.8        # a segment with this fraction of points on a previous pose reuses it

robot:                       # optional: the arm that carries the sensor (view planning)
  urdf: ../robots/binpick_arm.urdf
  packages: {}               # package:// name -> folder, relative to this file
  pose: {xyz: [0, -0.40, 0], rpy_deg: [0, 0, 90]}  # T_world_base: on the table beside the bin's long side
  sensor_link: camera_link   # the depth camera's optical frame (z forward, x right, y down)
  tool_link: tool_link       # the gripper's tool frame
  home_deg: [0, 5, 65, 0, 110, 0, 0, 0]   # start configuration (degrees; metres for the prismatic fingers: 0 = open)
  disabled_collisions: []    # [[link, link], ...] never checked (an SRDF's disable_collisions)

view_planning:               # optional block; the values shown are the defaults
  faces: 20                  # regular polyhedron: 4, 6, 8, 12 or 20 faces
  distances: [0.55, 0.65, 0.75]   # sensor distances from the bin bottom's centre
  rolls_deg: [0]             # extra camera rolls about the optical axis
  neighbours: 0              # extra directions tilted around each face normal
  neighbour_deg: 12          # their tilt
  min_object_share: 0        # later views see at least this share of the recognized objects the best view for it sees
  switch_gain: 0.2           # a later view leaves the sensor pose only if predicted to reveal more than (1 + switch_gain) x
  switch_cells: 5            #   its occluded cells + switch_cells
  min_height: 0.05           # candidates must be this far above the bin bottom
  occupancy_resolution: 0.01 # OccupancyMap cell size
