// The field on a 3-D grid and its exports (`dangerfield field`, the paper's
// Fig. 1): a legacy VTK image for ParaView, and three slices through a point
// as JSON for the pictures. Setup/offline only: allocates and throws.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dangerfield/danger_field.hpp"

namespace dangerfield::io {

/// A regular grid: n[a] points from origin along axis a, `spacing` apart (m).
struct FieldGrid {
  Vec3 origin = Vec3::Zero();
  double spacing = 0.0;
  std::array<int, 3> n{};
  std::vector<float> sdf, ddf;  ///< x fastest, then y, then z (VTK's order), once sampled.
  std::size_t size() const noexcept {
    return static_cast<std::size_t>(n[0]) * static_cast<std::size_t>(n[1]) *
           static_cast<std::size_t>(n[2]);
  }
};

/// The wire model's bounding box, `margin_m` larger on every side:
/// {xmin, xmax, ymin, ymax, zmin, zmax} (m).
std::array<double, 6> link_bounds(const RobotData& data, double margin_m);

/// The grid over `bounds` (xmin, xmax, ...; finite, min < max) at spacing_m
/// (> 0, at most 2000 cells along an axis, 5e7 points in all). Throws Error
/// at "bounds" or "resolution" otherwise.
FieldGrid make_field_grid(const std::array<double, 6>& bounds, double spacing_m);

/// The static and kinetic field at every grid point (DangerField::field_at).
void sample_field(const DangerField& field, const RobotData& data, const VecX& qd, FieldGrid& grid);

/// Writes the grid as legacy VTK structured points with point arrays sdf,
/// ddf, df. Throws std::runtime_error if the file cannot be written.
void write_vtk(const FieldGrid& grid, const std::string& robot_name, const std::string& path);

/// Three slices of DF through `centre` (normals x, y, z) at the grid's
/// points, with the links and their end-point velocities: the input of
/// scripts/plot_field.py.
nlohmann::json field_slices_json(const DangerField& field, const RobotModel& model,
                                 const RobotData& data, const VecX& qd, const FieldGrid& grid,
                                 const Vec3& centre);

}  // namespace dangerfield::io
