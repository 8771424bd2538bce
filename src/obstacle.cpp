// Obstacle primitives: validity, the closest-point and clearance dispatch,
// surface samples and drawings. Each visit ends in a static_assert: a type
// added to Obstacle and not handled here does not compile.
#include "dangerfield/obstacle.hpp"

#include <algorithm>
#include <cmath>

#include "dangerfield/detail/visit.hpp"

namespace dangerfield {

bool is_valid(const Obstacle& o) noexcept {
  return std::visit(
      [](const auto& x) -> bool {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, Point>)
          return x.p.allFinite();
        else if constexpr (std::is_same_v<T, Segment>)
          return x.a.allFinite() && x.b.allFinite();
        else if constexpr (std::is_same_v<T, Triangle>)
          return x.a.allFinite() && x.b.allFinite() && x.c.allFinite();
        else if constexpr (std::is_same_v<T, Sphere>)
          return x.center.allFinite() && std::isfinite(x.radius) && x.radius >= 0.0;
        else if constexpr (std::is_same_v<T, Capsule>)
          return x.axis.a.allFinite() && x.axis.b.allFinite() && std::isfinite(x.radius) &&
                 x.radius >= 0.0;
        else if constexpr (std::is_same_v<T, Box>)
          return x.center.allFinite() && x.half_extents.allFinite() &&
                 (x.half_extents.array() >= 0.0).all() && is_rotation(x.rotation);
        else if constexpr (std::is_same_v<T, MeshRef>)
          return x.mesh != nullptr;
        else
          static_assert(detail::always_false<T>, "is_valid: an obstacle type unhandled");
      },
      o);
}

ClosestPoints closest_points(const Segment& link, const Obstacle& obstacle) noexcept {
  return std::visit(
      [&](const auto& o) -> ClosestPoints {
        using T = std::decay_t<decltype(o)>;
        if constexpr (std::is_same_v<T, Point>)
          return closest_points(link, o.p);
        else if constexpr (std::is_same_v<T, MeshRef>)
          return closest_points(link, *o.mesh);
        else if constexpr (std::is_same_v<T, Segment> || std::is_same_v<T, Triangle> ||
                           std::is_same_v<T, Sphere> || std::is_same_v<T, Capsule> ||
                           std::is_same_v<T, Box>)
          return closest_points(link, o);
        else
          static_assert(detail::always_false<T>, "closest_points: an obstacle type unhandled");
      },
      obstacle);
}

double signed_clearance(const Segment& link, double radius, const Obstacle& obstacle) noexcept {
  return std::visit(
      [&](const auto& o) -> double {
        using T = std::decay_t<decltype(o)>;
        if constexpr (std::is_same_v<T, Sphere>) {
          return closest_points(link, o.center).distance - o.radius - radius;
        } else if constexpr (std::is_same_v<T, Capsule>) {
          return closest_points(link, o.axis).distance - o.radius - radius;
        } else if constexpr (std::is_same_v<T, Box>) {
          const double d = closest_points(link, o).distance;
          return d > 0.0 ? d - radius : -penetration_depth(link, o) - radius;
        } else if constexpr (std::is_same_v<T, Point> || std::is_same_v<T, Segment> ||
                             std::is_same_v<T, Triangle> || std::is_same_v<T, MeshRef>) {
          // No inside: the surface distance, at least -radius.
          return closest_points(link, obstacle).distance - radius;
        } else {
          static_assert(detail::always_false<T>, "signed_clearance: an obstacle type unhandled");
        }
      },
      obstacle);
}

namespace {

// Unit vectors u, v with (u, v, axis) right-handed; axis a unit vector.
void perpendicular_basis(const Vec3& axis, Vec3& u, Vec3& v) {
  u = axis.unitOrthogonal();
  v = axis.cross(u);
}

}  // namespace

void sample_surfaces(std::span<const Obstacle> obstacles, double spacing, PointCloud& out,
                     double weight) {
  const auto count = [&](double extent) {
    return std::max(1, static_cast<int>(std::ceil(extent / spacing)));
  };
  // n points of a sphere (Fibonacci lattice), the upper half (z . axis >= 0) if half.
  const auto sphere = [&](const Vec3& c, double r, const Vec3& axis, bool half, double w_each,
                          int n) {
    Vec3 u, v;
    perpendicular_basis(axis, u, v);
    const double golden = M_PI * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
      const double z = half ? 1.0 - (i + 0.5) / n : 1.0 - 2.0 * (i + 0.5) / n;
      const double rho = std::sqrt(std::max(0.0, 1.0 - z * z)), phi = golden * i;
      out.push_back(c + r * (z * axis + rho * (std::cos(phi) * u + std::sin(phi) * v)), w_each);
    }
  };
  // A grid in barycentric coordinates, m steps per edge.
  const auto triangle = [&](const Triangle& x, double w) {
    const int m = count(std::max({(x.b - x.a).norm(), (x.c - x.a).norm(), (x.c - x.b).norm()}));
    const int n = (m + 1) * (m + 2) / 2;
    for (int i = 0; i <= m; ++i)
      for (int j = 0; i + j <= m; ++j)
        out.push_back(x.a + (static_cast<double>(i) / m) * (x.b - x.a) +
                          (static_cast<double>(j) / m) * (x.c - x.a),
                      w / n);
  };
  // A surface triangle by triangle, each its share of the weight by area.
  const auto surface = [&](std::span<const Triangle> tris) {
    double total = 0.0;
    for (const Triangle& t : tris) total += (t.b - t.a).cross(t.c - t.a).norm();
    for (const Triangle& t : tris) {
      const double area = (t.b - t.a).cross(t.c - t.a).norm();
      triangle(t, total > 0.0 ? weight * area / total : weight / static_cast<double>(tris.size()));
    }
  };
  for (const Obstacle& o : obstacles) {
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, Point>) {
            out.push_back(x.p, weight);
          } else if constexpr (std::is_same_v<T, Segment>) {
            const int n = count((x.b - x.a).norm()) + 1;
            for (int i = 0; i < n; ++i)
              out.push_back(x.a + (n > 1 ? static_cast<double>(i) / (n - 1) : 0.0) * (x.b - x.a),
                            weight / n);
          } else if constexpr (std::is_same_v<T, Triangle>) {
            triangle(x, weight);
          } else if constexpr (std::is_same_v<T, Box>) {
            surface(box_triangles(x));
          } else if constexpr (std::is_same_v<T, MeshRef>) {
            surface(x.mesh->triangles());
          } else if constexpr (std::is_same_v<T, Sphere>) {
            const int n = std::max(1, static_cast<int>(std::ceil(4.0 * M_PI * x.radius * x.radius /
                                                                 (spacing * spacing))));
            sphere(x.center, x.radius, Vec3::UnitZ(), false, weight / n, n);
          } else if constexpr (std::is_same_v<T, Capsule>) {
            const Vec3 e = x.axis.b - x.axis.a;
            const double len = e.norm(), r = x.radius;
            const Vec3 axis = len > 0.0 ? Vec3(e / len) : Vec3::UnitZ();
            Vec3 u, v;
            perpendicular_basis(axis, u, v);
            const int rings = len > 0.0 ? count(len) + 1 : 0, around = count(2.0 * M_PI * r);
            const int cap =
                std::max(1, static_cast<int>(std::ceil(2.0 * M_PI * r * r / (spacing * spacing))));
            const int n = rings * around + 2 * cap;
            for (int i = 0; i < rings; ++i) {
              const Vec3 c =
                  x.axis.a + (rings > 1 ? static_cast<double>(i) / (rings - 1) : 0.0) * e;
              for (int k = 0; k < around; ++k) {
                const double phi = 2.0 * M_PI * k / around;
                out.push_back(c + r * (std::cos(phi) * u + std::sin(phi) * v), weight / n);
              }
            }
            sphere(x.axis.b, r, axis, true, weight / n, cap);
            sphere(x.axis.a, r, Vec3(-axis), true, weight / n, cap);
          } else {
            static_assert(detail::always_false<T>, "sample_surfaces: an obstacle type unhandled");
          }
        },
        o);
  }
}

namespace {

// The surface of revolution about `axis` through the rings `rings` (each an
// offset along the axis and a radius), `around` points per ring, as
// triangles between consecutive rings (a ring of radius 0 is a pole).
void revolve(const Vec3& origin, const Vec3& axis,
             const std::vector<std::pair<double, double>>& rings, int around,
             std::vector<Triangle>& out) {
  Vec3 u, v;
  perpendicular_basis(axis, u, v);
  const auto at = [&](std::size_t i, int k) -> Vec3 {
    const double phi = 2.0 * M_PI * k / around;
    return origin + rings[i].first * axis +
           rings[i].second * (std::cos(phi) * u + std::sin(phi) * v);
  };
  for (std::size_t i = 0; i + 1 < rings.size(); ++i)
    for (int k = 0; k < around; ++k) {
      const Vec3 a = at(i, k), b = at(i, k + 1), c = at(i + 1, k + 1), d = at(i + 1, k);
      if (rings[i].second > 0.0) out.push_back(Triangle{a, b, c});
      if (rings[i + 1].second > 0.0) out.push_back(Triangle{a, c, d});
    }
}

// Rings of a half sphere of radius r from its equator (offset 0) to its
// pole (offset +-r), about `steps` of them.
void half_sphere_rings(double r, int steps, double sign, double offset,
                       std::vector<std::pair<double, double>>& rings) {
  for (int i = 0; i <= steps; ++i) {
    const double t = 0.5 * M_PI * i / steps;
    rings.emplace_back(offset + sign * r * std::sin(t), i == steps ? 0.0 : r * std::cos(t));
  }
}

}  // namespace

void append_drawing(const Obstacle& obstacle, double edge_m, std::vector<Triangle>& out) {
  const auto steps = [&](double length) {
    return std::clamp(static_cast<int>(std::ceil(length / edge_m)), 1, 64);
  };
  std::visit(
      [&](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, Triangle>) {
          out.push_back(x);
        } else if constexpr (std::is_same_v<T, Box>) {
          for (const Triangle& t : box_triangles(x)) out.push_back(t);
        } else if constexpr (std::is_same_v<T, MeshRef>) {
          for (const Triangle& t : x.mesh->triangles()) out.push_back(t);
        } else if constexpr (std::is_same_v<T, Sphere> || std::is_same_v<T, Capsule>) {
          Capsule c;
          if constexpr (std::is_same_v<T, Sphere>)
            c = Capsule{Segment{x.center, x.center}, x.radius};
          else
            c = x;
          const Vec3 e = c.axis.b - c.axis.a;
          const double len = e.norm();
          const Vec3 axis = len > 0.0 ? Vec3(e / len) : Vec3::UnitZ();
          const int quarter = std::max(2, steps(0.5 * M_PI * c.radius));
          std::vector<std::pair<double, double>> rings;
          half_sphere_rings(c.radius, quarter, -1.0, 0.0, rings);
          std::reverse(rings.begin(), rings.end());
          half_sphere_rings(c.radius, quarter, 1.0, len, rings);
          revolve(c.axis.a, axis, rings, std::max(6, steps(2.0 * M_PI * c.radius)), out);
        } else if constexpr (std::is_same_v<T, Point>) {
          // An octahedron: 8 faces about the point.
          const double h = 0.125 * edge_m;
          const Vec3 ax[3] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
          for (const double sx : {-1.0, 1.0})
            for (const double sy : {-1.0, 1.0})
              for (const double sz : {-1.0, 1.0})
                out.push_back(
                    Triangle{x.p + sx * h * ax[0], x.p + sy * h * ax[1], x.p + sz * h * ax[2]});
        } else if constexpr (std::is_same_v<T, Segment>) {
          // A triangular prism along the segment.
          const Vec3 e = x.b - x.a;
          const Vec3 axis = e.norm() > 0.0 ? Vec3(e.normalized()) : Vec3::UnitZ();
          revolve(x.a, axis,
                  {{0.0, 0.0}, {0.0, 0.125 * edge_m}, {e.norm(), 0.125 * edge_m}, {e.norm(), 0.0}},
                  3, out);
        } else {
          static_assert(detail::always_false<T>, "append_drawing: an obstacle type unhandled");
        }
      },
      obstacle);
}

}  // namespace dangerfield
