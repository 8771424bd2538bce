// Independent references for the danger field: adaptive Gauss-Legendre on
// the pieces between the integrands' kinks, and the integrands of docs/design.md
// sec. 2 written out naively.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "dangerfield/danger_field.hpp"

namespace dangerfield::testing {

// Adaptive Gauss-Legendre (order 20): halve until the two halves agree with
// the whole to an absolute tolerance (the same on every sub-interval, so that
// round-off cannot make it unreachable).
inline double gauss20(const std::function<double(double)>& f, double lo, double hi) {
  static const GaussLegendre rule(20);
  double sum = 0.0;
  for (std::size_t i = 0; i < rule.nodes.size(); ++i)
    sum += rule.weights[i] * f(lo + (hi - lo) * rule.nodes[i]);
  return sum * (hi - lo);
}

inline double adaptive_abs(const std::function<double(double)>& f, double a, double b, double whole,
                           double abs_tol, int depth) {
  const double m = 0.5 * (a + b);
  const double left = gauss20(f, a, m), right = gauss20(f, m, b);
  if (std::abs(whole - (left + right)) <= abs_tol || depth > 50) return left + right;
  return adaptive_abs(f, a, m, left, abs_tol, depth + 1) +
         adaptive_abs(f, m, b, right, abs_tol, depth + 1);
}

/// Relative tolerance `tol` of the integral over [a, b].
inline double adaptive(const std::function<double(double)>& f, double a, double b, double tol) {
  const double whole = gauss20(f, a, b);
  return adaptive_abs(f, a, b, whole, 0.01 * tol * std::max(std::abs(whole), 1e-300), 0);
}

// Where the integrands are not smooth: the foot of the perpendicular and the
// ends of the clamp interval |d(s)| < d_min (found by bisection, independently
// of the library's quadratic), so that the reference integrates smooth pieces.
inline std::vector<double> kinks(const Segment& l, const Vec3& r, double d_min) {
  const Vec3 e = l.b - l.a;
  const auto dist = [&](double s) { return (r - l.a - s * e).norm(); };
  const double foot = std::clamp((r - l.a).dot(e) / e.squaredNorm(), 0.0, 1.0);
  std::vector<double> k{0.0, foot};
  if (dist(foot) < d_min) {
    for (const double end : {0.0, 1.0}) {
      if (dist(end) <= d_min) continue;
      double in = foot, out = end;  // dist(in) < d_min < dist(out)
      for (int i = 0; i < 200; ++i) {
        const double m = 0.5 * (in + out);
        (dist(m) < d_min ? in : out) = m;
      }
      k.push_back(in);
    }
  }
  k.push_back(1.0);
  std::sort(k.begin(), k.end());
  return k;
}

// Where |v(s)| = |(1 - s) va + s vb| is smallest (ternary search): a kink of
// the kinetic integrand when it is near zero.
inline std::vector<double> with_velocity_kink(std::vector<double> k, const Vec3& va,
                                              const Vec3& vb) {
  double lo = 0.0, hi = 1.0;
  const auto speed = [&](double t) { return ((1 - t) * va + t * vb).norm(); };
  for (int i = 0; i < 200; ++i) {
    const double m1 = lo + (hi - lo) / 3, m2 = hi - (hi - lo) / 3;
    if (speed(m1) < speed(m2))
      hi = m2;
    else
      lo = m1;
  }
  k.push_back(0.5 * (lo + hi));
  std::sort(k.begin(), k.end());
  return k;
}

inline double adaptive_pieces(const std::function<double(double)>& f, const std::vector<double>& k,
                              double tol) {
  double sum = 0.0;
  for (std::size_t i = 0; i + 1 < k.size(); ++i)
    if (k[i + 1] > k[i]) sum += adaptive(f, k[i], k[i + 1], tol);
  return sum;
}

// The field integrands of docs/design.md sec. 2, written out naively.
inline double static_integrand(const Segment& l, const Vec3& r, const FieldParams& p, double s) {
  const double d = (r - (l.a + s * (l.b - l.a))).norm();
  return p.k1 / std::pow(std::max(d, p.d_min), p.lambda1);
}
inline double kinetic_integrand(const Segment& l, const Vec3& va, const Vec3& vb, const Vec3& r,
                                const FieldParams& p, double s) {
  const Vec3 d = r - (l.a + s * (l.b - l.a));
  const Vec3 v = (1 - s) * va + s * vb;
  if (v.norm() == 0.0) return 0.0;
  const double cosine = d.norm() > 0 ? d.dot(v) / (d.norm() * v.norm()) : 0.0;
  return p.k2 * std::pow(v.norm(), p.lambda2) * (1 + cosine) /
         std::pow(std::max(d.norm(), p.d_min), p.lambda3);
}

}  // namespace dangerfield::testing
