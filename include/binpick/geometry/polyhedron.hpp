#pragma once
/// @file
/// Regular polyhedra (ViewPlanner candidate directions, paper Sec. 3) and the icosphere
/// whose level-1 vertices are the 42 partial-view directions of the ViewDatabase.

#include <vector>

#include "binpick/geometry/triangle_mesh.hpp"

namespace binpick::geometry {

/// Unit outward face normals of the regular polyhedron with `num_faces` faces.
/// @param num_faces 4 (tetrahedron), 6 (cube), 8 (octahedron), 12 (dodecahedron) or 20 (icosahedron)
/// @return num_faces unit vectors that sum to zero
/// @throws InputError for any other face count
std::vector<Vec3> regular_polyhedron_face_normals(int num_faces);

/// Icosphere on the unit sphere: an icosahedron whose faces are split in four `level` times.
/// Vertex counts are 12, 42, 162, ... (10 * 4^level + 2).
/// @throws InputError when level is negative or above 6
TriangleMesh icosphere(int level);

}  // namespace binpick::geometry
