// FCL 0.7 equivalents of our closest-point queries, used as the reference in
// tests and as the baseline in benchmarks (the same calls in both places).
#pragma once

#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/capsule_capsule.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/sphere_capsule.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/triangle_distance.h>

#include <algorithm>

#include "dangerfield/geometry.hpp"

namespace dangerfield::testing {

struct FclResult {
  double distance;
  Vec3 on_first;
  Vec3 on_second;
};

/// Capsule of radius r around a segment, as FCL wants it: a local z axis.
inline fcl::Transform3d capsule_pose(const Segment& s) {
  fcl::Transform3d t = fcl::Transform3d::Identity();
  const Vec3 d = s.b - s.a;
  t.translation() = 0.5 * (s.a + s.b);
  if (d.norm() > 0.0)
    t.linear() = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), d).toRotationMatrix();
  return t;
}

/// Segment-segment: FCL's closed-form capsule-capsule distance with radius 0.
inline FclResult fcl_segment_segment(const Segment& s1, const Segment& s2) {
  const fcl::Capsuled c1(0.0, (s1.b - s1.a).norm()), c2(0.0, (s2.b - s2.a).norm());
  FclResult r{};
  fcl::detail::capsuleCapsuleDistance(c1, capsule_pose(s1), c2, capsule_pose(s2), &r.distance,
                                      &r.on_first, &r.on_second);
  return r;
}

/// Segment-capsule: FCL's capsule-capsule distance with radii 0 and r (FCL
/// reports overlap as a negative distance: clamped to 0).
inline FclResult fcl_segment_capsule(const Segment& s, const Capsule& cap) {
  const fcl::Capsuled c1(0.0, (s.b - s.a).norm()), c2(cap.radius, (cap.axis.b - cap.axis.a).norm());
  FclResult r{};
  fcl::detail::capsuleCapsuleDistance(c1, capsule_pose(s), c2, capsule_pose(cap.axis), &r.distance,
                                      &r.on_first, &r.on_second);
  r.distance = std::max(0.0, r.distance);
  return r;
}

/// Segment-sphere (and segment-point with radius 0): FCL's sphere-capsule distance.
inline FclResult fcl_segment_sphere(const Segment& s, const Sphere& sphere) {
  const fcl::Capsuled c(0.0, (s.b - s.a).norm());
  const fcl::Sphered b(sphere.radius);
  fcl::Transform3d tb = fcl::Transform3d::Identity();
  tb.translation() = sphere.center;
  FclResult r{};
  // FCL returns false (and no points) when the shapes overlap.
  if (!fcl::detail::sphereCapsuleDistance(b, tb, c, capsule_pose(s), &r.distance, &r.on_second,
                                          &r.on_first))
    r.distance = 0.0;
  return r;
}

/// Segment-triangle: FCL's (PQP) triangle-triangle distance with the segment
/// as the degenerate triangle (a, b, b).
inline FclResult fcl_segment_triangle(const Segment& s, const Triangle& t) {
  FclResult r{};
  r.distance = fcl::detail::TriangleDistance<double>::triDistance(s.a, s.b, s.b, t.a, t.b, t.c,
                                                                  r.on_first, r.on_second);
  return r;
}

}  // namespace dangerfield::testing
