#pragma once
/// @file
/// The parallel two-finger gripper's geometry, shared by grasp planning, the swept volume and
/// the simulated cell. Tool frame: the origin between the fingertips, z the approach
/// direction, x the closing direction; each finger spans z in [-finger_length, 0].

#include <array>

#include "binpick/geometry/primitive.hpp"
#include "binpick/params.hpp"

namespace binpick::geometry {

struct GripperGeometry {
  double max_opening = 0.10;        ///< [m] finger gap when fully open
  double min_opening = 0.0;         ///< [m] finger gap when fully closed
  double finger_length = 0.07;      ///< [m] along the approach
  double finger_width = 0.02;       ///< [m] across the closing direction
  double finger_thickness = 0.008;  ///< [m] along the closing direction

  /// The two fingers (-x side, +x side) as boxes in the tool frame, open to `opening`.
  std::array<Primitive, 2> fingers(double opening) const;
  /// The palm the fingers slide on: a 2 cm slab behind them, as wide as the open fingers.
  Primitive palm() const;

  /// The lengths (kGripperLengths), min_opening >= 0 and the others > 0.
  static const ParamSchema<GripperGeometry>& schema();
};

/// GripperGeometry's lengths by the names cell and model files give them.
struct GripperLength {
  const char* name;
  double GripperGeometry::*member;
  const char* doc;
};
inline constexpr std::array<GripperLength, 5> kGripperLengths{
    {{"max_opening", &GripperGeometry::max_opening, "[m] finger gap when fully open"},
     {"min_opening", &GripperGeometry::min_opening, "[m] finger gap when fully closed"},
     {"finger_length", &GripperGeometry::finger_length, "[m] a finger along the approach"},
     {"finger_width", &GripperGeometry::finger_width, "[m] a finger across the closing direction"},
     {"finger_thickness", &GripperGeometry::finger_thickness, "[m] a finger along the closing direction"}}};

}  // namespace binpick::geometry
