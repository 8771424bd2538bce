// The tool's weight on a wrist force sensor, and the person's wrench from a reading.
#include "dangerfield/wrench.hpp"

namespace dangerfield {

Wrench tool_weight(const ToolLoad& load, const Eigen::Matrix3d& R_sensor) noexcept {
  Wrench w;
  w.head<3>() = R_sensor.transpose() * (load.mass_kg * load.gravity);
  w.tail<3>() = load.center_of_gravity.cross(Vec3(w.head<3>()));
  return w;
}

Wrench sensor_offset(const Wrench& at_rest, const ToolLoad& load,
                     const Eigen::Matrix3d& R_sensor) noexcept {
  return at_rest - tool_weight(load, R_sensor);
}

Wrench external_wrench(const Wrench& measured, const Wrench& offset, const ToolLoad& load,
                       const Eigen::Matrix3d& R_sensor, const Vec3& tool_offset) noexcept {
  const Wrench h = measured - offset - tool_weight(load, R_sensor);  // sensor frame, at its origin
  const Vec3 f = h.head<3>();
  Wrench out;
  out.head<3>() = R_sensor * f;
  out.tail<3>() = R_sensor * (Vec3(h.tail<3>()) - tool_offset.cross(f));
  return out;
}

}  // namespace dangerfield
