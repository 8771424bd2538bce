// Triangle meshes from files (STL, OBJ, PLY and the other formats assimp
// reads) and the static obstacles built from them (setup only: allocates,
// throws).
#pragma once

#include <Eigen/Geometry>
#include <deque>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/mesh.hpp"

namespace dangerfield::io {

/// Every triangle of every mesh in the file (node transforms applied), scaled
/// by `scale` (> 0; 0.001 for a file in millimetres) and then placed by
/// `pose` in the robot's base frame. Throws ConfigError(file, 0, "", what)
/// for an unreadable file, no triangles, or faces that are not triangles
/// (points, lines: the file is rejected rather than partly used). assimp
/// holds vertices in single precision: coordinates are exact to about 1e-7
/// of their magnitude in the file's units (0.1 um at 1 m).
TriangleMesh load_mesh(const std::filesystem::path& file, double scale,
                       const Eigen::Isometry3d& pose);

/// Owns the meshes that MeshRef obstacles point to: addresses stay valid for
/// the store's lifetime (a deque never moves its elements).
class MeshStore {
 public:
  const TriangleMesh& add(TriangleMesh mesh) { return meshes_.emplace_back(std::move(mesh)); }
  std::size_t size() const noexcept { return meshes_.size(); }

 private:
  std::deque<TriangleMesh> meshes_;
};

/// The cell's fixed obstacles (base frame), their names, and the meshes the
/// MeshRefs among them point to (shared: copies stay valid).
struct StaticObstacles {
  std::vector<Obstacle> obstacles;
  std::vector<std::string> names;
  std::shared_ptr<MeshStore> meshes = std::make_shared<MeshStore>();
};

/// R = Rz(yaw) Ry(pitch) Rx(roll) from roll, pitch, yaw (rad): fixed axes x,
/// y, z, the URDF convention, used by every file format of the project.
Eigen::Matrix3d rotation_rpy(const Vec3& rpy_rad);

}  // namespace dangerfield::io
