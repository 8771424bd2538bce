// Closest-point primitives for the wire model of the robot and the obstacle
// primitives of the person (paper eqs. 8-12).
//
// Conventions: all lengths in metres, one common frame for both arguments.
// Every routine is noexcept, allocation-free and real-time safe. The first
// argument is always the robot link (a segment or capsule); the result gives
// the witness point on each side and the link parameter s in [0, 1].
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace dangerfield {

using Vec3 = Eigen::Vector3d;

/// The set {a + s (b - a) : s in [0, 1]}; a == b is a valid (point) segment.
struct Segment {
  Vec3 a;
  Vec3 b;
};

/// The set {a + u (b - a) + v (c - a) : u, v >= 0, u + v <= 1}; collinear or
/// coincident vertices are valid (the triangle degenerates to a segment/point).
struct Triangle {
  Vec3 a;
  Vec3 b;
  Vec3 c;
};

/// Solid ball; radius >= 0 (metres).
struct Sphere {
  Vec3 center;
  double radius;
};

/// Solid capsule: the points within `radius` (>= 0, metres) of `axis`.
struct Capsule {
  Segment axis;
  double radius;
};

/// Axis-aligned box {x : lo <= x <= hi} (component-wise; lo <= hi), solid.
struct Aabb {
  Vec3 lo;
  Vec3 hi;
};

/// Solid oriented box: the points c + R x with |x_k| <= half_extents_k, for
/// a rotation R (columns: the box axes in the common frame) and half extents
/// >= 0 (metres). Zero extents are valid (a face, an edge, a point).
struct Box {
  Vec3 center;
  Eigen::Matrix3d rotation;
  Vec3 half_extents;
};

/// Result of a closest-point query between a first shape (the link) and a
/// second shape (the obstacle).
struct ClosestPoints {
  double distance;  ///< Euclidean distance between the sets, >= 0 (0 if they touch or overlap).
  Vec3 on_first;    ///< Witness on the first shape.
  Vec3 on_second;   ///< Witness on the second shape; equals on_first when distance == 0.
  double s;         ///< Parameter of the witness along the first shape's segment, in [0, 1].
};

/// Point on segment closest to p. Zero-length segment: s = 0.
ClosestPoints closest_points(const Segment& segment, const Vec3& point) noexcept;

/// Segment-segment (eq. 9). Ericson, Real-Time Collision Detection (2005),
/// Sec. 5.1.9, with explicit zero-length and parallel branches. For parallel
/// (incl. collinear) segments the pair returned is the one with the smallest
/// first-segment parameter among the minimisers that the clamping reaches.
ClosestPoints closest_points(const Segment& first, const Segment& second) noexcept;

/// Segment-triangle (eq. 12). If the segment pierces or lies in the triangle
/// the distance is 0; otherwise the minimum is attained at a segment end point
/// against the triangle (Ericson Sec. 5.1.5) or at the segment against one of
/// the three triangle edges (Ericson Sec. 5.1.10). Degenerate (zero-area)
/// triangles are handled as their longest edge.
ClosestPoints closest_points(const Segment& segment, const Triangle& triangle) noexcept;

/// Segment-sphere: the segment point closest to the centre, then the sphere's
/// surface point towards it. Intersecting shapes: distance 0, both witnesses
/// at the segment point inside the ball.
ClosestPoints closest_points(const Segment& segment, const Sphere& sphere) noexcept;

/// Segment-capsule (a limb of the person): segment against the capsule's
/// axis, then the capsule's surface point towards the segment. Intersecting
/// shapes: distance 0, both witnesses at the segment point.
ClosestPoints closest_points(const Segment& segment, const Capsule& capsule) noexcept;

/// Segment-box, exact. Intersecting shapes (slab clipping, Ericson Sec.
/// 5.3.3): distance 0, both witnesses at the middle of the segment's part
/// inside the box (continuous under motion). Otherwise the squared distance of the segment point at
/// s to the box is a convex, C1, piecewise quadratic function of s with at most 6 break points
/// (where a coordinate crosses a face plane): its slope is piecewise linear and monotone, so the
/// minimiser is found by walking the sorted break points to the sign change of the slope and
/// interpolating.
ClosestPoints closest_points(const Segment& segment, const Aabb& box) noexcept;
/// The same in the box's frame (the rotation must be orthonormal).
ClosestPoints closest_points(const Segment& segment, const Box& box) noexcept;

/// Translational penetration depth of a segment into a box (m): the length
/// of the shortest translation that separates them, 0 if they do not
/// intersect. By the separating axis theorem on the Minkowski difference (a
/// polytope with face normals the 3 box axes and the 3 box axes x the
/// segment's direction; Ericson Sec. 5.2.1): the smallest overlap of the
/// projections on those axes. Real-time safe.
double penetration_depth(const Segment& segment, const Box& box) noexcept;

/// A capsule's query from its axis query: the distance shrunk by the radius
/// and the first witness moved onto the capsule's surface (distance 0 and
/// coincident witnesses when the shapes overlap).
ClosestPoints inflate(const ClosestPoints& axis_query, double radius) noexcept;

/// Capsule against any of the shapes above: the axis query, inflated.
ClosestPoints closest_points(const Capsule& capsule, const Vec3& point) noexcept;
ClosestPoints closest_points(const Capsule& capsule, const Segment& segment) noexcept;
ClosestPoints closest_points(const Capsule& capsule, const Triangle& triangle) noexcept;
ClosestPoints closest_points(const Capsule& capsule, const Sphere& sphere) noexcept;
ClosestPoints closest_points(const Capsule& capsule, const Box& box) noexcept;

/// A finite proper rotation: R R^T = I to 1e-6 (Frobenius) and det R > 0. The
/// one check for targets, waypoints and box orientations. Real-time safe.
bool is_rotation(const Eigen::Matrix3d& r) noexcept;

/// Point of a triangle closest to p (Ericson Sec. 5.1.5, Voronoi regions);
/// degenerate triangles fall back to their longest edge.
Vec3 closest_point_on_triangle(const Triangle& triangle, const Vec3& p) noexcept;

/// True if the segment meets the triangle at a point where it crosses the
/// triangle's plane (non-coplanar case); `hit` receives the point and `s` its
/// segment parameter. Coplanar configurations return false (the edge tests of
/// closest_points() cover them).
bool segment_crosses_triangle(const Segment& segment, const Triangle& triangle, Vec3* hit,
                              double* s) noexcept;

}  // namespace dangerfield
