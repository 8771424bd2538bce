// The field's vectorised kinetic kernel against the scalar node formula it
// replaced (written here with Eigen, as link_field() wrote it): bit for bit
// on random links, velocities and points, on the link's axis (u = 0), inside
// d_min (the clamp) and at rest (|v| = 0), for every rule order.
#include <gtest/gtest.h>

#include "danger_field_kinetic.hpp"
#include "dangerfield/danger_field.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using testing::Rng;
using testing::test_count;

struct NodeTerms {
  bool moving;
  double ddf;
  Vec3 g, h;
};

// The scalar node of link_field() for l2 = 1, l3 = 2.
NodeTerms scalar_node(double s, double wq, const Vec3& p, const Vec3& e, const Vec3& va,
                      const Vec3& vb, double dmin, double k2) {
  const Vec3 d = p - s * e;
  const double nd = d.norm();
  const bool inside = nd < dmin;
  const double inv_nd = nd > 0.0 ? 1.0 / nd : 0.0;
  const double inv_ndc = inside ? 1.0 / dmin : inv_nd;
  const Vec3 v = (1.0 - s) * va + s * vb;
  const double nv = v.norm();
  const Vec3 u = inv_nd * d;
  const double wk = wq * k2 * (inv_ndc * inv_ndc);
  if (nv == 0.0) return {false, 0.0, wk * u, (wk * s) * u};
  const double inv_nv = 1.0 / nv;
  const double uv = u.dot(v);
  const Vec3 dg = inv_nv * v + u;
  return {true, wk * (nv + uv), wk * dg, (wk * s) * dg};
}

TEST(KineticKernel, IsTheScalarNodeBitForBit) {
  Rng rng(611);
  detail::KineticPiece piece;
  long compared = 0;
  for (int c = 0; c < test_count(3000); ++c) {
    const int order = rng.integer(1, 64);
    const GaussLegendre rule(order);
    const Vec3 e = rng.vec3();
    Vec3 p = rng.vec3(), va = rng.vec3(2.0), vb = rng.vec3(2.0);
    switch (rng.integer(0, 5)) {
      case 0:
        p = rng.uniform(0.0, 1.0) * e;  // on the axis: a node may sit on it
        break;
      case 1:
        p = 0.5 * e + rng.vec3(0.01);  // inside d_min
        break;
      case 2:
        va = vb = Vec3::Zero();  // at rest
        break;
      case 3:
        vb = -va;  // at rest at the middle
        break;
      default:
        break;
    }
    const double lo = rng.uniform(0.0, 0.9), w = rng.uniform(1e-6, 1.0 - lo);
    const double dmin = rng.uniform(0.01, 0.2), k2 = rng.uniform(0.1, 10.0);
    const double pa[3] = {p.x(), p.y(), p.z()}, ea[3] = {e.x(), e.y(), e.z()},
                 vaa[3] = {va.x(), va.y(), va.z()}, vba[3] = {vb.x(), vb.y(), vb.z()};
    detail::kinetic_piece(rule.nodes.data(), rule.weights.data(), rule.nodes.size(), lo, w, pa, ea,
                          vaa, vba, dmin, k2, piece);
    for (std::size_t q = 0; q < rule.nodes.size(); ++q) {
      const NodeTerms t =
          scalar_node(lo + w * rule.nodes[q], w * rule.weights[q], p, e, va, vb, dmin, k2);
      ASSERT_EQ(piece.moving[q] != 0.0, t.moving) << c << " " << q;
      if (t.moving) {
        ASSERT_EQ(piece.ddf[q], t.ddf) << c << " " << q;
      }
      ASSERT_EQ(Vec3(piece.gx[q], piece.gy[q], piece.gz[q]), t.g) << c << " " << q;
      ASSERT_EQ(Vec3(piece.hx[q], piece.hy[q], piece.hz[q]), t.h) << c << " " << q;
      ++compared;
    }
  }
  EXPECT_GT(compared, 1000);
}

}  // namespace
}  // namespace dangerfield
