// Meshes for tests and benchmarks: a tessellated sphere (closed, 2 (rings - 1)
// sectors triangles), a bumpy height field and a triangle soup; and the
// brute-force closest point over all triangles, the reference for the hierarchy.
#pragma once

#include <cmath>
#include <limits>
#include <vector>

#include "dangerfield/mesh.hpp"
#include "test_util.hpp"

namespace dangerfield::testing {

/// A UV sphere of `rings` x `sectors` quads (the poles as fans).
inline std::vector<Triangle> sphere_triangles(const Vec3& center, double radius, int rings,
                                              int sectors) {
  const auto at = [&](int i, int j) {
    const double theta = M_PI * i / rings, phi = 2.0 * M_PI * j / sectors;
    return Vec3(center + radius * Vec3(std::sin(theta) * std::cos(phi),
                                       std::sin(theta) * std::sin(phi), std::cos(theta)));
  };
  std::vector<Triangle> tris;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < sectors; ++j) {
      const Vec3 a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
      if (i > 0) tris.push_back({a, b, d});
      if (i < rings - 1) tris.push_back({b, c, d});
    }
  return tris;
}

/// A sphere of about `triangles` triangles (rings = sectors / 2).
inline std::vector<Triangle> sphere_of_about(int triangles, const Vec3& center, double radius) {
  const int sectors = std::max(4, static_cast<int>(std::lround(std::sqrt(triangles))));
  return sphere_triangles(center, radius, std::max(2, sectors / 2), sectors);
}

/// z = amplitude sin(3x) cos(2y) over [-half, half]^2, n x n quads, at height z0.
inline std::vector<Triangle> height_field(int n, double half, double amplitude, double z0) {
  const auto at = [&](int i, int j) {
    const double x = -half + 2.0 * half * i / n, y = -half + 2.0 * half * j / n;
    return Vec3(x, y, z0 + amplitude * std::sin(3.0 * x) * std::cos(2.0 * y));
  };
  std::vector<Triangle> tris;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      tris.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      tris.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  return tris;
}

/// Random triangles in a cube of half-width 1 m, 10 % of them degenerate.
inline std::vector<Triangle> triangle_soup(Rng& rng, int n) {
  std::vector<Triangle> tris;
  for (int i = 0; i < n; ++i) {
    const Vec3 a = rng.vec3();
    Triangle t{a, a + rng.vec3(0.2), a + rng.vec3(0.2)};
    if (rng.chance(0.05)) t.c = t.b;                      // a segment
    if (rng.chance(0.05)) t.c = t.a + 0.5 * (t.b - t.a);  // collinear
    tris.push_back(t);
  }
  return tris;
}

/// The closest point over every triangle, in order (the first minimiser).
inline ClosestPoints brute_force_closest(const Segment& seg, std::span<const Triangle> tris) {
  ClosestPoints best{std::numeric_limits<double>::infinity(), seg.a, seg.a, 0.0};
  for (const Triangle& t : tris) {
    const ClosestPoints c = closest_points(seg, t);
    if (c.distance < best.distance) best = c;
  }
  return best;
}

}  // namespace dangerfield::testing
