#include "dangerfield/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "target_clones.hpp"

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

// Longest edge of a triangle; for a degenerate triangle it spans the whole set.
Segment longest_edge(const Triangle& t) noexcept {
  const double ab = (t.b - t.a).squaredNorm();
  const double bc = (t.c - t.b).squaredNorm();
  const double ca = (t.a - t.c).squaredNorm();
  if (ab >= bc && ab >= ca) return {t.a, t.b};
  if (bc >= ca) return {t.b, t.c};
  return {t.c, t.a};
}

// Degenerate when the squared area term nn = |ab x ac|^2 is tiny against
// (|ab|^2 + |ac|^2)^2 / 4 (>= the squared longest edge squared, up to 4x).
bool is_degenerate(double nn, double ab2, double ac2) noexcept {
  const double lsum = ab2 + ac2;
  return nn <= 0.25 * kDegenerateArea * lsum * lsum;
}

bool is_degenerate(const Triangle& t) noexcept {
  const Vec3 ab = t.b - t.a, ac = t.c - t.a;
  return is_degenerate(ab.cross(ac).squaredNorm(), ab.squaredNorm(), ac.squaredNorm());
}

// Grow the second shape of a query by `radius` (a ball around a point, a
// capsule around a segment): its witness moves towards the first shape.
ClosestPoints inflate_second(const ClosestPoints& c, double radius) noexcept {
  if (c.distance <= radius) return {0.0, c.on_first, c.on_first, c.s};
  const Vec3 towards = (c.on_first - c.on_second) / c.distance;
  return {c.distance - radius, c.on_first, c.on_second + radius * towards, c.s};
}

// Parameters (s, t) of a closest pair of the segments p1 + s d1 and p2 + t d2
// (a = |d1|^2, e = |d2|^2 given). Ericson Sec. 5.1.9 with explicit
// zero-length and parallel branches.
struct SegmentParams {
  double s;
  double t;
};

// The general (non-parallel, non-zero-length) case of segment_params(), with
// b = d1.d2, c = d1.r, f = d2.r, denom = a e - b^2 > 0, r = p1 - p2: the
// unconstrained line-line minimiser, clamp s, solve t; if t was clamped,
// re-solve s. One division (1/e and 1/denom from 1/(e denom)) and branch-free
// selects: the outcomes are cheap, mispredictions are not.
inline SegmentParams segment_params_general(double b, double c, double e, double f, double denom,
                                            double inv_a) noexcept {
  const double inv = 1.0 / (e * denom);
  const double s_free = clamp01((b * f - c * e) * e * inv);
  const double t_free = (b * s_free + f) * denom * inv;
  const double s_t0 = clamp01(-c * inv_a), s_t1 = clamp01((b - c) * inv_a);
  return {t_free < 0.0 ? s_t0 : (t_free > 1.0 ? s_t1 : s_free), clamp01(t_free)};
}

inline SegmentParams segment_params(const Vec3& p1, const Vec3& d1, double a, double inv_a,
                                    const Vec3& p2, const Vec3& d2, double e) noexcept {
  const Vec3 r = p1 - p2;
  const double f = d2.dot(r);
  // Zero-length cases: point-point, point-segment, segment-point.
  if (a <= kZeroLengthSq && e <= kZeroLengthSq) return {0.0, 0.0};
  if (a <= kZeroLengthSq) return {0.0, clamp01(f / e)};
  const double c = d1.dot(r);
  if (e <= kZeroLengthSq) return {clamp01(-c * inv_a), 0.0};

  const double b = d1.dot(d2);
  const double denom = a * e - b * b;  // = a e sin^2(angle) >= 0
  if (denom <= kParallelSin2 * a * e) {
    // Parallel or collinear: a minimiser has an end point of one segment; take
    // the best of the four end-point projections.
    const SegmentParams cand[4] = {{clamp01(-c * inv_a), 0.0},
                                   {clamp01((b - c) * inv_a), 1.0},
                                   {0.0, clamp01(f / e)},
                                   {1.0, clamp01((b + f) / e)}};
    SegmentParams best = cand[0];
    double best_d2 = (r + best.s * d1 - best.t * d2).squaredNorm();
    for (int i = 1; i < 4; ++i) {
      const double dd = (r + cand[i].s * d1 - cand[i].t * d2).squaredNorm();
      if (dd < best_d2) best_d2 = dd, best = cand[i];
    }
    return best;
  }

  return segment_params_general(b, c, e, f, denom, inv_a);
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
  const double a = d1.squaredNorm();
  const SegmentParams st = segment_params(first.a, d1, a, a > kZeroLengthSq ? 1.0 / a : 0.0,
                                          second.a, d2, d2.squaredNorm());
  return make(first.a + st.s * d1, second.a + st.t * d2, st.s);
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

// Compiled twice on x86-64 and picked at load time (GCC function multi-
// versioning): AVX2 + FMA where the CPU has them, baseline SSE2 elsewhere.
DANGERFIELD_X86_CLONES
ClosestPoints closest_points(const Segment& seg, const Triangle& tri) noexcept {
  const Vec3 ab = tri.b - tri.a, ac = tri.c - tri.a, bc = tri.c - tri.b;
  const Vec3 n = ab.cross(ac);
  const double nn = n.squaredNorm();  // = |ab|^2 |ac|^2 - (ab.ac)^2
  const double d00 = ab.squaredNorm(), d11 = ac.squaredNorm(), d01 = ab.dot(ac);
  if (is_degenerate(nn, d00, d11)) return closest_points(seg, longest_edge(tri));

  // Barycentric coordinates (times nn) of the end points' projections, from
  // the dot products of ap = a - A and d = b - a with ab and ac; those of any
  // point of the segment interpolate them linearly.
  const Vec3 d = seg.b - seg.a, ap = seg.a - tri.a;
  const double p0 = ap.dot(ab), p1 = ap.dot(ac), dab = d.dot(ab), dac = d.dot(ac);
  const auto bary = [&](double q0, double q1) {
    return Eigen::Vector2d(d11 * q0 - d01 * q1, d00 * q1 - d01 * q0);
  };
  const auto inside = [&](const Eigen::Vector2d& vw) {
    return vw[0] >= 0.0 && vw[1] >= 0.0 && vw[0] + vw[1] <= nn;
  };
  const double da = ap.dot(n), db = da + d.dot(n);
  const Eigen::Vector2d ba = bary(p0, p1), bb = bary(p0 + dab, p1 + dac);

  // Crossing the plane inside the triangle: distance 0.
  if (((da <= 0.0 && db >= 0.0) || (da >= 0.0 && db <= 0.0)) && da != db) {
    const double t = da / (da - db);
    if (inside(ba + t * (bb - ba))) {
      const Vec3 x = seg.a + t * d;
      return {0.0, x, x, t};
    }
  }

  // End points whose projection falls in the face; if both do (same side),
  // the nearer end point is the answer, as |signed distance| is linear in s.
  const bool in_a = inside(ba), in_b = inside(bb);
  double best = std::numeric_limits<double>::infinity();
  ClosestPoints out{};
  if (in_a || in_b) {
    const double inv_nn = 1.0 / nn;
    if (in_a) {
      best = da * da * inv_nn;
      out = {0.0, seg.a, seg.a - (da * inv_nn) * n, 0.0};
    }
    if (in_b && db * db * inv_nn < best) {
      best = db * db * inv_nn;
      out = {0.0, seg.b, seg.b - (db * inv_nn) * n, 1.0};
    }
  }
  if (!(in_a && in_b)) {
    const double dd = d.squaredNorm();
    if (dd <= kZeroLengthSq) {
      // A point: its closest point on the boundary (the face case was done above).
      const Vec3 y = closest_point_on_triangle(tri, seg.a);
      const double dist2 = (seg.a - y).squaredNorm();
      if (dist2 < best) best = dist2, out = {0.0, seg.a, y, 0.0};
    } else {
      // An edge can hold the witness only if part of the segment projects to
      // its outer side (the closest point of a convex polygon to an outside
      // point lies on an edge that faces it); the side is linear along the
      // segment, so the end points decide. Coordinates: v of b, w of c.
      const double inv_dd = 1.0 / dd, dap = d.dot(ap);
      int winner = -1;
      SegmentParams w{};
      // Segment against edge start + t g, with r = a - start and the products
      // e = |g|^2, f = g.r, c = d.r, b = d.g (reused from above where exact).
      const auto edge = [&](int k, const Vec3& start, const Vec3& g, const Vec3& r, double e,
                            double f, double c, double b) {
        const double denom = dd * e - b * b;
        const SegmentParams x = denom <= kParallelSin2 * dd * e
                                    ? segment_params(seg.a, d, dd, inv_dd, start, g, e)
                                    : segment_params_general(b, c, e, f, denom, inv_dd);
        const double dist2 = (r + x.s * d - x.t * g).squaredNorm();
        if (dist2 < best) best = dist2, w = x, winner = k;
      };
      if (ba[1] < 0.0 || bb[1] < 0.0) edge(0, tri.a, ab, ap, d00, p0, dap, dab);
      if (ba[0] + ba[1] > nn || bb[0] + bb[1] > nn) {
        const Vec3 r = seg.a - tri.b;
        edge(1, tri.b, bc, r, bc.squaredNorm(), bc.dot(r), d.dot(r), d.dot(bc));
      }
      if (ba[0] < 0.0 || bb[0] < 0.0)
        edge(2, tri.c, -ac, seg.a - tri.c, d11, d11 - p1, dap - dac, -dac);
      if (winner >= 0) {
        const Vec3& start = winner == 0 ? tri.a : winner == 1 ? tri.b : tri.c;
        const Vec3 g = winner == 0 ? ab : winner == 1 ? bc : Vec3(-ac);
        out = {0.0, seg.a + w.s * d, start + w.t * g, w.s};
      }
    }
  }
  out.distance = std::sqrt(best);
  return out;
}

ClosestPoints closest_points(const Segment& seg, const Sphere& sphere) noexcept {
  return inflate_second(closest_points(seg, sphere.center), sphere.radius);
}

ClosestPoints closest_points(const Segment& segment, const Capsule& capsule) noexcept {
  return inflate_second(closest_points(segment, capsule.axis), capsule.radius);
}

ClosestPoints closest_points(const Segment& seg, const Aabb& box) noexcept {
  const Vec3 d = seg.b - seg.a;
  // Intersecting: the middle of the segment's part in the box (slab
  // clipping), a witness that moves continuously with the shapes.
  double t0 = 0.0, t1 = 1.0;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0) {
      if (seg.a[k] < box.lo[k] || seg.a[k] > box.hi[k]) t0 = 2.0;  // outside this slab
      continue;
    }
    double u0 = (box.lo[k] - seg.a[k]) / d[k], u1 = (box.hi[k] - seg.a[k]) / d[k];
    if (u0 > u1) std::swap(u0, u1);
    t0 = std::max(t0, u0);
    t1 = std::min(t1, u1);
  }
  if (t0 <= t1) {
    const double s = 0.5 * (t0 + t1);
    const Vec3 mid = seg.a + s * d;
    return {0.0, mid, mid, s};
  }
  // Half the slope of the squared distance at s: sum_k d_k (x_k - clamp(x_k)).
  const auto slope = [&](double s) {
    double g = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double x = seg.a[k] + s * d[k];
      g += d[k] * (x - std::clamp(x, box.lo[k], box.hi[k]));
    }
    return g;
  };
  // Break points inside (0, 1), then 1; sorted (at most 7: insertion sort).
  double breaks[7];
  int n = 0;
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0) continue;
    for (const double plane : {box.lo[k], box.hi[k]}) {
      const double t = (plane - seg.a[k]) / d[k];
      if (t > 0.0 && t < 1.0) breaks[n++] = t;
    }
  }
  breaks[n++] = 1.0;
  for (int i = 1; i < n; ++i)
    for (int j = i; j > 0 && breaks[j - 1] > breaks[j]; --j) std::swap(breaks[j - 1], breaks[j]);
  // The first sign change of the slope; it is linear between break points.
  double s = 0.0, s_prev = 0.0, g_prev = slope(0.0);
  if (g_prev < 0.0) {
    s = 1.0;
    for (int i = 0; i < n; ++i) {
      const double g = slope(breaks[i]);
      if (g >= 0.0) {
        s = s_prev + (breaks[i] - s_prev) * (-g_prev / (g - g_prev));
        break;
      }
      s_prev = breaks[i];
      g_prev = g;
    }
  }
  const Vec3 p = seg.a + s * d;
  return make(p, p.cwiseMax(box.lo).cwiseMin(box.hi), s);
}

ClosestPoints closest_points(const Segment& seg, const Box& box) noexcept {
  // In the box frame the box is the AABB [-h, h]; witnesses mapped back.
  const Eigen::Matrix3d rt = box.rotation.transpose();
  const Segment local{rt * (seg.a - box.center), rt * (seg.b - box.center)};
  const ClosestPoints c = closest_points(local, Aabb{-box.half_extents, box.half_extents});
  const Vec3 on_first = seg.a + c.s * (seg.b - seg.a);
  if (c.distance == 0.0) return {0.0, on_first, on_first, c.s};
  return make(on_first, box.center + box.rotation * c.on_second, c.s);
}

double penetration_depth(const Segment& seg, const Box& box) noexcept {
  // In the box frame: the segment's centre m and half vector e.
  const Eigen::Matrix3d rt = box.rotation.transpose();
  const Vec3 a = rt * (seg.a - box.center), b = rt * (seg.b - box.center);
  const Vec3 m = 0.5 * (a + b), e = 0.5 * (b - a);
  const Vec3& h = box.half_extents;
  double depth = std::numeric_limits<double>::infinity();
  // Overlap of the projections on a unit axis u; < 0: a separating axis.
  const auto overlap = [&](const Vec3& u) {
    return h.dot(u.cwiseAbs()) + std::abs(u.dot(e)) - std::abs(u.dot(m));
  };
  for (int k = 0; k < 3; ++k) {
    depth = std::min(depth, overlap(Vec3::Unit(k)));
    // An edge axis parallel to the segment adds nothing (a face axis covers it).
    const Vec3 u = Vec3::Unit(k).cross(e);
    if (u.norm() > 1e-12 * e.norm()) depth = std::min(depth, overlap(u.normalized()));
  }
  return std::max(0.0, depth);
}

bool is_rotation(const Eigen::Matrix3d& r) noexcept {
  return r.allFinite() && (r * r.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
         r.determinant() > 0.0;
}

ClosestPoints inflate(const ClosestPoints& c, double radius) noexcept {
  if (c.distance <= radius) return {0.0, c.on_second, c.on_second, c.s};
  const Vec3 towards = (c.on_second - c.on_first) / c.distance;
  return {c.distance - radius, c.on_first + radius * towards, c.on_second, c.s};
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
ClosestPoints closest_points(const Capsule& capsule, const Box& box) noexcept {
  return inflate(closest_points(capsule.axis, box), capsule.radius);
}

}  // namespace dangerfield
