#pragma once
/// @file
/// The parts zoo: procedural industrial parts for bin-picking, each a watertight mesh
/// (rendering, views, metrics) plus the convex decomposition the physics uses, with its
/// dimensions either nominal (the Params defaults) or drawn from a seed within realistic
/// ranges. Each part's frame is at the centre of its mesh's bounding box. Builders throw
/// InputError naming the parameter when dimensions are degenerate.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "binpick/geometry/primitive.hpp"
#include "binpick/geometry/triangle_mesh.hpp"

namespace binpick::geometry {

/// A generated part: its mesh and its physics decomposition, both in the part frame.
struct Part {
  std::string name;
  TriangleMesh mesh;
  std::vector<Primitive> primitives;
  std::vector<std::pair<std::string, double>> dimensions;  ///< [m] the parameters it was built from
};

// ---- Tubes and revolved parts -------------------------------------------------------------

/// A pipe elbow: a hollow tube swept along an arc, with straight ends.
struct PipeElbowParams {
  double outer_radius = 0.012;     ///< [m]
  double wall_thickness = 0.003;   ///< [m]
  double bend_radius = 0.03;       ///< [m] radius of the centre line's arc
  double bend_angle_deg = 90.0;    ///< [deg]
  double straight_length = 0.015;  ///< [m] straight tube at each end
  int segments = 24;               ///< around the tube
};
Part make_pipe_elbow(const PipeElbowParams& params = {});

/// A hex bolt: a hexagonal head on a cylindrical shank (thread not modelled).
struct HexBoltParams {
  double head_across_flats = 0.024;  ///< [m]
  double head_height = 0.01;         ///< [m]
  double shank_radius = 0.008;       ///< [m]
  double shank_length = 0.05;        ///< [m]
  int segments = 36;                 ///< around the shank (multiple of 6)
};
Part make_hex_bolt(const HexBoltParams& params = {});

/// A socket head cap screw: a cylindrical head with a hexagonal socket on a shank.
struct CapScrewParams {
  double shank_radius = 0.004;      ///< [m]
  double shank_length = 0.03;       ///< [m]
  double head_radius = 0.0065;      ///< [m]
  double head_height = 0.008;       ///< [m]
  double socket_across_flats = 0.006; ///< [m]
  double socket_depth = 0.004;      ///< [m]
  int segments = 36;                ///< multiple of 6
};
Part make_cap_screw(const CapScrewParams& params = {});

/// A flanged cylinder: a tube with a flange at one end (a bushing or a pipe stub).
struct FlangedCylinderParams {
  double body_radius = 0.015;      ///< [m]
  double body_length = 0.045;      ///< [m] including the flange
  double flange_radius = 0.026;    ///< [m]
  double flange_thickness = 0.006; ///< [m]
  double bore_radius = 0.008;      ///< [m] 0 for a solid part
  int segments = 36;
};
Part make_flanged_cylinder(const FlangedCylinderParams& params = {});

/// A stepped shaft (pins and shafts): two coaxial cylinders with chamfered ends.
struct SteppedShaftParams {
  double radius = 0.006;         ///< [m] the thinner step
  double length = 0.03;          ///< [m] of the thinner step
  double collar_radius = 0.009;  ///< [m] the thicker step
  double collar_length = 0.015;  ///< [m]
  double chamfer = 0.001;        ///< [m] at both ends
  int segments = 36;
};
Part make_stepped_shaft(const SteppedShaftParams& params = {});

/// A thin-walled cup (cups, caps, cans): a revolved shell with a bottom, open at the top.
struct CupParams {
  double radius = 0.03;           ///< [m] outer
  double height = 0.06;           ///< [m] outer
  double wall_thickness = 0.002;  ///< [m]
  double bottom_thickness = 0.003; ///< [m]
  int segments = 48;
};
Part make_cup(const CupParams& params = {});

/// A plain washer (washers and rings).
struct WasherParams {
  double outer_radius = 0.012;  ///< [m]
  double inner_radius = 0.0065; ///< [m]
  double thickness = 0.0025;    ///< [m]
  int segments = 48;
};
Part make_washer(const WasherParams& params = {});

/// A hex nut: a hexagonal prism with a bore (thread not modelled).
struct HexNutParams {
  double across_flats = 0.017;  ///< [m]
  double height = 0.008;        ///< [m]
  double bore_radius = 0.0052;  ///< [m]
  int segments = 36;            ///< around the bore
};
Part make_hex_nut(const HexNutParams& params = {});

// ---- Extruded profiles, plates, brackets ---------------------------------------------------

/// An L-bracket (angle profile): an L-shaped profile extruded along its width.
struct LBracketParams {
  double leg_a = 0.06;       ///< [m] long leg length (outer)
  double leg_b = 0.04;       ///< [m] short leg length (outer)
  double thickness = 0.008;  ///< [m]
  double width = 0.03;       ///< [m] extrusion depth
};
Part make_l_bracket(const LBracketParams& params = {});

/// A U (C) channel: base and two flanges, extruded along its length.
struct UChannelParams {
  double width = 0.04;      ///< [m] outer, across the flanges
  double height = 0.02;     ///< [m] outer, flange height
  double thickness = 0.003; ///< [m]
  double length = 0.07;     ///< [m]
};
Part make_u_channel(const UChannelParams& params = {});

/// A T profile: a flange on a stem, extruded along its length.
struct TProfileParams {
  double width = 0.04;      ///< [m] flange width
  double height = 0.03;     ///< [m] overall
  double thickness = 0.004; ///< [m] flange and stem
  double length = 0.07;     ///< [m]
};
Part make_t_profile(const TProfileParams& params = {});

/// An I (H) beam: two flanges joined by a web, extruded along its length.
struct IBeamParams {
  double width = 0.03;             ///< [m] flange width
  double height = 0.04;            ///< [m] overall
  double flange_thickness = 0.004; ///< [m]
  double web_thickness = 0.003;    ///< [m]
  double length = 0.07;            ///< [m]
};
Part make_i_beam(const IBeamParams& params = {});

/// A Z bracket: two flanges pointing apart from a web, extruded along its width.
struct ZBracketParams {
  double flange = 0.025;    ///< [m] each flange, outer
  double height = 0.035;    ///< [m] overall
  double thickness = 0.003; ///< [m]
  double width = 0.03;      ///< [m] extrusion depth
};
Part make_z_bracket(const ZBracketParams& params = {});

/// A flat plate with a row of round holes.
struct PlateWithHolesParams {
  double length = 0.08;      ///< [m]
  double width = 0.04;       ///< [m]
  double thickness = 0.004;  ///< [m]
  int holes = 2;             ///< along the length, evenly spaced
  double hole_radius = 0.005; ///< [m]
  int segments = 24;         ///< around each hole
};
Part make_plate_with_holes(const PlateWithHolesParams& params = {});

/// A flat flange: a disc with a central bore and a circle of bolt holes.
struct BoltFlangeParams {
  double outer_radius = 0.04;   ///< [m]
  double bore_radius = 0.015;   ///< [m]
  double thickness = 0.006;     ///< [m]
  int bolt_holes = 4;           ///< 4 to 8
  double bolt_hole_radius = 0.004; ///< [m] on the circle midway between bore and rim
  int segments = 16;            ///< around each hole, per sector of the rim and the bore
};
Part make_bolt_flange(const BoltFlangeParams& params = {});

/// A spur gear with trapezoidal teeth and a bore (gears and sprockets).
struct SpurGearParams {
  int teeth = 18;
  double module = 0.002;      ///< [m] pitch diameter / teeth
  double face_width = 0.01;   ///< [m]
  double bore_radius = 0.005; ///< [m]
};
Part make_spur_gear(const SpurGearParams& params = {});

// ---- The zoo ---------------------------------------------------------------------------------

/// The part families, in a fixed order: the four bundled parts first ("pipe_elbow",
/// "l_bracket", "hex_bolt", "flanged_cylinder"), then the rest of the zoo.
const std::vector<std::string>& part_names();

/// A part by family name: the nominal dimensions (the Params defaults) without a seed,
/// otherwise dimensions drawn from `seed` within the family's realistic ranges (documented in
/// docs/command_line.md, "Parts zoo"); the same seed gives the same part on every platform.
/// @throws InputError for an unknown name
Part make_part(const std::string& name, std::optional<std::uint64_t> seed = std::nullopt);

}  // namespace binpick::geometry
