#include "binpick/sim/cell_scene.hpp"

namespace binpick::sim {

render::RayCaster cell_scene(const io::CellConfig& cell, const geometry::TriangleMesh& mesh, const std::vector<ObjectState>& objects) {
  render::RayCaster scene;
  scene.add(cell.bin.mesh(), Pose::Identity(), kBackground);
  scene.add(cell.table.mesh(), Pose::Identity(), kBackground);
  for (const auto& o : objects) scene.add(mesh, o.T_world_object, o.id);
  scene.commit();
  return scene;
}

PhysicsParams physics_params(const io::CellConfig& cell) {
  PhysicsParams p;
  static_cast<geometry::GripperGeometry&>(p.gripper) = cell.gripper.geometry;
  p.gripper.grip_force = cell.gripper.grip_force;
  p.gripper.closing_speed = cell.gripper.closing_speed;
  return p;
}

}  // namespace binpick::sim
