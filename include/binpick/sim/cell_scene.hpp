#pragma once
/// @file
/// The simulated cell as its sensor sees it and as its physics moves it: the ray-casting
/// scene of the bin, the table and the objects (each tagged with its id), and the physics
/// settings of the cell's gripper.

#include <vector>

#include "binpick/geometry/triangle_mesh.hpp"
#include "binpick/io/cell_config.hpp"
#include "binpick/render/ray_caster.hpp"
#include "binpick/sim/bin_physics.hpp"

namespace binpick::sim {

/// The bin and the table tagged kBackground, each object with its id, committed.
render::RayCaster cell_scene(const io::CellConfig& cell, const geometry::TriangleMesh& mesh, const std::vector<ObjectState>& objects);

/// BinPhysics' settings with the cell's gripper (its geometry, grip force and closing speed).
PhysicsParams physics_params(const io::CellConfig& cell);

}  // namespace binpick::sim
