// The path controllers' motion (`ssm`, `zone_stop`; docs/ssm.md): a straight
// line in joint space from where the move began to the waypoint, q(s) =
// from + s u, |u| = 1, followed at a speed scaled each cycle by sigma in
// [0, 1] without ever leaving the line.
#pragma once

#include <span>

#include "dangerfield/obstacle.hpp"

namespace dangerfield {

/// The path acceleration (rad/s^2 along the line) of one step of h seconds
/// at arc length s in [0, length] with path speed sdot: towards sigma times
/// the nominal speed, within +-accel. Followed from rest, the line's end is
/// reached and never passed. speed, accel, h > 0; sigma in [0, 1]. Real-time safe.
double path_acceleration(double s, double sdot, double length, double speed, double accel,
                         double sigma, double h) noexcept;
/// The same with the nominal speed at s already known (nominal_path_speed()),
/// as a controller that also scales that speed has it. Real-time safe.
double path_acceleration_at(double nominal, double sdot, double accel, double sigma,
                            double h) noexcept;

/// The nominal path speed at s: `speed`, or less where the step and the
/// braking after it at `accel` (step by step, semi-implicit Euler) would
/// pass `length`. Real-time safe.
double nominal_path_speed(double s, double length, double speed, double accel, double h) noexcept;

/// A laser scanner's zones about the robot's base (controller `zone_stop`):
/// a person nearer than warning_radius_m slows the tool to reduced_speed
/// (ISO 10218-1's 0.25 m/s), nearer than protective_radius_m stops the arm.
/// A zone is left hysteresis_m beyond its radius.
struct ZoneParams {
  double protective_radius_m = 1.2;  ///< (m), > 0.
  double warning_radius_m = 2.0;     ///< (m), > protective_radius_m.
  double hysteresis_m = 0.1;         ///< (m), >= 0.
  double reduced_speed = 0.25;       ///< Tool speed in the warning zone (m/s), > 0.
  /// Throws Error naming the parameter and what was expected.
  void validate() const;
};

enum class Zone { kClear, kWarning, kProtective };
const char* to_string(Zone zone) noexcept;

/// The person's distance from the base's vertical axis (the z axis of the
/// base frame), in the horizontal plane: what a scanner at the base sees
/// (m); +inf without a primitive. `info` (one per primitive, or empty): each
/// primitive's C counts as that much nearer. Real-time safe.
double distance_from_base_axis(std::span<const Obstacle> person,
                               std::span<const ObstacleInfo> info = {}) noexcept;

/// The zone after `previous` for a person at distance d (m), with hysteresis.
/// Real-time safe.
Zone next_zone(const ZoneParams& params, Zone previous, double distance_m) noexcept;

}  // namespace dangerfield
