#include "dangerfield/path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "require.hpp"

namespace dangerfield {

using detail::require;

double nominal_path_speed(double s, double length, double speed, double accel, double h) noexcept {
  const double left = std::max(length - s, 0.0);
  // The braking curve at 0.9 accel (the margin absorbs the discretisation),
  // and never past the end in one step.
  return std::min({speed, std::sqrt(2.0 * 0.9 * accel * left), left / h});
}

double path_acceleration(double s, double sdot, double length, double speed, double accel,
                         double sigma, double h) noexcept {
  const double target =
      std::clamp(sigma, 0.0, 1.0) * nominal_path_speed(s, length, speed, accel, h);
  return std::clamp((target - sdot) / h, -accel, accel);
}

void ZoneParams::validate() const {
  require(std::isfinite(protective_radius_m) && protective_radius_m > 0.0, "protective_radius_m",
          "a finite distance > 0 (m)", protective_radius_m);
  require(std::isfinite(warning_radius_m) && warning_radius_m > protective_radius_m,
          "warning_radius_m", "a finite distance > protective_radius_m (m)", warning_radius_m);
  require(std::isfinite(hysteresis_m) && hysteresis_m >= 0.0, "hysteresis_m",
          "a finite distance >= 0 (m)", hysteresis_m);
  require(std::isfinite(reduced_speed) && reduced_speed > 0.0, "reduced_speed",
          "a finite speed > 0 (m/s; ISO 10218-1: 0.25)", reduced_speed);
}

const char* to_string(Zone zone) noexcept {
  switch (zone) {
    case Zone::kClear:
      return "clear";
    case Zone::kWarning:
      return "warning";
    case Zone::kProtective:
      return "protective";
  }
  return "?";
}

double distance_from_base_axis(std::span<const Obstacle> person) noexcept {
  // A vertical segment far longer than any cell stands for the axis.
  const Segment axis{Vec3(0.0, 0.0, -1e3), Vec3(0.0, 0.0, 1e3)};
  double d = std::numeric_limits<double>::infinity();
  for (const Obstacle& o : person) d = std::min(d, closest_points(axis, o).distance);
  return d;
}

Zone next_zone(const ZoneParams& p, Zone previous, double d) noexcept {
  if (!(d >= p.protective_radius_m)) return Zone::kProtective;  // NaN too
  if (previous == Zone::kProtective && d <= p.protective_radius_m + p.hysteresis_m)
    return Zone::kProtective;
  if (d < p.warning_radius_m) return Zone::kWarning;
  if (previous != Zone::kClear && d <= p.warning_radius_m + p.hysteresis_m) return Zone::kWarning;
  return Zone::kClear;
}

}  // namespace dangerfield
