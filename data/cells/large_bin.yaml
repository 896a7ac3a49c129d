# A large cell for bigger objects (YCB): a 60 x 45 x 25 cm bin, the Kinect-like sensor 1.0 m
# above the bin bottom looking straight down; flanged cylinders unless --object replaces them.
# Lengths in metres, angles in degrees. Every field is described in README.md.
format_version: 1

table:
  size: [1.4, 1.0, 0.05]                          # length, width, thickness
  pose: {xyz: [0, 0, 0], rpy_deg: [0, 0, 0]}      # centre of the top surface

bin:
  inner_size: [0.60, 0.45, 0.25]                  # inner length, width, wall height
  wall_thickness: 0.01
  pose: {xyz: [0, 0, 0.01], rpy_deg: [0, 0, 0]}   # centre of the inner bottom surface

sensor:
  intrinsics: {width: 640, height: 480, fx: 525.0, fy: 525.0, cx: 319.5, cy: 239.5}
  min_range: 0.3
  max_range: 2.0
  pose: {xyz: [0, 0, 1.01], rpy_deg: [180, 0, 0]}  # T_world_camera: optical z down into the bin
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
  part: flanged_cylinder
  symmetric: true
  density: 1000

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
