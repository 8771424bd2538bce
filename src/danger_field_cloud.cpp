// The danger field of point clouds. For each link the points are sorted
// into three kinds in one pass: beyond the cut-off (skipped), near the axis
// (the exact graded integration of link_field()), and the rest, whose field
// is a fixed 16-node Gauss-Legendre sum over the link evaluated for all of
// them at once: for the exponents l1 = 1, l2 = 1, l3 = 2 every node needs only
// 1/|d|, 1/|d|^2 and d/|d|^3 summed over the points (the velocity at a node is
// the same for every point), so the inner loop is a vectorised reduction.
// (DangerField::evaluate_cloud of danger_field.hpp; its own file because it
// is compiled for vectorisation, CMakeLists.txt.)
#include <algorithm>
#include <cmath>
#include <limits>

#include "danger_field_kinetic.hpp"
#include "dangerfield/danger_field.hpp"
#include "dangerfield/detail/assert.hpp"
#include "target_clones.hpp"

namespace dangerfield {
namespace {

// Sums over the fast points at one node s of the link: T0 = sum w/|d|,
// S0 = sum w/|d|^2, V = sum w d/|d|^3, with d = p - s e.
struct NodeSums {
  double t0, s0, vx, vy, vz;
};

DANGERFIELD_X86_CLONES
NodeSums node_sums(const double* px, const double* py, const double* pz, const double* w,
                   std::size_t n, double s, double ex, double ey, double ez) noexcept {
  double t0 = 0.0, s0 = 0.0, vx = 0.0, vy = 0.0, vz = 0.0;
  const double sx = s * ex, sy = s * ey, sz = s * ez;
#pragma omp simd reduction(+ : t0, s0, vx, vy, vz)
  for (std::size_t k = 0; k < n; ++k) {
    const double dx = px[k] - sx, dy = py[k] - sy, dz = pz[k] - sz;
    const double inv = 1.0 / std::sqrt(dx * dx + dy * dy + dz * dz);
    const double i1 = w[k] * inv, i2 = i1 * inv, i3 = i2 * inv;
    t0 += i1;
    s0 += i2;
    vx += i3 * dx;
    vy += i3 * dy;
    vz += i3 * dz;
  }
  return {t0, s0, vx, vy, vz};
}

// kFloat32: the same sums at every node of `s` over all points (the cut and
// exact ones weigh 0), in blocks that stay in L1 for all the nodes, each
// block's sums in float lanes and the blocks' in double. A weight-0 point on
// a node (d = 0) adds 0: the squared distance is kept above a floor.
constexpr std::size_t kFloatBlock = 2048;
constexpr std::size_t kMaxFastNodes = 2 * detail::kMaxPieceNodes;

DANGERFIELD_X86_CLONES
void node_sums_f32(const float* px, const float* py, const float* pz, const float* w, std::size_t n,
                   const double* s, std::size_t nodes, double ex, double ey, double ez,
                   NodeSums* out) noexcept {
  for (std::size_t q = 0; q < nodes; ++q) out[q] = {0.0, 0.0, 0.0, 0.0, 0.0};
  for (std::size_t b = 0; b < n; b += kFloatBlock) {
    const std::size_t end = std::min(n, b + kFloatBlock);
    for (std::size_t q = 0; q < nodes; ++q) {
      const float sx = static_cast<float>(s[q] * ex), sy = static_cast<float>(s[q] * ey),
                  sz = static_cast<float>(s[q] * ez);
      float t0 = 0.0f, s0 = 0.0f, vx = 0.0f, vy = 0.0f, vz = 0.0f;
#pragma omp simd reduction(+ : t0, s0, vx, vy, vz)
      for (std::size_t k = b; k < end; ++k) {
        const float dx = px[k] - sx, dy = py[k] - sy, dz = pz[k] - sz;
        const float inv = 1.0f / std::sqrt(std::max(dx * dx + dy * dy + dz * dz, 1e-30f));
        const float i1 = w[k] * inv, i2 = i1 * inv, i3 = i2 * inv;
        t0 += i1;
        s0 += i2;
        vx += i3 * dx;
        vy += i3 * dy;
        vz += i3 * dz;
      }
      out[q].t0 += t0;
      out[q].s0 += s0;
      out[q].vx += vx;
      out[q].vy += vy;
      out[q].vz += vz;
    }
  }
}

}  // namespace

namespace {

// One link's share of the field's end-point gradients: dSDF/da, dSDF/db,
// and the kinetic sums sum(w dg) and sum(w s dg).
struct EndGradients {
  Vec3 ga = Vec3::Zero(), gb = Vec3::Zero(), kin = Vec3::Zero(), kin_s = Vec3::Zero();
};

// How the points of one link were sorted: cut, exact (their indices in
// ws.exact), fast (relative to a, in ws.px...); the least squared distance
// of a kept point to the link.
struct Sorted {
  std::size_t fast = 0, exact = 0;
  double min_h2 = std::numeric_limits<double>::infinity();
};

// Sorts the points: beyond the cut-off (skipped), nearer than `near2` to the
// axis (exact), the rest (fast).
Sorted sort_points(const PointCloudView& cloud, const Segment& seg, const Vec3& e, double l2,
                   double cut2, double near2, CloudWorkspace& ws) noexcept {
  Sorted r;
  for (std::size_t k = 0; k < cloud.size(); ++k) {
    const double px = cloud.x[k] - seg.a.x(), py = cloud.y[k] - seg.a.y(),
                 pz = cloud.z[k] - seg.a.z();
    const double t = std::clamp((px * e.x() + py * e.y() + pz * e.z()) / l2, 0.0, 1.0);
    const double hx = px - t * e.x(), hy = py - t * e.y(), hz = pz - t * e.z();
    const double h2 = hx * hx + hy * hy + hz * hz;
    if (h2 > cut2) continue;
    r.min_h2 = std::min(r.min_h2, h2);
    if (h2 < near2) {
      ws.exact[r.exact++] = static_cast<std::uint32_t>(k);
    } else {
      ws.px[r.fast] = px;
      ws.py[r.fast] = py;
      ws.pz[r.fast] = pz;
      ws.w[r.fast] = cloud.w[k];
      ++r.fast;
    }
  }
  return r;
}

// Whether the cloud is valid (PointCloudView::valid()) and every coordinate
// and weight converts to float (|v| <= 1e30, so that a point less its link's
// end does too; converting a larger double is undefined), in the one scan of
// the points. A valid cloud beyond that takes the double path.
bool valid_within_float_range(const PointCloudView& cloud) noexcept {
  if (cloud.size() > 0 &&
      (cloud.x == nullptr || cloud.y == nullptr || cloud.z == nullptr || cloud.w == nullptr))
    return false;
  const double* x = cloud.x;
  const double* y = cloud.y;
  const double* z = cloud.z;
  const double* w = cloud.w;
  // Scalar (GCC 12 vectorises none of its reductions here): about 2 cycles a
  // point, against the ~40 of the kernel. NaN fails every comparison.
  for (std::size_t k = 0; k < cloud.size(); ++k)
    if (!(std::abs(x[k]) <= 1e30 && std::abs(y[k]) <= 1e30 && std::abs(z[k]) <= 1e30 &&
          w[k] >= 0.0 && w[k] <= 1e30))
      return false;
  return true;
}

// kFloat32's sort: every point relative to a in ws.fx, fy, fz, its weight in
// ws.fw where it is fast (0 where it is cut or exact), the exact ones listed.
DANGERFIELD_X86_CLONES
Sorted sort_points_f32(const PointCloudView& cloud, const Segment& seg, const Vec3& e, double l2,
                       double cut2, double near2, CloudWorkspace& ws) noexcept {
  const double ax = seg.a.x(), ay = seg.a.y(), az = seg.a.z();
  const float ex = static_cast<float>(e.x()), ey = static_cast<float>(e.y()),
              ez = static_cast<float>(e.z()), inv_l2 = static_cast<float>(1.0 / l2);
  const float cut2f = static_cast<float>(std::min(cut2, 1e30)),
              near2f = static_cast<float>(std::min(near2, 1e30));
  float* fx = ws.fx.data();
  float* fy = ws.fy.data();
  float* fz = ws.fz.data();
  float* fw = ws.fw.data();
  float* fh2 = ws.fh2.data();
  const double* cx = cloud.x;
  const double* cy = cloud.y;
  const double* cz = cloud.z;
  const double* cw = cloud.w;
  const std::size_t n = cloud.size();
  constexpr float inf = std::numeric_limits<float>::infinity();
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) {
    // Relative to a in double first: far from the base, float keeps its digits.
    const float px = static_cast<float>(cx[k] - ax), py = static_cast<float>(cy[k] - ay),
                pz = static_cast<float>(cz[k] - az);
    const float along = (px * ex + py * ey + pz * ez) * inv_l2;
    const float t_low = along > 0.0f ? along : 0.0f;
    const float t = t_low < 1.0f ? t_low : 1.0f;
    const float hx = px - t * ex, hy = py - t * ey, hz = pz - t * ez;
    const float h2 = hx * hx + hy * hy + hz * hz;
    const float kept_h2 = h2 <= cut2f ? h2 : inf;
    fx[k] = px;
    fy[k] = py;
    fz[k] = pz;
    fw[k] = static_cast<float>(cw[k]);
    fh2[k] = kept_h2;
  }
  // The weights of the points that are not fast set to 0 in a float-only
  // pass (GCC 12 does not if-convert a select of a converted double).
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) {
    const float h2 = fh2[k];
    fw[k] = (h2 >= near2f) & (h2 < inf) ? fw[k] : 0.0f;
  }
  // The exact points are few (near the axis): listed, the least distance
  // found and the fast counted in a second pass.
  Sorted r;
  float min_h2 = inf;
  std::size_t fast = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const float h2 = fh2[k];
    min_h2 = h2 < min_h2 ? h2 : min_h2;
    fast += h2 >= near2f && h2 < inf ? 1 : 0;
    if (h2 < near2f) ws.exact[r.exact++] = static_cast<std::uint32_t>(k);
  }
  r.min_h2 = min_h2;
  r.fast = fast;
  return r;
}

// The fixed rule's nodes for one link: split where the speed along the link
// is least (the kinetic integrand's kink, the same for every point), so that
// each piece is smooth; 16 nodes, or 32 with the split.
struct FastNodes {
  std::size_t n = 0;
  double s[kMaxFastNodes];   // where, along the link in [0, 1]
  double wq[kMaxFastNodes];  // the rule's weight times the piece's width
};
FastNodes plan_fast_nodes(const Vec3& va, const Vec3& vb, const CloudParams& cp,
                          const GaussLegendre& rule) noexcept {
  const Vec3 dv = vb - va;
  const double dv2 = dv.squaredNorm();
  const double kink = dv2 > 0.0 ? std::clamp(-va.dot(dv) / dv2, 0.0, 1.0) : 0.0;
  // |v(s)| = sqrt(vmin^2 + (s - kink)^2 |dv|^2) is as smooth for the rule
  // as a point at vmin/|dv| of the link is: split only when that is near.
  const double vmin = ((1.0 - kink) * va + kink * vb).norm();
  const bool split =
      kink > 1e-6 && kink < 1.0 - 1e-6 && vmin < std::max(cp.exact_ratio, 0.2) * std::sqrt(dv2);
  const double pieces[2][2] = {{0.0, split ? kink : 1.0}, {kink, 1.0}};
  FastNodes nodes;
  for (int piece = 0; piece < (split ? 2 : 1); ++piece) {
    const double lo = pieces[piece][0], width = pieces[piece][1] - lo;
    for (std::size_t q = 0; q < rule.nodes.size(); ++q, ++nodes.n) {
      nodes.s[nodes.n] = lo + width * rule.nodes[q];
      nodes.wq[nodes.n] = width * rule.weights[q];
    }
  }
  return nodes;
}

// The fixed rule over all fast points, given the sums at each node. Adds to
// sdf, ddf and g.
void add_fast_points(const FastNodes& nodes, const NodeSums* sums, const Vec3& va, const Vec3& vb,
                     const FieldParams& prm, double& sdf, double& ddf, EndGradients& g) noexcept {
  for (std::size_t q = 0; q < nodes.n; ++q) {
    const double s = nodes.s[q], wq = nodes.wq[q];
    const NodeSums& sum = sums[q];
    const Vec3 vsum(sum.vx, sum.vy, sum.vz);
    // Static, l1 = 1: k1/|d|, gradient k1 d/|d|^3 shared by a and b.
    sdf += prm.k1 * wq * sum.t0;
    const Vec3 gs = (prm.k1 * wq) * vsum;
    g.ga += (1.0 - s) * gs;
    g.gb += s * gs;
    // Kinetic, l2 = 1, l3 = 2: k2 |d|^-2 (|v| + u.v), d/dv = v/|v| + u.
    const Vec3 v = (1.0 - s) * va + s * vb;
    const double nv = v.norm();
    ddf += prm.k2 * wq * (nv * sum.s0 + vsum.dot(v));
    Vec3 dk = (prm.k2 * wq) * vsum;
    if (nv > 0.0) dk += (prm.k2 * wq * sum.s0 / nv) * v;
    g.kin += dk;
    g.kin_s += s * dk;
  }
}

// The exact (graded) integration of link_field() for the near points.
void add_exact_points(const PointCloudView& cloud, const CloudWorkspace& ws, std::size_t n_exact,
                      const Segment& seg, const Vec3& va, const Vec3& vb, const FieldParams& prm,
                      const GaussLegendre& rule, double& sdf, double& ddf,
                      EndGradients& g) noexcept {
  for (std::size_t j = 0; j < n_exact; ++j) {
    const std::uint32_t k = ws.exact[j];
    const double wk = cloud.w[k];
    const LinkField f = link_field(seg, va, vb, cloud.point(k), prm, rule);
    sdf += wk * f.sdf;
    ddf += wk * f.ddf;
    g.ga += wk * f.dsdf_da;
    g.gb += wk * f.dsdf_db;
    g.kin += wk * (f.dddf_dva + f.dddf_dvb);  // = sum w dg
    g.kin_s += wk * f.dddf_dvb;               // = sum w s dg
  }
}

}  // namespace

FieldStatus DangerField::evaluate_cloud(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                                        const PointCloud& cloud, const CloudParams& cp,
                                        CloudWorkspace& ws, FieldResult& out, bool accumulate,
                                        CloudStats* stats) const noexcept {
  // Four vectors of different sizes are not a cloud (the view cannot tell);
  // the view's evaluation checks the values themselves.
  const std::size_t n = cloud.size();
  if (cloud.y.size() != n || cloud.z.size() != n || cloud.w.size() != n) {
    if (!accumulate) reset_field(out);
    if (stats != nullptr) *stats = {};
    return n > ws.capacity ? FieldStatus::kTooManyObstacles : FieldStatus::kNonFiniteInput;
  }
  return evaluate_cloud(data, qd, cloud.view(), cp, ws, out, accumulate, stats);
}

FieldStatus DangerField::evaluate_cloud(const RobotData& data, const Eigen::Ref<const VecX>& qd,
                                        const PointCloudView& cloud, const CloudParams& cp,
                                        CloudWorkspace& ws, FieldResult& out, bool accumulate,
                                        CloudStats* stats) const noexcept {
  DANGERFIELD_ASSERT(is_made_for(data, *model_), "data built for this field's model");
  DANGERFIELD_ASSERT(qd.size() == model_->dof(), "qd has one value per joint");
  DANGERFIELD_ASSERT(out.grad_sdf_q.size() == model_->dof() &&
                         out.link_velocities.size() == model_->links().size(),
                     "out made by make_result()");
  if (!accumulate) reset_field(out);
  CloudStats local;
  CloudStats& st = stats != nullptr ? *stats : local;
  st = {};
  const std::size_t n = cloud.size();
  if (n > ws.capacity) return FieldStatus::kTooManyObstacles;
  // Single precision where the points allow it; their check is then the validity's too.
  const bool single = cp.precision == CloudPrecision::kFloat32 && valid_within_float_range(cloud);
  if (!qd.allFinite() || !(single || cloud.valid()) || !(cp.cutoff_m > 0.0))
    return FieldStatus::kNonFiniteInput;
  const FieldParams& prm = params_;
  const bool fast_exponents = prm.lambda1 == 1.0 && prm.lambda2 == 1.0 && prm.lambda3 == 2.0;
  const double cut2 = cp.cutoff_m * cp.cutoff_m;
  const auto& links = model_->links();
  double min_clear = out.min_clearance;
  out.link_velocities.update(data, qd);

  for (std::size_t i = 0; i < links.size(); ++i) {
    const Segment& seg = data.link_segments[i];
    const Vec3 e = seg.b - seg.a;
    const double l2 = e.squaredNorm();
    if (l2 < 1e-18) continue;
    const double len = std::sqrt(l2);
    const Vec3& va = out.link_velocities.a(static_cast<int>(i));
    const Vec3& vb = out.link_velocities.b(static_cast<int>(i));
    // The fixed rule is accurate to 1e-4 only this far from the axis, and
    // outside the distance clamp.
    const double near = std::max(cp.exact_ratio * len, 2.0 * prm.d_min);
    const double near2 = fast_exponents ? near * near : std::numeric_limits<double>::infinity();

    // The points sorted, then the fixed rule's sums at its nodes over the
    // fast ones: in double node by node, or in float at all nodes at once.
    const Sorted sorted = single ? sort_points_f32(cloud, seg, e, l2, cut2, near2, ws)
                                 : sort_points(cloud, seg, e, l2, cut2, near2, ws);
    EndGradients g;
    if (sorted.fast > 0) {
      const FastNodes nodes = plan_fast_nodes(va, vb, cp, cloud_rule_);
      NodeSums sums[kMaxFastNodes];
      if (single) {
        node_sums_f32(ws.fx.data(), ws.fy.data(), ws.fz.data(), ws.fw.data(), n, nodes.s, nodes.n,
                      e.x(), e.y(), e.z(), sums);
      } else {
        for (std::size_t q = 0; q < nodes.n; ++q)
          sums[q] = node_sums(ws.px.data(), ws.py.data(), ws.pz.data(), ws.w.data(), sorted.fast,
                              nodes.s[q], e.x(), e.y(), e.z());
      }
      add_fast_points(nodes, sums, va, vb, prm, out.sdf, out.ddf, g);
    }
    st.fast += static_cast<long>(sorted.fast);
    st.exact += static_cast<long>(sorted.exact);
    st.cut += static_cast<long>(n - sorted.fast - sorted.exact);
    if (std::isfinite(sorted.min_h2))
      min_clear = std::min(min_clear, std::sqrt(sorted.min_h2) - links[i].radius);
    add_exact_points(cloud, ws, sorted.exact, seg, va, vb, prm, rule_, out.sdf, out.ddf, g);
    out.grad_sdf_q.noalias() += data.link_jacobian_a[i].transpose() * g.ga;
    out.grad_sdf_q.noalias() += data.link_jacobian_b[i].transpose() * g.gb;
    out.grad_df_qd.noalias() += data.link_jacobian_a[i].transpose() * (g.kin - g.kin_s);
    out.grad_df_qd.noalias() += data.link_jacobian_b[i].transpose() * g.kin_s;
  }
  out.min_clearance = min_clear;
  out.df = out.sdf + out.ddf;
  return FieldStatus::kOk;
}

}  // namespace dangerfield
