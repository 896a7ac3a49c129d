// The parts zoo's registry: each family's nominal part and its seeded dimension draws.
#include "binpick/geometry/industrial_parts.hpp"

#include <functional>
#include <map>

#include "binpick/error.hpp"
#include "part_builders.hpp"

namespace binpick::geometry {
namespace {

using detail::Rng;

// A family: its part from dimensions drawn by `rng`, or nominal when there is none. The ranges
// are those of common catalogue parts (metric fasteners by their nominal diameter d, profiles
// and plates of sheet metal and extrusions) sized for a gripper opening of 10 cm.
using Maker = std::function<Part(Rng*)>;

template <typename Params>
Maker family(Part (*make)(const Params&), void (*draw)(Params&, Rng&)) {
  return [make, draw](Rng* rng) {
    Params p;
    if (rng) draw(p, *rng);
    return make(p);
  };
}

// Each family's parameters drawn for a random part of it (sizes in metres).
void draw_pipe_elbow(PipeElbowParams& p, Rng& r) {
  p.outer_radius = r.uniform(0.008, 0.016);
  p.wall_thickness = p.outer_radius * r.uniform(0.12, 0.25);
  p.bend_radius = p.outer_radius * r.uniform(1.5, 2.5);
  p.bend_angle_deg = r.uniform(45.0, 90.0);
  p.straight_length = r.uniform(0.005, 0.02);
}

void draw_l_bracket(LBracketParams& p, Rng& r) {
  p.leg_a = r.uniform(0.04, 0.08);
  p.leg_b = p.leg_a * r.uniform(0.5, 1.0);
  p.thickness = r.uniform(0.003, 0.008);
  p.width = r.uniform(0.02, 0.04);
}

void draw_hex_bolt(HexBoltParams& p, Rng& r) {
  const double d = r.uniform(0.006, 0.014);
  p.shank_radius = d / 2;
  p.head_across_flats = 1.6 * d;
  p.head_height = 0.65 * d;
  p.shank_length = d * r.uniform(2.5, 6.0);
}

void draw_flanged_cylinder(FlangedCylinderParams& p, Rng& r) {
  p.body_radius = r.uniform(0.010, 0.020);
  p.flange_radius = p.body_radius * r.uniform(1.3, 1.8);
  p.flange_thickness = r.uniform(0.003, 0.008);
  p.body_length = r.uniform(0.025, 0.06);
  p.bore_radius = p.body_radius * r.uniform(0.3, 0.7);
}

void draw_u_channel(UChannelParams& p, Rng& r) {
  p.width = r.uniform(0.025, 0.05);
  p.height = p.width * r.uniform(0.4, 0.8);
  p.thickness = r.uniform(0.0015, 0.004);
  p.length = r.uniform(0.04, 0.10);
}

void draw_t_profile(TProfileParams& p, Rng& r) {
  p.width = r.uniform(0.025, 0.05);
  p.height = p.width * r.uniform(0.6, 1.0);
  p.thickness = r.uniform(0.0025, 0.005);
  p.length = r.uniform(0.04, 0.10);
}

void draw_i_beam(IBeamParams& p, Rng& r) {
  p.width = r.uniform(0.02, 0.04);
  p.height = p.width * r.uniform(1.0, 1.6);
  p.flange_thickness = r.uniform(0.0025, 0.005);
  p.web_thickness = r.uniform(0.002, 0.004);
  p.length = r.uniform(0.04, 0.10);
}

void draw_z_bracket(ZBracketParams& p, Rng& r) {
  p.flange = r.uniform(0.015, 0.035);
  p.height = r.uniform(0.025, 0.05);
  p.thickness = r.uniform(0.002, 0.004);
  p.width = r.uniform(0.02, 0.04);
}

void draw_plate_with_holes(PlateWithHolesParams& p, Rng& r) {
  p.length = r.uniform(0.05, 0.10);
  p.width = r.uniform(0.025, 0.05);
  p.thickness = r.uniform(0.002, 0.005);
  p.holes = r.integer(1, 3);
  while (p.holes > 1 && p.length / p.holes < 0.6 * p.width) --p.holes;
  p.hole_radius = std::min(p.length / p.holes, p.width) * r.uniform(0.2, 0.32);
}

void draw_bolt_flange(BoltFlangeParams& p, Rng& r) {
  p.outer_radius = r.uniform(0.025, 0.05);
  p.bore_radius = p.outer_radius * r.uniform(0.25, 0.45);
  p.thickness = r.uniform(0.004, 0.01);
  p.bolt_holes = r.integer(4, 8);
  const double rc = 0.5 * (p.outer_radius + p.bore_radius);
  const double room = std::min(0.5 * (p.outer_radius - p.bore_radius), rc * std::sin(detail::kPi / p.bolt_holes));
  p.bolt_hole_radius = room * r.uniform(0.25, 0.4);
}

void draw_spur_gear(SpurGearParams& p, Rng& r) {
  p.teeth = r.integer(12, 30);
  p.module = r.uniform(0.0015, std::min(0.003, 0.07 / p.teeth));
  p.face_width = r.uniform(0.006, 0.015);
  p.bore_radius = (p.module * p.teeth / 2 - 1.25 * p.module) * r.uniform(0.3, 0.5);
}

void draw_washer(WasherParams& p, Rng& r) {
  p.inner_radius = r.uniform(0.003, 0.010);
  p.outer_radius = p.inner_radius * r.uniform(1.7, 2.2);
  p.thickness = r.uniform(0.0012, 0.004);
}

void draw_hex_nut(HexNutParams& p, Rng& r) {
  const double d = r.uniform(0.006, 0.020);
  p.across_flats = 1.6 * d;
  p.height = 0.8 * d;
  p.bore_radius = 0.42 * d;
}

void draw_cap_screw(CapScrewParams& p, Rng& r) {
  const double d = r.uniform(0.004, 0.012);
  p.shank_radius = d / 2;
  p.shank_length = d * r.uniform(2.5, 6.0);
  p.head_radius = 0.75 * d;
  p.head_height = d;
  p.socket_across_flats = 0.8 * d;
  p.socket_depth = 0.5 * d;
}

void draw_stepped_shaft(SteppedShaftParams& p, Rng& r) {
  p.radius = r.uniform(0.003, 0.008);
  p.collar_radius = p.radius * r.uniform(1.3, 1.8);
  p.length = r.uniform(0.02, 0.06);
  p.collar_length = r.uniform(0.008, 0.025);
  p.chamfer = 0.12 * p.radius;
}

void draw_cup(CupParams& p, Rng& r) {
  p.radius = r.uniform(0.02, 0.04);
  p.height = r.uniform(0.03, 0.08);
  p.wall_thickness = r.uniform(0.0015, 0.003);
  p.bottom_thickness = r.uniform(0.002, 0.004);
}

const std::vector<std::pair<std::string, Maker>>& families() {
  static const std::vector<std::pair<std::string, Maker>> all{
      {"pipe_elbow", family(make_pipe_elbow, draw_pipe_elbow)},
      {"l_bracket", family(make_l_bracket, draw_l_bracket)},
      {"hex_bolt", family(make_hex_bolt, draw_hex_bolt)},
      {"flanged_cylinder", family(make_flanged_cylinder, draw_flanged_cylinder)},
      {"u_channel", family(make_u_channel, draw_u_channel)},
      {"t_profile", family(make_t_profile, draw_t_profile)},
      {"i_beam", family(make_i_beam, draw_i_beam)},
      {"z_bracket", family(make_z_bracket, draw_z_bracket)},
      {"plate_with_holes", family(make_plate_with_holes, draw_plate_with_holes)},
      {"bolt_flange", family(make_bolt_flange, draw_bolt_flange)},
      {"spur_gear", family(make_spur_gear, draw_spur_gear)},
      {"washer", family(make_washer, draw_washer)},
      {"hex_nut", family(make_hex_nut, draw_hex_nut)},
      {"cap_screw", family(make_cap_screw, draw_cap_screw)},
      {"stepped_shaft", family(make_stepped_shaft, draw_stepped_shaft)},
      {"cup", family(make_cup, draw_cup)}};
  return all;
}

}  // namespace

const std::vector<std::string>& part_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const auto& [name, make] : families()) n.push_back(name);
    return n;
  }();
  return names;
}

Part make_part(const std::string& name, std::optional<std::uint64_t> seed) {
  for (const auto& [family_name, make] : families()) {
    if (family_name != name) continue;
    if (!seed) return make(nullptr);
    Rng rng = detail::part_rng(name, *seed);
    return make(&rng);
  }
  std::string known;
  for (const auto& n : part_names()) known += (known.empty() ? "" : ", ") + n;
  throw InputError("parameter", "part", "unknown part '" + name + "' (known: " + known + ")");
}

}  // namespace binpick::geometry
