# binpick cell; lengths in metres, angles in degrees (see README)
format_version: 1
table:
  size: [1.2, 0.8, 0.05]
  pose: {xyz: [0, 0, 0], rpy_deg: [0, -0, 0]}
bin:
  inner_size: [0.4, 0.3, 0.15]
  wall_thickness: 0.01
  pose: {xyz: [0, 0, 0.01], rpy_deg: [0, -0, 0]}
sensor:
  intrinsics:
    width: 640
    height: 480
    fx: 525
    fy: 525
    cx: 319.5
    cy: 239.5
  min_range: 0.3
  max_range: 2
  pose: {xyz: [0, 0, 0.7], rpy_deg: [180, -0, 0]}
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
  mesh: object.stl
  collision_mesh: object_collision.obj
  scale: 1
  symmetric: false
  density: 2700
