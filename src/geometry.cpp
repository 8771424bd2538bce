#include "dangerfield/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace dangerfield {
namespace {

// Squared length below which a segment is a point (1e-12 m).
constexpr double kZeroLengthSq = 1e-24;
// sin^2 of the angle below which two segments are treated as parallel.
// General formula error ~ eps / angle; the parallel branch is exact for truly
// parallel segments (see header).
constexpr double kParallelSin2 = 1e-13;
// Squared area ratio below which a triangle is degenerate: its height is below
// 1e-10 of its longest edge, the error of replacing it by that edge.
constexpr double kDegenerateArea = 1e-20;

double clamp01(double x) noexcept { return std::clamp(x, 0.0, 1.0); }

ClosestPoints make(const Vec3& on_first, const Vec3& on_second, double s) noexcept {
  return {(on_first - on_second).norm(), on_first, on_second, s};
}

const ClosestPoints& nearer(const ClosestPoints& x, const ClosestPoints& y) noexcept {
  return y.distance < x.distance ? y : x;
}

// Longest edge of a triangle; for a degenerate triangle it spans the whole set.
Segment longest_edge(const Triangle& t) noexcept {
  const double ab = (t.b - t.a).squaredNorm();
  const double bc = (t.c - t.b).squaredNorm();
  const double ca = (t.a - t.c).squaredNorm();
  if (ab >= bc && ab >= ca) return {t.a, t.b};
  if (bc >= ca) return {t.b, t.c};
  return {t.c, t.a};
}

bool is_degenerate(const Triangle& t) noexcept {
  const Vec3 n = (t.b - t.a).cross(t.c - t.a);
  const double l2 =
      std::max({(t.b - t.a).squaredNorm(), (t.c - t.b).squaredNorm(), (t.a - t.c).squaredNorm()});
  return n.squaredNorm() <= kDegenerateArea * l2 * l2;
}

// Swap the roles of the two shapes in a result (s then refers to the other).
ClosestPoints swapped(const ClosestPoints& c, double s) noexcept {
  return {c.distance, c.on_second, c.on_first, s};
}

// Shrink an axis query by the capsule radius.
ClosestPoints inflate(const ClosestPoints& c, double radius) noexcept {
  if (c.distance <= radius) return {0.0, c.on_second, c.on_second, c.s};
  const Vec3 towards = (c.on_second - c.on_first) / c.distance;
  return {c.distance - radius, c.on_first + radius * towards, c.on_second, c.s};
}

}  // namespace

ClosestPoints closest_points(const Segment& segment, const Vec3& point) noexcept {
  const Vec3 d = segment.b - segment.a;
  const double dd = d.squaredNorm();
  if (dd <= kZeroLengthSq) return make(segment.a, point, 0.0);
  const double s = clamp01((point - segment.a).dot(d) / dd);
  return make(segment.a + s * d, point, s);
}

ClosestPoints closest_points(const Segment& first, const Segment& second) noexcept {
  const Vec3 d1 = first.b - first.a;
  const Vec3 d2 = second.b - second.a;
  const Vec3 r = first.a - second.a;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);

  // Zero-length cases: point-point, point-segment, segment-point.
  if (a <= kZeroLengthSq && e <= kZeroLengthSq) return make(first.a, second.a, 0.0);
  if (a <= kZeroLengthSq) return swapped(closest_points(second, first.a), 0.0);
  if (e <= kZeroLengthSq) return closest_points(first, second.a);

  const double b = d1.dot(d2);
  const double c = d1.dot(r);
  const double denom = a * e - b * b;  // = a e sin^2(angle) >= 0

  if (denom <= kParallelSin2 * a * e) {
    // Parallel or collinear: a minimiser has an end point of one segment; the
    // four end-point projections contain it.
    const ClosestPoints p1 = closest_points(first, second.a);
    const ClosestPoints p2 = closest_points(first, second.b);
    const ClosestPoints q1 = swapped(closest_points(second, first.a), 0.0);
    const ClosestPoints q2 = swapped(closest_points(second, first.b), 1.0);
    return nearer(nearer(q1, p1), nearer(p2, q2));
  }

  // Unconstrained line-line minimiser, then clamp s, solve t, clamp t, re-solve s.
  double s = clamp01((b * f - c * e) / denom);
  double t = (b * s + f) / e;
  if (t < 0.0) {
    t = 0.0;
    s = clamp01(-c / a);
  } else if (t > 1.0) {
    t = 1.0;
    s = clamp01((b - c) / a);
  }
  return make(first.a + s * d1, second.a + t * d2, s);
}

Vec3 closest_point_on_triangle(const Triangle& tri, const Vec3& p) noexcept {
  if (is_degenerate(tri)) {
    const Segment edge = longest_edge(tri);
    return closest_points(edge, p).on_first;
  }
  // Ericson, Real-Time Collision Detection, Sec. 5.1.5: walk the Voronoi regions.
  const Vec3 ab = tri.b - tri.a;
  const Vec3 ac = tri.c - tri.a;
  const Vec3 ap = p - tri.a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return tri.a;

  const Vec3 bp = p - tri.b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return tri.b;

  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return tri.a + (d1 / (d1 - d3)) * ab;

  const Vec3 cp = p - tri.c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return tri.c;

  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return tri.a + (d2 / (d2 - d6)) * ac;

  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return tri.b + w * (tri.c - tri.b);
  }
  const double inv = 1.0 / (va + vb + vc);
  return tri.a + ab * (vb * inv) + ac * (vc * inv);
}

bool segment_crosses_triangle(const Segment& seg, const Triangle& tri, Vec3* hit,
                              double* s) noexcept {
  const Vec3 n = (tri.b - tri.a).cross(tri.c - tri.a);
  const double da = (seg.a - tri.a).dot(n);
  const double db = (seg.b - tri.a).dot(n);
  if ((da > 0.0 && db > 0.0) || (da < 0.0 && db < 0.0) || (da == 0.0 && db == 0.0)) return false;
  const double t = da / (da - db);
  const Vec3 x = seg.a + t * (seg.b - seg.a);
  // Inside test by the signs of the sub-triangle normals along n.
  if ((tri.b - tri.a).cross(x - tri.a).dot(n) < 0.0) return false;
  if ((tri.c - tri.b).cross(x - tri.b).dot(n) < 0.0) return false;
  if ((tri.a - tri.c).cross(x - tri.c).dot(n) < 0.0) return false;
  if (hit != nullptr) *hit = x;
  if (s != nullptr) *s = t;
  return true;
}

ClosestPoints closest_points(const Segment& seg, const Triangle& tri) noexcept {
  if (is_degenerate(tri)) return closest_points(seg, longest_edge(tri));

  Vec3 hit;
  double s_hit = 0.0;
  if (segment_crosses_triangle(seg, tri, &hit, &s_hit)) return {0.0, hit, hit, s_hit};

  // No crossing: the minimum is at an end point against the face, or against an edge.
  ClosestPoints best = make(seg.a, closest_point_on_triangle(tri, seg.a), 0.0);
  best = nearer(best, make(seg.b, closest_point_on_triangle(tri, seg.b), 1.0));
  best = nearer(best, closest_points(seg, Segment{tri.a, tri.b}));
  best = nearer(best, closest_points(seg, Segment{tri.b, tri.c}));
  best = nearer(best, closest_points(seg, Segment{tri.c, tri.a}));
  return best;
}

ClosestPoints closest_points(const Segment& seg, const Sphere& sphere) noexcept {
  const ClosestPoints c = closest_points(seg, sphere.center);
  if (c.distance <= sphere.radius) return {0.0, c.on_first, c.on_first, c.s};
  const Vec3 surface = sphere.center + sphere.radius * (c.on_first - sphere.center) / c.distance;
  return {c.distance - sphere.radius, c.on_first, surface, c.s};
}

ClosestPoints closest_points(const Capsule& capsule, const Vec3& point) noexcept {
  return inflate(closest_points(capsule.axis, point), capsule.radius);
}
ClosestPoints closest_points(const Capsule& capsule, const Segment& segment) noexcept {
  return inflate(closest_points(capsule.axis, segment), capsule.radius);
}
ClosestPoints closest_points(const Capsule& capsule, const Triangle& triangle) noexcept {
  return inflate(closest_points(capsule.axis, triangle), capsule.radius);
}
ClosestPoints closest_points(const Capsule& capsule, const Sphere& sphere) noexcept {
  return inflate(closest_points(capsule.axis, sphere), capsule.radius);
}

}  // namespace dangerfield
