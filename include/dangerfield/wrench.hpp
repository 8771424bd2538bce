// Wrenches at a wrist force/torque sensor: the tool's weight as the sensor
// measures it, the sensor's own offset, and the person's wrench at the tool
// point. The same for any sensor; the Net F/T driver delivers the readings.
#pragma once

#include <Eigen/Core>

#include "dangerfield/geometry.hpp"

namespace dangerfield {

/// [force (N); torque (N m)].
using Wrench = Eigen::Matrix<double, 6, 1>;

/// The tool hanging on the sensor: its mass and centre of gravity (sensor
/// frame), and the base-frame gravity vector.
struct ToolLoad {
  double mass_kg = 0.0;
  Vec3 center_of_gravity = Vec3::Zero();  ///< (m), sensor frame.
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);   ///< (m/s^2), base frame.
};

/// The tool's weight as the sensor measures it (sensor frame, moment about
/// the sensor origin) with the sensor at orientation R_sensor (base frame).
/// Real-time safe.
Wrench tool_weight(const ToolLoad& load, const Eigen::Matrix3d& R_sensor) noexcept;

/// The sensor's own offset, to subtract from every reading: a reading taken
/// with the tool at rest and nobody touching it, minus the tool's weight at
/// that orientation. Real-time safe.
Wrench sensor_offset(const Wrench& at_rest, const ToolLoad& load,
                     const Eigen::Matrix3d& R_sensor) noexcept;

/// The person's wrench at the tool point in the base frame: the reading minus
/// the offset and the tool's weight, rotated into the base frame, its moment
/// moved from the sensor origin to the tool point (tool_offset, sensor frame,
/// m). Real-time safe.
Wrench external_wrench(const Wrench& measured, const Wrench& offset, const ToolLoad& load,
                       const Eigen::Matrix3d& R_sensor, const Vec3& tool_offset) noexcept;

}  // namespace dangerfield
