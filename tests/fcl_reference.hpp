// FCL 0.7 equivalents of our closest-point queries, used as the reference in
// tests and as the baseline in benchmarks (the same calls in both places).
#pragma once

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/capsule_capsule.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/sphere_capsule.h>
#include <fcl/narrowphase/detail/primitive_shape_algorithm/triangle_distance.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <limits>
#include <memory>
#include <span>
#include <vector>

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

/// Segment-box: FCL's GJK distance (libccd, tolerance 1e-13) between a
/// capsule of radius 0 and the box. (FCL's own GJK, GST_INDEP, erred by
/// 3.5e-4 m in 1 of 100 random cases; libccd agrees with us to 2e-13.)
inline FclResult fcl_segment_box(const Segment& s, const Box& box, bool signed_distance = false) {
  const auto seg = std::make_shared<fcl::Capsuled>(0.0, std::max((s.b - s.a).norm(), 1e-300));
  const auto b = std::make_shared<fcl::Boxd>(2.0 * box.half_extents);
  fcl::Transform3d tb = fcl::Transform3d::Identity();
  tb.translation() = box.center;
  tb.linear() = box.rotation;
  const fcl::CollisionObjectd o1(seg, capsule_pose(s)), o2(b, tb);
  fcl::DistanceRequestd request(true);
  request.enable_signed_distance = signed_distance;
  request.gjk_solver_type = fcl::GST_LIBCCD;
  request.distance_tolerance = signed_distance ? 1e-10 : 1e-13;
  fcl::DistanceResultd result;
  fcl::distance(&o1, &o2, request, result);
  return {signed_distance ? result.min_distance : std::max(0.0, result.min_distance),
          result.nearest_points[0], result.nearest_points[1]};
}

/// Signed segment-box distance by FCL (GJK, then EPA when they overlap: the
/// negative of the translational penetration depth).
inline double fcl_segment_box_signed(const Segment& s, const Box& box) {
  return fcl_segment_box(s, box, true).distance;
}

/// Segment to a set of triangles by FCL's triangle distance over every one
/// (the tests' reference for meshes). With the segment as the degenerate
/// triangle (a, b, b) PQP's routine is not always right: against a box's
/// triangles it missed the minimum once in 100 000 cases and reported a
/// false contact once in 300 000; the fixed-seed cases of the tests are clear.
inline FclResult fcl_segment_triangles(const Segment& s, std::span<const Triangle> tris) {
  FclResult best{std::numeric_limits<double>::infinity(), s.a, s.a};
  for (const Triangle& t : tris) {
    const FclResult r = fcl_segment_triangle(s, t);
    if (r.distance < best.distance) best = r;
  }
  return best;
}

/// A triangle mesh in FCL: an OBBRSS hierarchy over the triangles, queried
/// with FCL's mesh-mesh distance (PQP triangle distances) against the segment
/// as a one-triangle mesh (a, b, b); distance to the surface. The benchmarks'
/// baseline (the same degenerate-triangle caveat).
class FclMesh {
 public:
  explicit FclMesh(std::span<const Triangle> tris) : model_(make(tris)), object_(model_) {}

  FclResult distance(const Segment& s) const {
    const Triangle as_triangle{s.a, s.b, s.b};
    const auto seg = make(std::span<const Triangle>(&as_triangle, 1));
    const fcl::CollisionObjectd seg_object(seg);
    fcl::DistanceRequestd request(true);
    fcl::DistanceResultd result;
    fcl::distance(&seg_object, &object_, request, result);
    return {std::max(0.0, result.min_distance), result.nearest_points[0], result.nearest_points[1]};
  }

 private:
  static std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> make(std::span<const Triangle> tris) {
    std::vector<fcl::Vector3d> points;
    std::vector<fcl::Triangle> faces;
    for (const Triangle& t : tris) {
      const auto k = points.size();
      points.insert(points.end(), {t.a, t.b, t.c});
      faces.emplace_back(k, k + 1, k + 2);
    }
    auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
    model->beginModel();
    model->addSubModel(points, faces);
    model->endModel();
    return model;
  }
  std::shared_ptr<fcl::BVHModel<fcl::OBBRSSd>> model_;
  fcl::CollisionObjectd object_;
};

}  // namespace dangerfield::testing
