#include "dangerfield/danger_field.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "danger_field_kinetic.hpp"
#include "dangerfield/detail/assert.hpp"
#include "dangerfield/mesh.hpp"
#include "require.hpp"

namespace dangerfield {
namespace {

// Links shorter than this (m) are not part of the wire model.
constexpr double kMinLinkLength = 1e-9;

// x^y with the common integer exponents fast.
inline double power(double x, double y) noexcept {
  if (y == 0.0) return 1.0;
  if (y == 1.0) return x;
  if (y == 2.0) return x * x;
  if (y == 3.0) return x * x * x;
  return std::pow(x, y);
}

// Static field of a whole (sub-)segment in closed form, normalised parameter:
// F = int_0^1 |r - a - s (b - a)|^-l ds for l = 1 or 2, with dF/da, dF/db.
// Precondition: r is at distance > 0 from the segment.
struct ClosedForm {
  double value;
  Vec3 d_da;
  Vec3 d_db;
};

// l = 1: F = (1/L) ln((ra + rb + L) / (ra + rb - L)).
ClosedForm static_closed_form_1(const Vec3& a, const Vec3& b, const Vec3& r) noexcept {
  const Vec3 e = b - a;
  const double len = e.norm();
  const Vec3 ua = a - r, ub = b - r;
  const double ra = ua.norm(), rb = ub.norm();
  const Vec3 eh = e / len;
  const double n = ra + rb + len, d = ra + rb - len;
  const double log_ratio = std::log(n / d);
  const Vec3 ga = ua / ra, gb = ub / rb;
  ClosedForm f;
  f.value = log_ratio / len;
  f.d_da = (log_ratio / (len * len)) * eh + ((ga - eh) / n - (ga + eh) / d) / len;
  f.d_db = -(log_ratio / (len * len)) * eh + ((gb + eh) / n - (gb - eh) / d) / len;
  return f;
}

// l = 2: F = atan2(X, P) / X with X = |(r - a) x (b - a)| (= L h) and
// P = (r - a).(r - b); series in t = X / P where the direct form cancels.
ClosedForm static_closed_form_2(const Vec3& a, const Vec3& b, const Vec3& r) noexcept {
  const Vec3 ra = r - a, rb = r - b;
  const Vec3 c = ra.cross(b - a);
  const double x = c.norm();
  const double p = ra.dot(rb);
  double phi, dphi_dx;
  const double dphi_dp = -1.0 / (x * x + p * p);
  if (p > 0.0 && x < 0.1 * p) {
    // atan(t)/(tP) = (1/P) sum (-1)^k t^2k / (2k+1);
    // dphi/dX = (1/P^2) sum_{k>=1} (-1)^k (2k/(2k+1)) t^(2k-1).
    const double t = x / p, t2 = t * t;
    double term = 1.0, sum_phi = 0.0, sum_d = 0.0, tk = t;  // tk = t^(2k-1)
    for (int k = 0; k < 9; ++k) {
      const double sign = (k % 2 == 0) ? 1.0 : -1.0;
      sum_phi += sign * term / (2 * k + 1);
      term *= t2;
      if (k >= 1) {
        sum_d += sign * (2.0 * k / (2 * k + 1)) * tk;
        tk *= t2;
      }
    }
    phi = sum_phi / p;
    dphi_dx = sum_d / (p * p);
  } else {
    const double angle = std::atan2(x, p);
    phi = angle / x;
    dphi_dx = p / (x * (x * x + p * p)) - angle / (x * x);
  }
  ClosedForm f;
  f.value = phi;
  // dP/da = -(r - b), dP/db = -(r - a); dX/da = (r - b) x c^, dX/db = c^ x (r - a).
  f.d_da = -dphi_dp * rb;
  f.d_db = -dphi_dp * ra;
  if (x > 0.0) {
    const Vec3 ch = c / x;
    f.d_da += dphi_dx * rb.cross(ch);
    f.d_db += dphi_dx * ch.cross(ra);
  }
  return f;
}

}  // namespace

void FieldParams::validate() const {
  // Sane ranges: beyond them the field overflows double precision near a link.
  for (const auto& [value, name] : {std::pair{k1, "k1"}, std::pair{k2, "k2"}})
    detail::require(std::isfinite(value) && value > 0.0 && value <= 1e6, name,
                    "a number in (0, 1e6]", value);
  for (const auto& [value, name] : {std::pair{lambda1, "lambda1"}, std::pair{lambda2, "lambda2"},
                                    std::pair{lambda3, "lambda3"}})
    detail::require(std::isfinite(value) && value > 0.0 && value <= 10.0, name,
                    "an exponent in (0, 10]", value);
  detail::require(std::isfinite(d_min) && d_min >= 1e-4 && d_min <= 1.0, "d_min",
                  "a distance in [1e-4, 1] m", d_min);
  detail::require(quadrature_order >= 1 && quadrature_order <= 64, "quadrature_order",
                  "an integer in 1..64", quadrature_order);
}

GaussLegendre::GaussLegendre(int order)
    : nodes(static_cast<std::size_t>(order)), weights(nodes.size()) {
  // Newton's method on P_n from Chebyshev-like initial guesses; mapped to [0, 1].
  const int n = order;
  for (int i = 0; i < n; ++i) {
    double x = std::cos(M_PI * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int it = 0; it < 100; ++it) {
      double p0 = 1.0, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1.0);
      const double dx = p1 / dp;
      x -= dx;
      if (std::abs(dx) < 1e-16) break;
    }
    nodes[static_cast<std::size_t>(i)] = 0.5 * (1.0 + x);
    weights[static_cast<std::size_t>(i)] = 1.0 / ((1.0 - x * x) * dp * dp);
  }
}

namespace {

// The break points of a link's integrals in s: the ends, the clamp interval
// (s1, s2) where |d| < d_min, else the foot of the perpendicular, where the
// integrand peaks (inside the clamp, where the direction of d turns), and
// later the point where the speed along the link is least.
struct Breaks {
  std::array<double, 6> s{};
  int n = 0;
  double s1 = 0.0, s2 = 0.0;  // the clamp interval, if clamped
  bool clamped = false;
};

constexpr double kEdge = 1e-9;  // break points this close to an end are the end

Breaks clamp_and_foot(const Vec3& p, const Vec3& e, double l2, double d_min) noexcept {
  Breaks b;
  const double pe = p.dot(e);
  const double disc = pe * pe - l2 * (p.squaredNorm() - d_min * d_min);
  b.s[static_cast<std::size_t>(b.n++)] = 0.0;
  if (disc > 0.0) {
    const double root = std::sqrt(disc);
    b.s1 = std::clamp((pe - root) / l2, 0.0, 1.0);
    b.s2 = std::clamp((pe + root) / l2, 0.0, 1.0);
    b.clamped = b.s2 > b.s1;
  }
  const double foot = std::clamp(pe / l2, 0.0, 1.0);
  if (b.clamped) {
    // Snap clamp bounds within kEdge of the ends, so pieces stay classified.
    if (b.s1 <= kEdge) b.s1 = 0.0;
    if (b.s2 >= 1.0 - kEdge) b.s2 = 1.0;
    if (b.s1 > kEdge) b.s[static_cast<std::size_t>(b.n++)] = b.s1;
    if (foot > b.s1 + kEdge && foot < b.s2 - kEdge) b.s[static_cast<std::size_t>(b.n++)] = foot;
    if (b.s2 < 1.0 - kEdge) b.s[static_cast<std::size_t>(b.n++)] = b.s2;
  } else if (foot > kEdge && foot < 1.0 - kEdge) {
    b.s[static_cast<std::size_t>(b.n++)] = foot;
  }
  b.s[static_cast<std::size_t>(b.n++)] = 1.0;
  return b;
}

// The static part in closed form (l1 = 1 or 2) on the pieces between the
// breaks, the clamp's constant inside it, a midpoint rule on pieces too short
// for the closed form; adds the value and its end-point gradients to out.
void add_closed_static(const Segment& link, const Vec3& e, const Vec3& p, const Vec3& r, double len,
                       const Breaks& brk, const FieldParams& prm, LinkField& out) noexcept {
  const double clamp_sdf = prm.k1 / power(prm.d_min, prm.lambda1);
  for (int k = 0; k + 1 < brk.n; ++k) {
    const double s0 = brk.s[static_cast<std::size_t>(k)],
                 s1p = brk.s[static_cast<std::size_t>(k + 1)];
    const double w = s1p - s0;
    if (w * len < kMinLinkLength) {
      // Too short for the closed form (it would divide by ~0): midpoint rule,
      // which keeps the field continuous as the piece vanishes.
      const double dm = (p - (s0 + 0.5 * w) * e).norm();
      out.sdf += w * prm.k1 / power(std::max(dm, prm.d_min), prm.lambda1);
      continue;
    }
    if (brk.clamped && s0 >= brk.s1 && s1p <= brk.s2) {
      out.sdf += w * clamp_sdf;
      continue;
    }
    const Vec3 a = link.a + s0 * e, b = link.a + s1p * e;
    const ClosedForm f =
        prm.lambda1 == 1.0 ? static_closed_form_1(a, b, r) : static_closed_form_2(a, b, r);
    // Chain rule through a' = (1 - s0) a + s0 b, b' = (1 - s1) a + s1 b.
    const double scale = w * prm.k1;
    out.sdf += scale * f.value;
    out.dsdf_da += scale * ((1.0 - s0) * f.d_da + (1.0 - s1p) * f.d_db);
    out.dsdf_db += scale * (s0 * f.d_da + s1p * f.d_db);
  }
}

// The speed along the link, |v(s)| = |va + s dv|, is least at s_v (a break
// of the quadrature only: the closed forms do not depend on qd). Where that
// least speed is small against |dv|, |v| is nearly |s - s_v| |dv|: a kink of
// the kinetic integrand (l2 = 1), or a near-singularity of its derivatives
// (other l2), at complex distance delta_v = v_min / |dv| from the real axis.
// Gauss-Legendre straddling it converges slowly (~1e-4 at 16 nodes), so s_v
// becomes a break point and the pieces are graded towards it as towards the
// foot. The break moves with qd, but the integral does not depend on where it
// is split: dDF/dqd at fixed nodes is the derivative of the computed DDF to
// within the quadrature's error. s_v = -1 when there is none.
void add_velocity_break(const Vec3& va, const Vec3& vb, Breaks& brk, double& s_v,
                        double& delta_v) noexcept {
  constexpr double kVelocityBreak = 0.5;  // delta_v beyond which one rule is accurate
  s_v = -1.0;
  delta_v = 0.0;
  const Vec3 dv = vb - va;
  const double dv2 = dv.squaredNorm();
  if (!(dv2 > 0.0)) return;
  const double s = -va.dot(dv) / dv2;
  if (!(s > kEdge && s < 1.0 - kEdge)) return;
  const double delta = (va + s * dv).norm() / std::sqrt(dv2);
  if (!(delta < kVelocityBreak)) return;
  s_v = s;
  delta_v = delta;
  int k = brk.n;
  while (k > 0 && brk.s[static_cast<std::size_t>(k - 1)] > s) {
    brk.s[static_cast<std::size_t>(k)] = brk.s[static_cast<std::size_t>(k - 1)];
    --k;
  }
  brk.s[static_cast<std::size_t>(k)] = s;
  ++brk.n;
}

// The quadrature over one link's pieces: the kinetic part always, the
// static part when not closed. The kinetic gradient is accumulated as
// sum(w dg) and sum(w s dg): d/dva is the difference, d/dvb the second (one
// accumulation fewer per node).
struct LinkQuadrature {
  LinkQuadrature(const Vec3& p_, const Vec3& e_, const Vec3& va_, const Vec3& vb_,
                 const FieldParams& prm_, const GaussLegendre& rule_, bool closed_,
                 LinkField& out_) noexcept
      : p(p_),
        e(e_),
        va(va_),
        vb(vb_),
        prm(prm_),
        rule(rule_),
        closed(closed_),
        // The paper's exponents with the static part closed: all nodes of a
        // piece at once (vector units), summed in node order as node() sums.
        batched(closed_ && prm_.lambda2 == 1.0 && prm_.lambda3 == 2.0 &&
                rule_.nodes.size() <= detail::kMaxPieceNodes),
        out(out_),
        pa{p_.x(), p_.y(), p_.z()},
        ea{e_.x(), e_.y(), e_.z()},
        vaa{va_.x(), va_.y(), va_.z()},
        vba{vb_.x(), vb_.y(), vb_.z()} {}

  // One node at s with weight wq.
  void node(double s, double wq) noexcept {
    const double dmin = prm.d_min;
    const Vec3 d = p - s * e;
    const double nd = d.norm();
    const bool inside = nd < dmin;
    const double inv_nd = nd > 0.0 ? 1.0 / nd : 0.0;
    const double inv_ndc = inside ? 1.0 / dmin : inv_nd;
    if (!closed) {
      out.sdf += wq * prm.k1 * power(inv_ndc, prm.lambda1);
      if (!inside) {
        // d/da of |d|^-l1 = l1 |d|^-(l1+2) (1 - s) d.
        const Vec3 g = (wq * prm.k1 * prm.lambda1 * power(inv_nd, prm.lambda1 + 2.0)) * d;
        out.dsdf_da += (1.0 - s) * g;
        out.dsdf_db += s * g;
      }
    }
    const Vec3 v = (1.0 - s) * va + s * vb;
    const double nv = v.norm();
    const Vec3 u = inv_nd * d;  // 0 on the link itself
    const double wk = wq * prm.k2 * power(inv_ndc, prm.lambda3);
    if (nv == 0.0) {
      // The kinetic term's limit is 0. Its derivative: for l2 = 1 the part
      // u.v is linear and |v| symmetric (subgradient 0), so take u, the
      // central-difference value; for l2 > 1 it is 0; for l2 < 1 it is
      // unbounded and 0 is used.
      if (prm.lambda2 == 1.0) {
        kin_sum += wk * u;
        kin_s_sum += (wk * s) * u;
      }
      return;
    }
    const double inv_nv = 1.0 / nv;
    const double uv = u.dot(v);
    // g(v) = |v|^l2 + |v|^(l2-1) u.v, homogeneous of degree l2 in v. For
    // l2 = 1 (the paper's) the general lines below multiply by 1 and add 0:
    // the same bits without those operations.
    if (prm.lambda2 == 1.0) {
      out.ddf += wk * (nv + uv);
      const Vec3 dg = inv_nv * v + u;
      kin_sum += wk * dg;
      kin_s_sum += (wk * s) * dg;
      return;
    }
    const double nv_l2m1 = power(nv, prm.lambda2 - 1.0);
    out.ddf += wk * nv_l2m1 * (nv + uv);
    const Vec3 dg =
        (nv_l2m1 * inv_nv * (prm.lambda2 + (prm.lambda2 - 1.0) * uv * inv_nv)) * v + nv_l2m1 * u;
    kin_sum += wk * dg;
    kin_s_sum += (wk * s) * dg;
  }

  // One Gauss-Legendre rule on [lo, hi].
  void gauss(double lo, double hi) noexcept {
    const double w = hi - lo;
    if (!batched) {
      for (std::size_t q = 0; q < rule.nodes.size(); ++q)
        node(lo + w * rule.nodes[q], w * rule.weights[q]);
      return;
    }
    detail::kinetic_piece(rule.nodes.data(), rule.weights.data(), rule.nodes.size(), lo, w, pa, ea,
                          vaa, vba, prm.d_min, prm.k2, piece);
    for (std::size_t q = 0; q < rule.nodes.size(); ++q) {
      if (piece.moving[q] != 0.0) out.ddf += piece.ddf[q];
      kin_sum += Vec3(piece.gx[q], piece.gy[q], piece.gz[q]);
      kin_s_sum += Vec3(piece.hx[q], piece.hy[q], piece.hz[q]);
    }
  }

  // [lo, hi] graded geometrically (ratio 4) away from the end near a
  // singularity, starting at that end's distance `scale` to it, so that a
  // nearly singular integrand gets as many sub-pieces as log(length/distance).
  void graded(double lo, double hi, bool from_lo, double scale) noexcept {
    constexpr double kGrading = 4.0;
    double from = 0.0, width = scale;  // offsets from the graded end
    while (from < hi - lo) {
      const double to = std::min(hi - lo, from + width);
      if (from_lo)
        gauss(lo + from, lo + to);
      else
        gauss(hi - to, hi - from);
      from = to;
      width = std::max(width, from) * (kGrading - 1.0);
    }
  }

  const Vec3 &p, &e, &va, &vb;
  const FieldParams& prm;
  const GaussLegendre& rule;
  const bool closed, batched;
  LinkField& out;
  Vec3 kin_sum = Vec3::Zero(), kin_s_sum = Vec3::Zero();
  detail::KineticPiece piece;
  const double pa[3], ea[3], vaa[3], vba[3];
};

}  // namespace

FieldBound pair_field_bound(double distance_m, double max_speed_mps, const FieldParams& prm,
                            FieldTerms terms) noexcept {
  // Every point of the link is at least `distance` from r (r's nearest link
  // point is that far), the integrand is clamped at d_min, |v(s)| <= the
  // larger end speed and |v|^l2 + |v|^(l2-1) u.v <= 2 |v|^l2. The margin
  // covers rounding and the quadrature's error (docs/design.md).
  constexpr double kMargin = 1.0 + 1e-6;
  const double d = std::max(prm.d_min, distance_m * (1.0 - 1e-9));
  FieldBound b;
  b.sdf = kMargin * prm.k1 / power(d, prm.lambda1);
  if (terms == FieldTerms::kStaticAndKinetic)
    b.ddf = kMargin * 2.0 * prm.k2 * power(max_speed_mps, prm.lambda2) / power(d, prm.lambda3);
  return b;
}

LinkField link_field(const Segment& link, const Vec3& va, const Vec3& vb, const Vec3& r,
                     const FieldParams& prm, const GaussLegendre& rule, FieldTerms terms) noexcept {
  LinkField out;
  const Vec3 e = link.b - link.a;
  const double l2 = e.squaredNorm();
  if (l2 < kMinLinkLength * kMinLinkLength) return out;
  const Vec3 p = r - link.a;
  const double len = std::sqrt(l2);
  const bool closed = prm.use_closed_forms && (prm.lambda1 == 1.0 || prm.lambda1 == 2.0);

  // The pieces, the static part in closed form where it has one, then the
  // break where the speed along the link is least.
  Breaks brk = clamp_and_foot(p, e, l2, prm.d_min);
  if (closed) add_closed_static(link, e, p, r, len, brk, prm, out);
  const bool kinetic = terms == FieldTerms::kStaticAndKinetic;
  if (closed && !kinetic) return out;  // nothing left to integrate
  double s_v = -1.0, delta_v = 0.0;
  add_velocity_break(va, vb, brk, s_v, delta_v);

  // The distance (normalised s) from x to the nearest singularity of the
  // integrands' continuation: the foot's (the point's distance) and the kink's.
  const auto singularity_scale = [&](double x) {
    double scale = (p - x * e).norm() / len;
    if (s_v >= 0.0) scale = std::min(scale, std::hypot(x - s_v, delta_v));
    return std::max(scale, 1e-9);
  };
  // Each piece graded from its end nearer a singularity; an end whose
  // singularity is further than the piece is long needs no grading; a piece
  // with two near ends (the foot and the kink) is halved.
  LinkQuadrature quad(p, e, va, vb, prm, rule, closed, out);
  for (int k = 0; k + 1 < brk.n; ++k) {
    const double lo = brk.s[static_cast<std::size_t>(k)],
                 hi = brk.s[static_cast<std::size_t>(k + 1)];
    if (hi <= lo) continue;
    const double w = hi - lo, scale_lo = singularity_scale(lo), scale_hi = singularity_scale(hi);
    if (scale_lo < w && scale_hi < w) {
      const double mid = 0.5 * (lo + hi);
      quad.graded(lo, mid, true, scale_lo);
      quad.graded(mid, hi, false, scale_hi);
    } else {
      quad.graded(lo, hi, scale_lo <= scale_hi, std::min(scale_lo, scale_hi));
    }
  }
  if (!kinetic) {  // the static part integrated, the kinetic one dropped
    out.ddf = 0.0;
    return out;
  }
  out.dddf_dva = quad.kin_sum - quad.kin_s_sum;
  out.dddf_dvb = quad.kin_s_sum;
  return out;
}

DangerField::DangerField(const RobotModel& model, FieldParams params, int max_obstacles,
                         FieldTerms terms)
    : model_(&model),
      params_(params),
      max_obstacles_(max_obstacles),
      terms_(terms),
      rule_(std::clamp(params.quadrature_order, 1, 64)) {
  params_.validate();
  detail::require(max_obstacles >= 0, "max_obstacles", "an integer >= 0", max_obstacles);
}

FieldResult DangerField::make_result() const {
  FieldResult r;
  r.grad_sdf_q = VecX::Zero(model_->dof());
  r.grad_df_qd = VecX::Zero(model_->dof());
  r.pairs.reserve(model_->links().size() * static_cast<std::size_t>(max_obstacles_));
  r.mesh_hints.assign(model_->links().size() * static_cast<std::size_t>(max_obstacles_), -1);
  r.mesh_caches.resize(r.mesh_hints.size());
  r.link_velocities = LinkEndVelocities(*model_);
  return r;
}

void DangerField::prepare_mesh_queries(FieldResult& result,
                                       std::span<const Obstacle> obstacles) const {
  detail::require(static_cast<int>(obstacles.size()) <= max_obstacles_, "obstacles",
                  "at most max_obstacles", static_cast<int>(obstacles.size()));
  const std::size_t links = model_->links().size();
  result.mesh_caches.resize(links * static_cast<std::size_t>(max_obstacles_));
  for (std::size_t j = 0; j < obstacles.size(); ++j)
    if (const auto* mesh = std::get_if<MeshRef>(&obstacles[j]);
        mesh != nullptr && mesh->mesh && mesh->mesh->triangles().size() <= kMaxCachedMeshTriangles)
      for (std::size_t i = 0; i < links; ++i)
        result.mesh_caches[i * static_cast<std::size_t>(max_obstacles_) + j] =
            MeshQueryCache(*mesh->mesh);
}

void reset_field(FieldResult& out) noexcept {
  out.sdf = out.ddf = out.df = 0.0;
  out.grad_sdf_q.setZero();
  out.grad_df_qd.setZero();
  out.min_clearance = std::numeric_limits<double>::infinity();
  out.min_clearance_pair = -1;
  out.pairs.clear();
  out.bounded = false;
}

FieldStatus DangerField::evaluate(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                                  std::span<const Obstacle> obstacles, FieldResult& out,
                                  double growth_m, double exact_above) const noexcept {
  return evaluate_grown(
      data, qd, obstacles, out, std::isfinite(growth_m) && growth_m >= 0.0,
      [growth_m](std::size_t) { return growth_m; }, exact_above);
}

FieldStatus DangerField::evaluate(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                                  std::span<const Obstacle> obstacles, FieldResult& out,
                                  std::span<const double> growth_per_obstacle_m,
                                  double exact_above) const noexcept {
  bool valid = growth_per_obstacle_m.size() == obstacles.size();
  for (const double g : growth_per_obstacle_m) valid = valid && std::isfinite(g) && g >= 0.0;
  return evaluate_grown(
      data, qd, obstacles, out, valid,
      [growth_per_obstacle_m](std::size_t j) { return growth_per_obstacle_m[j]; }, exact_above);
}

template <class GrowthOf>
FieldStatus DangerField::evaluate_grown(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                                        std::span<const Obstacle> obstacles, FieldResult& out,
                                        bool growth_valid, const GrowthOf& growth_of,
                                        double exact_above) const noexcept {
  DANGERFIELD_ASSERT(is_made_for(data, *model_), "data built for this field's model");
  DANGERFIELD_ASSERT(qd.size() == model_->dof(), "qd has one value per joint");
  DANGERFIELD_ASSERT(out.grad_sdf_q.size() == model_->dof() &&
                         out.pairs.capacity() >=
                             model_->links().size() * static_cast<std::size_t>(max_obstacles_) &&
                         out.link_velocities.size() == model_->links().size(),
                     "out made by this field's make_result()");
  reset_field(out);
  if (static_cast<int>(obstacles.size()) > max_obstacles_) return FieldStatus::kTooManyObstacles;
  if (!qd.allFinite() || !growth_valid || std::isnan(exact_above))
    return FieldStatus::kNonFiniteInput;
  for (const Obstacle& o : obstacles)
    if (!is_valid(o)) return FieldStatus::kNonFiniteInput;

  // The geometry of every pair first, then (unless the bound settles it) the
  // field of each pair in the same order: the sums are those of one pass.
  const auto& links = model_->links();
  out.link_velocities.update(data, qd);
  double bound_sdf = 0.0, bound_ddf = 0.0;
  for (std::size_t i = 0; i < links.size(); ++i) {
    const Segment& seg = data.link_segments[i];
    if ((seg.b - seg.a).squaredNorm() < kMinLinkLength * kMinLinkLength) continue;
    const int link = static_cast<int>(i);
    const double vmax =
        std::max(out.link_velocities.a(link).norm(), out.link_velocities.b(link).norm());
    for (std::size_t j = 0; j < obstacles.size(); ++j) {
      // A mesh starts from its last nearest triangle (any result's hints are valid).
      const std::size_t pair = i * static_cast<std::size_t>(max_obstacles_) + j;
      const auto* mesh = std::get_if<MeshRef>(&obstacles[j]);
      MeshQueryCache* cache = pair < out.mesh_caches.size() ? &out.mesh_caches[pair] : nullptr;
      ClosestPoints cp =
          mesh != nullptr && pair < out.mesh_hints.size()
              ? closest_points(seg, *mesh->mesh, nullptr, &out.mesh_hints[pair], cache)
              : closest_points(seg, obstacles[j]);
      const double growth_m = growth_of(j);
      const double clearance = cp.distance - growth_m - links[i].radius;
      // The grown obstacle's closest point: toward the link, never past its axis.
      if (growth_m > 0.0 && cp.distance > 0.0) {
        const double step = std::min(growth_m, cp.distance);
        cp.on_second += (step / cp.distance) * (cp.on_first - cp.on_second);
        cp.distance -= step;
      }
      if (clearance < out.min_clearance) {
        out.min_clearance = clearance;
        out.min_clearance_pair = static_cast<int>(out.pairs.size());
      }
      PairField pf{
          static_cast<int>(i), static_cast<int>(j), cp.on_second, cp.distance, clearance, 0.0, 0.0};
      if (exact_above > -std::numeric_limits<double>::infinity()) {
        const FieldBound fb = pair_field_bound(cp.distance, vmax, params_, terms_);
        pf.sdf = fb.sdf;
        pf.ddf = fb.ddf;
        bound_sdf += fb.sdf;
        bound_ddf += fb.ddf;
      }
      out.pairs.push_back(pf);
    }
  }
  if (bound_sdf + bound_ddf <= exact_above) {
    // At most exact_above: the bounds stand for the values, no gradients.
    out.sdf = bound_sdf;
    out.ddf = bound_ddf;
    out.df = bound_sdf + bound_ddf;
    out.bounded = true;
    return FieldStatus::kOk;
  }
  std::size_t k = 0;
  for (std::size_t i = 0; i < links.size(); ++i) {
    const Segment& seg = data.link_segments[i];
    if ((seg.b - seg.a).squaredNorm() < kMinLinkLength * kMinLinkLength) continue;
    const Vec3 &va = out.link_velocities.a(static_cast<int>(i)),
               &vb = out.link_velocities.b(static_cast<int>(i));
    Vec3 ga = Vec3::Zero(), gb = Vec3::Zero(), ka = Vec3::Zero(), kb = Vec3::Zero();
    for (std::size_t j = 0; j < obstacles.size(); ++j, ++k) {
      PairField& pf = out.pairs[k];
      const LinkField f = link_field(seg, va, vb, pf.point, params_, rule_, terms_);
      ga += f.dsdf_da;
      gb += f.dsdf_db;
      ka += f.dddf_dva;
      kb += f.dddf_dvb;
      out.sdf += f.sdf;
      out.ddf += f.ddf;
      pf.sdf = f.sdf;
      pf.ddf = f.ddf;
    }
    out.grad_sdf_q.noalias() += data.link_jacobian_a[i].transpose() * ga;
    out.grad_sdf_q.noalias() += data.link_jacobian_b[i].transpose() * gb;
    out.grad_df_qd.noalias() += data.link_jacobian_a[i].transpose() * ka;
    out.grad_df_qd.noalias() += data.link_jacobian_b[i].transpose() * kb;
  }
  out.df = out.sdf + out.ddf;
  return FieldStatus::kOk;
}

void DangerField::field_at(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                           const Vec3& point, double* sdf, double* ddf) const noexcept {
  double s = 0.0, k = 0.0;
  for (std::size_t i = 0; i < model_->links().size(); ++i) {
    const Vec3 va = data.link_jacobian_a[i] * qd;
    const Vec3 vb = data.link_jacobian_b[i] * qd;
    const LinkField f = link_field(data.link_segments[i], va, vb, point, params_, rule_);
    s += f.sdf;
    k += f.ddf;
  }
  if (sdf != nullptr) *sdf = s;
  if (ddf != nullptr) *ddf = k;
}

}  // namespace dangerfield
