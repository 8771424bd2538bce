// Closest points: every routine against an independent brute force (dense
// sampling plus ternary refinement of the convex distance along the link) and
// against FCL 0.7, on random cases with the degenerate ones mixed in, plus the
// degenerate cases one by one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/geometry.hpp"
#include "dangerfield/mesh.hpp"
#include "fcl_reference.hpp"
#include "mesh_shapes.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using testing::Rng;
using testing::test_count;

constexpr double kTol = 1e-9;     // distances against references
constexpr double kExact = 1e-12;  // witness consistency

// --- Independent references (deliberately naive) ---------------------------

double ref_point_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double dd = d.squaredNorm();
  if (dd == 0.0) return (p - a).norm();
  const double t = std::clamp((p - a).dot(d) / dd, 0.0, 1.0);
  return (a + t * d - p).norm();
}

// Projection onto the plane if it falls inside, else the nearest edge.
double ref_point_triangle(const Vec3& p, const Triangle& t) {
  const double edges = std::min({ref_point_segment(p, t.a, t.b), ref_point_segment(p, t.b, t.c),
                                 ref_point_segment(p, t.c, t.a)});
  const Vec3 n = (t.b - t.a).cross(t.c - t.a);
  const double scale = std::max({(t.b - t.a).squaredNorm(), (t.c - t.a).squaredNorm(), 1e-300});
  if (n.squaredNorm() < 1e-24 * scale * scale) return edges;
  const Vec3 x = p - ((p - t.a).dot(n) / n.squaredNorm()) * n;
  const bool inside = (t.b - t.a).cross(x - t.a).dot(n) >= 0 &&
                      (t.c - t.b).cross(x - t.b).dot(n) >= 0 &&
                      (t.a - t.c).cross(x - t.c).dot(n) >= 0;
  return inside ? std::min(edges, (p - x).norm()) : edges;
}

// Minimum over s in [0, 1] of a convex function: 65 samples, then a ternary
// search in the bracket around the best sample.
double brute_min(const std::function<double(double)>& g) {
  constexpr int kSamples = 64;
  int best = 0;
  double best_value = g(0.0);
  for (int i = 1; i <= kSamples; ++i) {
    const double v = g(static_cast<double>(i) / kSamples);
    if (v < best_value) best_value = v, best = i;
  }
  double lo = std::max(0, best - 1) / static_cast<double>(kSamples);
  double hi = std::min(kSamples, best + 1) / static_cast<double>(kSamples);
  for (int it = 0; it < 200; ++it) {
    const double m1 = lo + (hi - lo) / 3.0, m2 = hi - (hi - lo) / 3.0;
    if (g(m1) < g(m2))
      hi = m2;
    else
      lo = m1;
  }
  return std::min(best_value, g(0.5 * (lo + hi)));
}

Vec3 at(const Segment& s, double t) { return s.a + t * (s.b - s.a); }

// --- Random cases with degenerate ones mixed in ----------------------------

Segment random_segment(Rng& rng) {
  const Vec3 a = rng.vec3();
  if (rng.chance(0.05)) return {a, a};  // zero length
  return {a, rng.vec3()};
}

Segment random_partner_segment(Rng& rng, const Segment& s) {
  const Vec3 d = s.b - s.a;
  switch (rng.integer(0, 9)) {
    case 0: {  // parallel, offset
      const Vec3 o = rng.vec3(0.5);
      return {s.a + o + rng.uniform(-1, 1) * d, s.a + o + rng.uniform(-1, 2) * d};
    }
    case 1:  // collinear, overlapping or not
      return {s.a + rng.uniform(-1, 2) * d, s.a + rng.uniform(-1, 2) * d};
    case 2: {  // crossing at an interior point
      const Vec3 x = at(s, rng.uniform());
      const Vec3 e = rng.vec3();
      return {x - rng.uniform() * e, x + rng.uniform() * e};
    }
    case 3: {  // zero length
      const Vec3 p = rng.vec3();
      return {p, p};
    }
    default:
      return random_segment(rng);
  }
}

Triangle random_triangle(Rng& rng) {
  const Vec3 a = rng.vec3(), b = rng.vec3();
  switch (rng.integer(0, 9)) {
    case 0:  // collinear vertices
      return {a, b, a + rng.uniform(-1, 2) * (b - a)};
    case 1:  // two coincident vertices
      return {a, b, b};
    case 2:  // a point
      return {a, a, a};
    default:
      return {a, b, rng.vec3()};
  }
}

Segment random_segment_near(Rng& rng, const Triangle& t) {
  const double u = rng.uniform(), v = rng.uniform() * (1 - u);
  const Vec3 x = t.a + u * (t.b - t.a) + v * (t.c - t.a);
  const Vec3 n = (t.b - t.a).cross(t.c - t.a);
  switch (rng.integer(0, 9)) {
    case 0: {  // piercing the face
      const Vec3 e = rng.vec3();
      return {x - rng.uniform() * e, x + rng.uniform() * e};
    }
    case 1: {  // in the triangle's plane
      const Vec3 e = rng.vec3().cross(n);
      return {x - rng.uniform() * e, x + rng.uniform() * e};
    }
    case 2: {  // parallel to the plane, above it
      const Vec3 e = rng.vec3().cross(n);
      const Vec3 up = n.norm() > 0 ? Vec3(0.3 * n.normalized()) : Vec3(0.3, 0, 0);
      return {x + up - e, x + up + e};
    }
    case 3:  // an end point on the triangle
      return {x, x + rng.vec3()};
    default:
      return random_segment(rng);
  }
}

void expect_on_segment(const Segment& s, const ClosestPoints& c) {
  EXPECT_GE(c.s, 0.0);
  EXPECT_LE(c.s, 1.0);
  EXPECT_LE((at(s, c.s) - c.on_first).norm(), kExact);
}

void expect_consistent(const ClosestPoints& c) {
  EXPECT_TRUE(std::isfinite(c.distance));
  EXPECT_GE(c.distance, 0.0);
  EXPECT_NEAR(c.distance, (c.on_first - c.on_second).norm(), kExact);
}

// --- Property tests ---------------------------------------------------------

TEST(ClosestPointsSegmentPoint, MatchesBruteForceAndFcl) {
  Rng rng(101);
  const int n = test_count(10000);
  for (int i = 0; i < n; ++i) {
    const Segment s = random_segment(rng);
    const Vec3 p = rng.chance(0.1) ? at(s, rng.uniform()) : rng.vec3();
    const ClosestPoints c = closest_points(s, p);
    expect_on_segment(s, c);
    expect_consistent(c);
    EXPECT_EQ(c.on_second, p);
    EXPECT_NEAR(c.distance, brute_min([&](double t) { return (at(s, t) - p).norm(); }), kTol);
    EXPECT_NEAR(c.distance, testing::fcl_segment_sphere(s, {p, 0.0}).distance, kTol) << i;
    if (::testing::Test::HasFailure()) FAIL() << "case " << i;
  }
}

TEST(ClosestPointsSegmentSegment, MatchesBruteForceAndFcl) {
  Rng rng(102);
  const int n = test_count(10000);
  for (int i = 0; i < n; ++i) {
    const Segment s1 = random_segment(rng);
    const Segment s2 = random_partner_segment(rng, s1);
    const ClosestPoints c = closest_points(s1, s2);
    expect_on_segment(s1, c);
    expect_consistent(c);
    EXPECT_LE(ref_point_segment(c.on_second, s2.a, s2.b), kExact);
    const double brute =
        brute_min([&](double t) { return ref_point_segment(at(s1, t), s2.a, s2.b); });
    EXPECT_NEAR(c.distance, brute, kTol);
    EXPECT_NEAR(c.distance, testing::fcl_segment_segment(s1, s2).distance, kTol);
    if (::testing::Test::HasFailure()) FAIL() << "case " << i;
  }
}

TEST(ClosestPointsSegmentTriangle, MatchesBruteForceAndFcl) {
  Rng rng(103);
  const int n = test_count(10000);
  for (int i = 0; i < n; ++i) {
    const Triangle t = random_triangle(rng);
    const Segment s = random_segment_near(rng, t);
    const ClosestPoints c = closest_points(s, t);
    expect_on_segment(s, c);
    expect_consistent(c);
    EXPECT_LE(ref_point_triangle(c.on_second, t), kExact);
    const double brute = brute_min([&](double u) { return ref_point_triangle(at(s, u), t); });
    EXPECT_NEAR(c.distance, brute, kTol);
    EXPECT_NEAR(c.distance, testing::fcl_segment_triangle(s, t).distance, kTol);
    if (::testing::Test::HasFailure()) FAIL() << "case " << i;
  }
}

TEST(ClosestPointsSegmentSphere, MatchesBruteForceAndFcl) {
  Rng rng(104);
  const int n = test_count(10000);
  for (int i = 0; i < n; ++i) {
    const Segment s = random_segment(rng);
    const Sphere b{rng.chance(0.2) ? at(s, rng.uniform()) : rng.vec3(),
                   rng.chance(0.05) ? 0.0 : rng.uniform(0.0, 0.6)};
    const ClosestPoints c = closest_points(s, b);
    expect_on_segment(s, c);
    expect_consistent(c);
    EXPECT_LE((c.on_second - b.center).norm(), b.radius + kExact);
    const double brute =
        std::max(0.0, brute_min([&](double t) { return (at(s, t) - b.center).norm(); }) - b.radius);
    EXPECT_NEAR(c.distance, brute, kTol);
    EXPECT_NEAR(c.distance, testing::fcl_segment_sphere(s, b).distance, kTol);
    if (::testing::Test::HasFailure()) FAIL() << "case " << i;
  }
}

TEST(ClosestPointsSegmentCapsule, MatchesBruteForceAndFcl) {
  Rng rng(106);
  const int n = test_count(10000);
  for (int i = 0; i < n; ++i) {
    const Segment s = random_segment(rng);
    const Capsule cap{rng.chance(0.05) ? Segment{s.a, s.a} : random_segment(rng),
                      rng.chance(0.05) ? 0.0 : rng.uniform(0.0, 0.4)};
    const ClosestPoints c = closest_points(s, cap);
    expect_on_segment(s, c);
    expect_consistent(c);
    // The obstacle-side witness lies in the capsule.
    EXPECT_LE(ref_point_segment(c.on_second, cap.axis.a, cap.axis.b), cap.radius + kExact);
    const double brute = std::max(0.0, brute_min([&](double t) {
                                         return ref_point_segment(at(s, t), cap.axis.a, cap.axis.b);
                                       }) - cap.radius);
    EXPECT_NEAR(c.distance, brute, kTol);
    EXPECT_NEAR(c.distance, testing::fcl_segment_capsule(s, cap).distance, kTol);
    if (::testing::Test::HasFailure()) FAIL() << "case " << i;
  }
}

TEST(ClosestPointsDegenerate, SegmentThroughACapsule) {
  const Capsule cap{{{0, 0, 0}, {1, 0, 0}}, 0.1};
  const ClosestPoints c = closest_points(Segment{{0.5, -1, 0}, {0.5, 1, 0}}, cap);
  EXPECT_EQ(c.distance, 0.0);
  EXPECT_EQ(c.on_first, c.on_second);
  const ClosestPoints d = closest_points(Segment{{0.5, 0.3, 0}, {0.5, 1, 0}}, cap);
  EXPECT_NEAR(d.distance, 0.2, 1e-15);
  EXPECT_TRUE(d.on_second.isApprox(Vec3(0.5, 0.1, 0), 1e-15));
}

TEST(ClosestPointsCapsule, IsTheAxisQueryShrunkByTheRadius) {
  Rng rng(105);
  const int n = test_count(10000);
  for (int i = 0; i < n; ++i) {
    const Capsule cap{random_segment(rng), rng.uniform(0.0, 0.4)};
    const Segment s = random_segment(rng);
    const Triangle t = random_triangle(rng);
    const Sphere b{rng.vec3(), rng.uniform(0.0, 0.3)};
    const Vec3 p = rng.vec3();
    const ClosestPoints axis[] = {closest_points(cap.axis, p), closest_points(cap.axis, s),
                                  closest_points(cap.axis, t), closest_points(cap.axis, b)};
    const ClosestPoints inflated[] = {closest_points(cap, p), closest_points(cap, s),
                                      closest_points(cap, t), closest_points(cap, b)};
    for (int k = 0; k < 4; ++k) {
      expect_consistent(inflated[k]);
      EXPECT_NEAR(inflated[k].distance, std::max(0.0, axis[k].distance - cap.radius), kExact);
      // The capsule-side witness lies in the capsule.
      EXPECT_LE(ref_point_segment(inflated[k].on_first, cap.axis.a, cap.axis.b),
                cap.radius + kExact);
    }
    if (::testing::Test::HasFailure()) FAIL() << "case " << i;
  }
}

// --- Degenerate cases, one by one ------------------------------------------

const Segment kX{{0, 0, 0}, {1, 0, 0}};

TEST(ClosestPointsDegenerate, ZeroLengthSegmentAgainstSegmentAndPoint) {
  const Segment p{{0.5, 2, 0}, {0.5, 2, 0}};
  ClosestPoints c = closest_points(kX, p);
  EXPECT_DOUBLE_EQ(c.distance, 2.0);
  EXPECT_DOUBLE_EQ(c.s, 0.5);
  c = closest_points(p, kX);
  EXPECT_DOUBLE_EQ(c.distance, 2.0);
  EXPECT_EQ(c.s, 0.0);
  EXPECT_EQ(c.on_second, Vec3(0.5, 0, 0));
  c = closest_points(p, p);
  EXPECT_EQ(c.distance, 0.0);
  c = closest_points(p, Vec3(0.5, 2, 1));
  EXPECT_DOUBLE_EQ(c.distance, 1.0);
}

TEST(ClosestPointsDegenerate, ParallelSegments) {
  const ClosestPoints c = closest_points(kX, Segment{{0.5, 1, 0}, {2, 1, 0}});
  EXPECT_DOUBLE_EQ(c.distance, 1.0);
  EXPECT_NEAR(c.on_first.y(), 0.0, 0);
  EXPECT_NEAR(c.on_second.y(), 1.0, 0);
  EXPECT_DOUBLE_EQ(c.on_first.x(), c.on_second.x());  // a perpendicular pair
  // Anti-parallel, no overlap: end point to end point.
  const ClosestPoints d = closest_points(kX, Segment{{4, 3, 0}, {2, 3, 0}});
  EXPECT_DOUBLE_EQ(d.distance, std::hypot(1.0, 3.0));
  EXPECT_EQ(d.on_first, Vec3(1, 0, 0));
  EXPECT_EQ(d.on_second, Vec3(2, 3, 0));
}

TEST(ClosestPointsDegenerate, CollinearSegments) {
  EXPECT_EQ(closest_points(kX, Segment{{0.5, 0, 0}, {3, 0, 0}}).distance, 0.0);
  const ClosestPoints c = closest_points(kX, Segment{{2.5, 0, 0}, {3, 0, 0}});
  EXPECT_DOUBLE_EQ(c.distance, 1.5);
  EXPECT_EQ(c.s, 1.0);
}

TEST(ClosestPointsDegenerate, CrossingSegmentsTouch) {
  const ClosestPoints c = closest_points(kX, Segment{{0.25, -1, 0}, {0.25, 1, 0}});
  EXPECT_NEAR(c.distance, 0.0, 1e-15);
  EXPECT_NEAR(c.s, 0.25, 1e-15);
  // End point touching the interior of the other segment.
  EXPECT_NEAR(closest_points(kX, Segment{{0.75, 0, 0}, {0.75, 0, 5}}).distance, 0.0, 1e-15);
}

const Triangle kTri{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};

TEST(ClosestPointsDegenerate, SegmentPiercingTriangle) {
  const ClosestPoints c = closest_points(Segment{{0.2, 0.3, -1}, {0.2, 0.3, 3}}, kTri);
  EXPECT_EQ(c.distance, 0.0);
  EXPECT_NEAR((c.on_first - Vec3(0.2, 0.3, 0)).norm(), 0.0, 1e-15);
  EXPECT_EQ(c.on_first, c.on_second);
  EXPECT_NEAR(c.s, 0.25, 1e-15);
}

TEST(ClosestPointsDegenerate, SegmentInTrianglePlane) {
  // Inside the face, and crossing it with both ends outside.
  EXPECT_EQ(closest_points(Segment{{0.1, 0.1, 0}, {0.3, 0.2, 0}}, kTri).distance, 0.0);
  EXPECT_NEAR(closest_points(Segment{{-1, 0.2, 0}, {2, 0.2, 0}}, kTri).distance, 0.0, 1e-15);
  // Coplanar, outside: the gap to the hypotenuse.
  const ClosestPoints c = closest_points(Segment{{1, 1, 0}, {2, 2, 0}}, kTri);
  EXPECT_NEAR(c.distance, std::sqrt(0.5), 1e-15);
}

TEST(ClosestPointsDegenerate, SegmentParallelAboveTriangle) {
  const ClosestPoints c = closest_points(Segment{{-1, 0.2, 0.5}, {2, 0.2, 0.5}}, kTri);
  EXPECT_NEAR(c.distance, 0.5, 1e-15);
  EXPECT_NEAR(c.on_second.z(), 0.0, 1e-15);
}

TEST(ClosestPointsDegenerate, DegenerateTriangles) {
  const Segment s{{0.5, 1, -1}, {0.5, 1, 1}};
  // Collinear vertices: the hull is the longest edge, from (0,0,0) to (2,0,0).
  const Triangle line{{0, 0, 0}, {2, 0, 0}, {1, 0, 0}};
  ClosestPoints c = closest_points(s, line);
  EXPECT_DOUBLE_EQ(c.distance, 1.0);
  EXPECT_EQ(c.on_second, Vec3(0.5, 0, 0));
  EXPECT_EQ(closest_point_on_triangle(line, Vec3(3, 1, 0)), Vec3(2, 0, 0));
  // All vertices coincide: a point.
  const Triangle point{{0.5, 0, 0}, {0.5, 0, 0}, {0.5, 0, 0}};
  c = closest_points(s, point);
  EXPECT_DOUBLE_EQ(c.distance, 1.0);
  EXPECT_EQ(c.on_second, Vec3(0.5, 0, 0));
}

TEST(ClosestPointsDegenerate, SphereTouchingAndIntersecting) {
  // Through the centre.
  ClosestPoints c = closest_points(kX, Sphere{{0.5, 0, 0}, 0.1});
  EXPECT_EQ(c.distance, 0.0);
  EXPECT_EQ(c.on_first, c.on_second);
  // Tangent: the surface point is the touching point.
  c = closest_points(kX, Sphere{{0.5, 0.25, 0}, 0.25});
  EXPECT_EQ(c.distance, 0.0);
  // Zero radius is a point.
  c = closest_points(kX, Sphere{{0.5, 2, 0}, 0.0});
  EXPECT_DOUBLE_EQ(c.distance, 2.0);
  // Outside: the witness is on the surface, towards the link.
  c = closest_points(kX, Sphere{{0.5, 2, 0}, 0.5});
  EXPECT_DOUBLE_EQ(c.distance, 1.5);
  EXPECT_EQ(c.on_second, Vec3(0.5, 1.5, 0));
}

TEST(ClosestPointsDegenerate, CapsulesTouchingAndOverlapping) {
  const Capsule cap{kX, 0.2};
  ClosestPoints c = closest_points(cap, Vec3(0.5, 0.1, 0));  // inside
  EXPECT_EQ(c.distance, 0.0);
  EXPECT_EQ(c.on_first, c.on_second);
  c = closest_points(cap, Vec3(0.5, 1.0, 0));
  EXPECT_DOUBLE_EQ(c.distance, 0.8);
  EXPECT_NEAR((c.on_first - Vec3(0.5, 0.2, 0)).norm(), 0.0, 1e-15);
  c = closest_points(cap, Capsule{{{0, 0.3, 0}, {1, 0.3, 0}}, 0.1}.axis);
  EXPECT_NEAR(c.distance, 0.1, 1e-15);
}

TEST(SegmentCrossesTriangle, CoplanarAndMissesAreNotCrossings) {
  EXPECT_FALSE(
      segment_crosses_triangle(Segment{{0.1, 0.1, 0}, {0.2, 0.1, 0}}, kTri, nullptr, nullptr));
  EXPECT_FALSE(segment_crosses_triangle(Segment{{2, 2, -1}, {2, 2, 1}}, kTri, nullptr, nullptr));
  EXPECT_FALSE(
      segment_crosses_triangle(Segment{{0.1, 0.1, 0.5}, {0.1, 0.1, 1}}, kTri, nullptr, nullptr));
  double s = -1;
  EXPECT_TRUE(segment_crosses_triangle(Segment{{0.1, 0.1, 0}, {0.1, 0.1, 1}}, kTri, nullptr, &s));
  EXPECT_EQ(s, 0.0);
}

// --- Boxes -------------------------------------------------------------------

// Distance of p to the solid box, in the box's frame (independent of the library).
double ref_point_box(const Vec3& p, const Box& b) {
  const Vec3 x = b.rotation.transpose() * (p - b.center);
  return (x - x.cwiseMax(-b.half_extents).cwiseMin(b.half_extents)).norm();
}

Box random_box(Rng& rng) {
  Vec3 h = rng.vec3(0.5).cwiseAbs();
  if (rng.chance(0.05)) h[rng.integer(0, 2)] = 0.0;  // a rectangle
  if (rng.chance(0.02)) h.setZero();                 // a point
  return {rng.vec3(0.5), rng.chance(0.2) ? Eigen::Matrix3d::Identity() : rng.rotation(), h};
}

Segment random_segment_near(Rng& rng, const Box& b) {
  const Vec3 inside = b.center + b.rotation * rng.vec3().cwiseProduct(b.half_extents);
  const Vec3 axis = b.rotation.col(rng.integer(0, 2));
  switch (rng.integer(0, 9)) {
    case 0:  // through the box
      return {inside - rng.vec3(), inside + rng.vec3()};
    case 1:  // inside
      return {inside, b.center + b.rotation * rng.vec3().cwiseProduct(b.half_extents)};
    case 2: {  // parallel to a face axis, outside
      const Vec3 o = b.center + b.rotation * rng.vec3(1.0);
      return {o, o + rng.uniform(-1, 1) * axis};
    }
    case 3: {  // zero length
      const Vec3 p = rng.vec3();
      return {p, p};
    }
    case 4:  // an end point on the surface's neighbourhood
      return {inside + 1e-9 * rng.unit(), inside + rng.vec3()};
    default:
      return random_segment(rng);
  }
}

TEST(ClosestPointsSegmentBox, MatchesBruteForceAndFcl) {
  Rng rng(107);
  const int n = test_count(10000);
  double worst_fcl = 0.0;
  for (int i = 0; i < n; ++i) {
    const Box b = random_box(rng);
    const Segment s = random_segment_near(rng, b);
    const ClosestPoints c = closest_points(s, b);
    expect_on_segment(s, c);
    expect_consistent(c);
    EXPECT_LE(ref_point_box(c.on_second, b), kExact);
    const double brute = brute_min([&](double t) { return ref_point_box(at(s, t), b); });
    EXPECT_NEAR(c.distance, brute, kTol);
    // FCL reports overlap as a penetration depth: compared outside only.
    if (brute > 1e-6) {
      const double fcl = testing::fcl_segment_box(s, b).distance;
      worst_fcl = std::max(worst_fcl, std::abs(c.distance - fcl));
      EXPECT_NEAR(c.distance, fcl, kTol);
    }
    if (::testing::Test::HasFailure()) FAIL() << "case " << i;
  }
  std::printf("worst difference to FCL: %.3g m\n", worst_fcl);
  RecordProperty("worst_difference_to_fcl_m", std::to_string(worst_fcl));
}

TEST(ClosestPointsSegmentBox, AxisAlignedMatchesTheOrientedBox) {
  Rng rng(108);
  for (int i = 0; i < test_count(2000); ++i) {
    const Vec3 lo = rng.vec3(), hi = lo + rng.vec3(0.5).cwiseAbs();
    const Segment s = random_segment(rng);
    const ClosestPoints a = closest_points(s, Aabb{lo, hi});
    const ClosestPoints o =
        closest_points(s, Box{0.5 * (lo + hi), Eigen::Matrix3d::Identity(), 0.5 * (hi - lo)});
    EXPECT_NEAR(a.distance, o.distance, 1e-12) << i;
    EXPECT_LE(ref_point_box(a.on_second,
                            Box{0.5 * (lo + hi), Eigen::Matrix3d::Identity(), 0.5 * (hi - lo)}),
              kExact);
  }
}

TEST(ClosestPointsDegenerate, SegmentInsideAndThroughABox) {
  const Box b{{0, 0, 0}, Eigen::Matrix3d::Identity(), {1, 0.5, 0.25}};
  ClosestPoints c = closest_points(Segment{{-0.5, 0, 0}, {0.5, 0.1, 0.1}}, b);
  EXPECT_EQ(c.distance, 0.0);
  EXPECT_EQ(c.on_first, c.on_second);
  c = closest_points(Segment{{-3, 0.2, 0.1}, {3, 0.2, 0.1}}, b);  // through two faces
  EXPECT_EQ(c.distance, 0.0);
  EXPECT_LE(ref_point_box(c.on_first, b), 0.0);
}

TEST(ClosestPointsDegenerate, SegmentParallelToABoxFaceAndAlongAnAxis) {
  const Box b{{0, 0, 0}, Eigen::Matrix3d::Identity(), {1, 0.5, 0.25}};
  // Above the top face, parallel to it: every point of the overlap is a minimiser.
  ClosestPoints c = closest_points(Segment{{-0.5, 0, 0.75}, {0.5, 0, 0.75}}, b);
  EXPECT_NEAR(c.distance, 0.5, 1e-15);
  // Beside an edge, along the axis (d_y = d_z = 0).
  c = closest_points(Segment{{-3, 1.5, 1.25}, {3, 1.5, 1.25}}, b);
  EXPECT_NEAR(c.distance, std::sqrt(2.0), 1e-15);
  // A point segment near a corner.
  c = closest_points(Segment{{2, 1.5, 1.25}, {2, 1.5, 1.25}}, b);
  EXPECT_NEAR(c.distance, std::sqrt(3.0), 1e-15);
  EXPECT_NEAR((c.on_second - Vec3(1, 0.5, 0.25)).norm(), 0.0, 1e-15);
}

TEST(ClosestPointsDegenerate, FlatAndPointBoxes) {
  Rng rng(109);
  for (int i = 0; i < 500; ++i) {
    const Segment s = random_segment(rng);
    const Vec3 c = rng.vec3(0.5);
    // A point box is the point.
    EXPECT_NEAR(closest_points(s, Box{c, rng.rotation(), Vec3::Zero()}).distance,
                closest_points(s, c).distance, 1e-12);
    // A flat box is its rectangle: two triangles.
    const Eigen::Matrix3d r = rng.rotation();
    const Box flat{c, r, Vec3(0.4, 0.3, 0.0)};
    const Vec3 u = r.col(0) * 0.4, v = r.col(1) * 0.3;
    const double tri =
        std::min(closest_points(s, Triangle{c - u - v, c + u - v, c + u + v}).distance,
                 closest_points(s, Triangle{c - u - v, c + u + v, c - u + v}).distance);
    EXPECT_NEAR(closest_points(s, flat).distance, tri, 1e-12) << i;
  }
}

// Translational penetration depth of a segment into a box: the smallest
// overlap of the projections over every direction. Checked against that
// minimum over 20 000 directions (an upper bound that converges to it) and
// against FCL's EPA (exact here: the shapes are polytopes).
TEST(PenetrationDepthSegmentBox, MatchesDenseDirectionsAndFcl) {
  testing::Rng rng(1515);
  // Fibonacci directions on the half sphere (overlap(u) = overlap(-u)).
  std::vector<Vec3> dirs;
  const int kDirs = 20000;
  for (int i = 0; i < kDirs; ++i) {
    const double z = (i + 0.5) / kDirs, r = std::sqrt(1.0 - z * z), phi = i * 2.399963229728653;
    dirs.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  const int n = testing::test_count(200);
  int overlapping = 0;
  double worst_fcl = 0.0, worst_dense = 0.0;
  for (int i = 0; i < n; ++i) {
    const Box b{rng.vec3(0.5), rng.rotation(),
                Vec3(rng.uniform(0.05, 0.4), rng.uniform(0.05, 0.4), rng.uniform(0.05, 0.4))};
    const Segment s{b.center + b.rotation * b.half_extents.cwiseProduct(rng.vec3(1.3)),
                    b.center + b.rotation * b.half_extents.cwiseProduct(rng.vec3(1.3))};
    const double depth = penetration_depth(s, b);
    if (closest_points(s, b).distance > 0.0) {
      EXPECT_EQ(depth, 0.0) << i;
      continue;
    }
    ++overlapping;
    const Vec3 m = 0.5 * (s.a + s.b) - b.center, e = 0.5 * (s.b - s.a);
    const auto overlap = [&](const Vec3& u) {
      return b.half_extents.dot((b.rotation.transpose() * u).cwiseAbs()) + std::abs(u.dot(e)) -
             std::abs(u.dot(m));
    };
    double dense = std::numeric_limits<double>::infinity();
    for (const Vec3& u : dirs) dense = std::min(dense, overlap(u));
    EXPECT_LE(depth, dense + 1e-12) << i;  // no direction separates with less
    worst_dense = std::max(worst_dense, dense - depth);
    const double fcl = testing::fcl_segment_box_signed(s, b);
    worst_fcl = std::max(worst_fcl, std::abs(fcl + depth));
    EXPECT_NEAR(-fcl, depth, 1e-4) << i;
  }
  EXPECT_GT(overlapping, n / 4);
  EXPECT_LT(worst_dense, 1e-2);  // sampling bounds a kinked minimum from above only
  std::printf("%d overlapping of %d: worst gap to 20 000 directions %.3g m, to FCL %.3g m\n",
              overlapping, n, worst_dense, worst_fcl);
}

TEST(PenetrationDepthDegenerate, PointsAxesFacesAndSignedClearance) {
  const Box b{Vec3(1.0, 2.0, 3.0), Eigen::Matrix3d::Identity(), Vec3(0.3, 0.2, 0.1)};
  // A point: its distance to the nearest face.
  EXPECT_NEAR(penetration_depth({b.center, b.center}, b), 0.1, 1e-15);
  EXPECT_NEAR(penetration_depth({b.center + Vec3(0.25, 0, 0), b.center + Vec3(0.25, 0, 0)}, b),
              0.05, 1e-15);
  // Through the box along x, longer than it: out sideways (z, the thinnest).
  EXPECT_NEAR(penetration_depth({b.center - Vec3(2, 0, 0), b.center + Vec3(2, 0, 0)}, b), 0.1,
              1e-15);
  // On a face: 0; just outside: 0.
  const Vec3 top = b.center + Vec3(0, 0, 0.1);
  EXPECT_NEAR(penetration_depth({top - Vec3(0.1, 0, 0), top + Vec3(0.1, 0, 0)}, b), 0.0, 1e-15);
  EXPECT_EQ(penetration_depth({top + Vec3(0, 0, 1e-9), top + Vec3(0.1, 0, 1e-9)}, b), 0.0);
  // Signed clearance: continuous through the surface, -radius - depth inside.
  const double r = 0.05;
  for (const double z : {0.2, 0.051, 0.05, 0.0, -0.03}) {
    const Segment s{top + Vec3(-0.1, 0, z), top + Vec3(0.1, 0, z)};
    EXPECT_NEAR(signed_clearance(s, r, Obstacle(b)), z - r, 1e-12) << z;
  }
  // Solids: sphere and capsule by their centre and axis.
  const Segment link{Vec3(0, 0, 0), Vec3(1, 0, 0)};
  EXPECT_NEAR(signed_clearance(link, 0.1, Obstacle(Sphere{Vec3(0.5, 0.05, 0), 0.2})), -0.25, 1e-12);
  EXPECT_NEAR(
      signed_clearance(link, 0.1, Obstacle(Capsule{{Vec3(0.5, -1, 0.1), Vec3(0.5, 1, 0.1)}, 0.1})),
      -0.1, 1e-12);
  // Surfaces have no inside: at least -radius.
  EXPECT_NEAR(
      signed_clearance(link, 0.1,
                       Obstacle(Triangle{Vec3(0.5, -1, -1), Vec3(0.5, 1, -1), Vec3(0.5, 0, 1)})),
      -0.1, 1e-12);
}

TEST(BoxTriangles, CoverTheSurfaceWithOutwardNormals) {
  Rng rng(110);
  for (int i = 0; i < 200; ++i) {
    const Box b{rng.vec3(), rng.rotation(), rng.vec3(0.5).cwiseAbs() + Vec3::Constant(0.01)};
    const auto tris = box_triangles(b);
    double area = 0.0;
    for (const Triangle& t : tris) {
      const Vec3 n = (t.b - t.a).cross(t.c - t.a);
      area += 0.5 * n.norm();
      EXPECT_GT(n.dot((t.a + t.b + t.c) / 3.0 - b.center), 0.0);
      for (const Vec3* v : {&t.a, &t.b, &t.c}) EXPECT_LE(ref_point_box(*v, b), 1e-12);
    }
    const Vec3& h = b.half_extents;
    EXPECT_NEAR(area, 8.0 * (h.x() * h.y() + h.y() * h.z() + h.z() * h.x()), 1e-12);
    // Outside the box its surface is as far as the solid.
    const Segment s{b.center + 3.0 * rng.unit(), b.center + 3.0 * rng.unit() + rng.vec3(0.2)};
    EXPECT_NEAR(testing::brute_force_closest(s, tris).distance, closest_points(s, b).distance,
                1e-12);
  }
}

}  // namespace
}  // namespace dangerfield
