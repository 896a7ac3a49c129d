#pragma once
/// @file
/// Mesh files (STL, OBJ, PLY, DAE and the other formats assimp reads).

#include <filesystem>
#include <vector>

#include "binpick/geometry/triangle_mesh.hpp"
#include "binpick/io/input_limits.hpp"

namespace binpick::io {

/// Loads every mesh in a file, node transforms applied, merged into one, scaled by
/// `scale` (e.g. 0.001 for a file in millimetres) so that the result is in metres.
/// @throws InputError for a missing, unreadable or empty file, a non-finite vertex, a bad scale,
///         a file or a triangle count over `limits`
geometry::TriangleMesh load_mesh(const std::filesystem::path& path, double scale = 1.0, const InputLimits& limits = {});

/// Like load_mesh(), but one TriangleMesh per mesh in the file (e.g. the convex parts of a
/// V-HACD decomposition stored as several objects of one OBJ file).
std::vector<geometry::TriangleMesh> load_mesh_parts(const std::filesystem::path& path, double scale = 1.0,
                                                     const InputLimits& limits = {});

/// Writes a binary STL (atomically: temporary file, then rename).
void save_stl(const geometry::TriangleMesh& mesh, const std::filesystem::path& path);

}  // namespace binpick::io
