#include "dangerfield/io/mesh_loader.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>

#include "dangerfield/io/config_error.hpp"

namespace dangerfield::io {

Eigen::Matrix3d rotation_rpy(const Vec3& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

TriangleMesh load_mesh(const std::filesystem::path& file, double scale,
                       const Eigen::Isometry3d& pose) {
  const std::string name = file.string();
  if (!(scale > 0.0) || !std::isfinite(scale))
    throw ConfigError(name, 0, "scale", "expected a finite scale > 0");
  if (!std::filesystem::is_regular_file(file)) throw ConfigError(name, 0, "", "no such mesh file");
  Assimp::Importer importer;
  // Polygons into triangles; node transforms baked into the vertices; no
  // clean-up that could drop or move a face.
  const aiScene* scene =
      importer.ReadFile(name, aiProcess_Triangulate | aiProcess_PreTransformVertices |
                                  aiProcess_ValidateDataStructure);
  if (scene == nullptr)
    throw ConfigError(name, 0, "",
                      std::string("cannot read the mesh: ") + importer.GetErrorString());
  std::vector<Triangle> triangles;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const auto vertex = [&](unsigned i) {
      const aiVector3D& v = mesh->mVertices[i];
      return Vec3(pose * (scale * Vec3(v.x, v.y, v.z)));
    };
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3)
        throw ConfigError(name, 0, "mesh " + std::to_string(m) + " face " + std::to_string(f),
                          "expected a triangle (or polygon), got a face of " +
                              std::to_string(face.mNumIndices) +
                              " vertices (points and lines are not obstacles)");
      triangles.push_back(
          {vertex(face.mIndices[0]), vertex(face.mIndices[1]), vertex(face.mIndices[2])});
    }
  }
  if (triangles.empty()) throw ConfigError(name, 0, "", "expected at least one triangle");
  try {
    return TriangleMesh(std::move(triangles));
  } catch (const Error& e) {
    throw ConfigError(name, 0, e.key(), e.expected());
  }
}

}  // namespace dangerfield::io
