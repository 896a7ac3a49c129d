#include "binpick/io/mesh_io.hpp"

#include <cmath>
#include <cstdint>
#include <fstream>

#include <assimp/Importer.hpp>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "binpick/error.hpp"
#include "binpick/io/atomic_file.hpp"

namespace binpick::io {
namespace {

void collect(const aiScene& scene, const aiNode& node, const aiMatrix4x4& parent, double scale,
             const std::string& source, std::vector<geometry::TriangleMesh>& parts) {
  const aiMatrix4x4 transform = parent * node.mTransformation;
  for (unsigned m = 0; m < node.mNumMeshes; ++m) {
    const aiMesh& in = *scene.mMeshes[node.mMeshes[m]];
    geometry::TriangleMesh out;
    out.vertices.reserve(in.mNumVertices);
    for (unsigned v = 0; v < in.mNumVertices; ++v) {
      const aiVector3D p = transform * in.mVertices[v];
      const Vec3 x = scale * Vec3(p.x, p.y, p.z);
      if (!x.allFinite()) throw InputError(source, "vertex " + std::to_string(v), "is not a finite number");
      out.vertices.push_back(x);
    }
    for (unsigned f = 0; f < in.mNumFaces; ++f) {
      const aiFace& face = in.mFaces[f];
      if (face.mNumIndices == 3)
        out.triangles.emplace_back(static_cast<int>(face.mIndices[0]), static_cast<int>(face.mIndices[1]),
                                   static_cast<int>(face.mIndices[2]));
    }
    // A node transform that mirrors (negative determinant) flips the winding.
    if (transform.Determinant() < 0)
      for (auto& t : out.triangles) std::swap(t[1], t[2]);
    if (!out.triangles.empty()) parts.push_back(std::move(out));
  }
  for (unsigned c = 0; c < node.mNumChildren; ++c) collect(scene, *node.mChildren[c], transform, scale, source, parts);
}

}  // namespace

std::vector<geometry::TriangleMesh> load_mesh_parts(const std::filesystem::path& path, double scale,
                                                     const InputLimits& limits) {
  const std::string source = path.string();
  if (!(scale > 0.0) || !std::isfinite(scale))
    throw InputError(source, "scale", "must be a positive finite number, got " + std::to_string(scale));
  if (!std::filesystem::is_regular_file(path)) throw InputError(source, "", "mesh file not found");
  check_file_size(path, limits);
  Assimp::Importer importer;
  // Geometry only: without normals, texture coordinates and colours, JoinIdenticalVertices
  // welds by position, so a closed STL (one normal per face) comes back closed.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_TANGENTS_AND_BITANGENTS |
                                                          aiComponent_COLORS | aiComponent_TEXCOORDS);
  const aiScene* scene = importer.ReadFile(source, aiProcess_RemoveComponent | aiProcess_Triangulate |
                                                       aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr)
    throw InputError(source, "", std::string("cannot read mesh: ") + importer.GetErrorString());
  std::uint64_t triangles = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) triangles += scene->mMeshes[m]->mNumFaces;
  check_count(path, "", triangles, "triangles", limits.max_triangles, "max_triangles");
  std::vector<geometry::TriangleMesh> parts;
  collect(*scene, *scene->mRootNode, aiMatrix4x4(), scale, source, parts);
  if (parts.empty()) throw InputError(source, "", "mesh has no triangles");
  return parts;
}

geometry::TriangleMesh load_mesh(const std::filesystem::path& path, double scale, const InputLimits& limits) {
  geometry::TriangleMesh merged;
  for (const auto& part : load_mesh_parts(path, scale, limits)) merged.append(part);
  return merged;
}

void save_stl(const geometry::TriangleMesh& mesh, const std::filesystem::path& path) {
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw IoError(path.string(), "cannot be opened for writing");
    char header[80] = "binary STL written by binpick, metres";
    out.write(header, sizeof(header));
    const auto count = static_cast<std::uint32_t>(mesh.triangles.size());
    out.write(reinterpret_cast<const char*>(&count), sizeof(count));
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
      float record[12];
      const Vec3 n = mesh.face_normal(i);
      for (int k = 0; k < 3; ++k) record[k] = static_cast<float>(n[k]);
      for (int v = 0; v < 3; ++v)
        for (int k = 0; k < 3; ++k) record[3 + 3 * v + k] = static_cast<float>(mesh.vertices[mesh.triangles[i][v]][k]);
      out.write(reinterpret_cast<const char*>(record), sizeof(record));
      const std::uint16_t attribute = 0;
      out.write(reinterpret_cast<const char*>(&attribute), sizeof(attribute));
    }
    out.close();
    if (!out) throw IoError(path.string(), "write failed");
  });
}

}  // namespace binpick::io
