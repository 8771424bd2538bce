// Triangle meshes from files (STL, OBJ, PLY and the other formats assimp
// reads) and the static obstacles built from them (setup only: allocates,
// throws).
#pragma once

#include <Eigen/Geometry>
#include <filesystem>
#include <string>

#include "dangerfield/obstacle.hpp"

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

// The store and the cell's obstacles live in the core (obstacle.hpp).
using dangerfield::MeshStore;
using dangerfield::StaticObstacles;

/// R = Rz(yaw) Ry(pitch) Rx(roll) from roll, pitch, yaw (rad): fixed axes x,
/// y, z, the URDF convention, used by every file format of the project.
Eigen::Matrix3d rotation_rpy(const Vec3& rpy_rad);

}  // namespace dangerfield::io
