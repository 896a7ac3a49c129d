#pragma once
/// @file
/// Procedural industrial parts for bin-picking: a watertight mesh (rendering, views,
/// metrics) plus the convex primitive decomposition the physics uses. Each part's frame
/// is at the centre of its mesh's bounding box.

#include <string>
#include <vector>

#include "binpick/geometry/primitive.hpp"
#include "binpick/geometry/triangle_mesh.hpp"

namespace binpick::geometry {

/// A generated part: its mesh and its physics decomposition, both in the part frame.
struct Part {
  std::string name;
  TriangleMesh mesh;
  std::vector<Primitive> primitives;
  /// A proper rotation maps the part onto itself (the elbow's ends swap, the bolt and the
  /// cylinder turn about their axis): poses are then compared by ADD-S (DESIGN.md Sec. 6).
  bool symmetric = false;
};

/// A 90-degree-style pipe elbow: a hollow tube swept along an arc, with straight ends.
struct PipeElbowParams {
  double outer_radius = 0.012;     ///< [m]
  double wall_thickness = 0.003;   ///< [m]
  double bend_radius = 0.03;       ///< [m] radius of the centre line's arc
  double bend_angle_deg = 90.0;    ///< [deg]
  double straight_length = 0.015;  ///< [m] straight tube at each end
  int segments = 24;               ///< around the tube
};
Part make_pipe_elbow(const PipeElbowParams& params = {});

/// An L-bracket: an L-shaped profile extruded along its width.
struct LBracketParams {
  double leg_a = 0.06;      ///< [m] long leg length (outer)
  double leg_b = 0.04;      ///< [m] short leg length (outer)
  double thickness = 0.008; ///< [m]
  double width = 0.03;      ///< [m] extrusion depth
};
Part make_l_bracket(const LBracketParams& params = {});

/// A hex bolt: a hexagonal head on a cylindrical shank (thread not modelled).
struct HexBoltParams {
  double head_across_flats = 0.024;  ///< [m]
  double head_height = 0.01;         ///< [m]
  double shank_radius = 0.008;       ///< [m]
  double shank_length = 0.05;        ///< [m]
  int segments = 36;                 ///< around the shank (multiple of 6)
};
Part make_hex_bolt(const HexBoltParams& params = {});

/// A flanged cylinder: a tube with a flange at one end (a bushing or a pipe stub).
struct FlangedCylinderParams {
  double body_radius = 0.015;    ///< [m]
  double body_length = 0.045;    ///< [m] including the flange
  double flange_radius = 0.026;  ///< [m]
  double flange_thickness = 0.006; ///< [m]
  double bore_radius = 0.008;    ///< [m] 0 for a solid part
  int segments = 36;
};
Part make_flanged_cylinder(const FlangedCylinderParams& params = {});

/// Names accepted by make_part(): "pipe_elbow", "l_bracket", "hex_bolt", "flanged_cylinder".
const std::vector<std::string>& part_names();

/// A part by name, with default parameters.
/// @throws InputError for an unknown name
Part make_part(const std::string& name);

}  // namespace binpick::geometry
