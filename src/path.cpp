#include "dangerfield/path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "require.hpp"

namespace dangerfield {

using detail::require;

namespace {
// The distance a path speed v covers while braking to rest at `accel`, one
// semi-implicit Euler step of h at a time: h (v - a h) + h (v - 2 a h) + ...
// over the steps before the one that reaches 0.
double braking_distance(double v, double accel, double h) noexcept {
  if (!(v > 0.0)) return 0.0;
  const double n = std::max(std::ceil(v / (accel * h) - 1e-12) - 1.0, 0.0);
  return h * (n * v - accel * h * n * (n + 1.0) / 2.0);
}
}  // namespace

double nominal_path_speed(double s, double length, double speed, double accel, double h) noexcept {
  // The largest speed whose step and braking after it end by `length`:
  // D(v) = h (v - a h) + D(v - a h), so a speed on this curve has the next
  // one a step's braking below it, and the line's end is never passed.
  const double left = std::max(length - s, 0.0);
  const auto fits = [&](double v) { return h * v + braking_distance(v, accel, h) <= left; };
  if (fits(speed)) return speed;
  // Bisection, lo always fitting and hi not: once their midpoint rounds to
  // one of them the rest of the 60 halvings change nothing, so stop there.
  double lo = 0.0, hi = speed;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid == lo || mid == hi) break;
    (fits(mid) ? lo : hi) = mid;
  }
  return lo;
}

double path_acceleration(double s, double sdot, double length, double speed, double accel,
                         double sigma, double h) noexcept {
  return path_acceleration_at(nominal_path_speed(s, length, speed, accel, h), sdot, accel, sigma,
                              h);
}

double path_acceleration_at(double nominal, double sdot, double accel, double sigma,
                            double h) noexcept {
  return std::clamp((std::clamp(sigma, 0.0, 1.0) * nominal - sdot) / h, -accel, accel);
}

void ZoneParams::validate() const {
  const auto in = [](double v, double lo, double hi) { return v >= lo && v <= hi; };  // NaN: no
  require(in(protective_radius_m, 1e-3, 100.0), "protective_radius_m",
          "a distance in [0.001, 100] m", protective_radius_m);
  require(
      in(warning_radius_m, protective_radius_m, 100.0) && warning_radius_m > protective_radius_m,
      "warning_radius_m", "a distance in (protective_radius_m, 100] m", warning_radius_m);
  require(in(hysteresis_m, 0.0, 10.0), "hysteresis_m", "a distance in [0, 10] m", hysteresis_m);
  require(in(reduced_speed, 1e-3, 10.0), "reduced_speed",
          "a speed in [0.001, 10] m/s (ISO 10218-1: 0.25)", reduced_speed);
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

double distance_from_base_axis(std::span<const Obstacle> person,
                               std::span<const ObstacleInfo> info) noexcept {
  // A vertical segment far longer than any cell stands for the axis.
  const Segment axis{Vec3(0.0, 0.0, -1e3), Vec3(0.0, 0.0, 1e3)};
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < person.size(); ++j) {
    // An untracked part may reach its C past its primitive.
    const double c = info.size() == person.size() ? info[j].intrusion_m : 0.0;
    d = std::min(d, closest_points(axis, person[j]).distance - c);
  }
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
