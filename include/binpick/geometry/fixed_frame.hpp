#pragma once
/// @file
/// A named frame fixed to another one: what a cell adds to a URDF (a camera's optical frame,
/// a tool frame the vendor's file lacks).

#include <string>

#include "binpick/types.hpp"

namespace binpick::geometry {

struct FixedFrame {
  std::string name;
  std::string parent;                     ///< the frame it is fixed to (a link of the URDF)
  Pose T_parent_frame = Pose::Identity();
};

}  // namespace binpick::geometry
