#include "danger_field_kinetic.hpp"

#include <cmath>

#include "target_clones.hpp"

namespace dangerfield::detail {

// `omp simd` (-fopenmp-simd: no OpenMP runtime) over the nodes, with
// -fno-math-errno (the square roots vectorise), and cloned for
// AVX2 and AVX-512: without -ffp-contract, no clone fuses a multiply-add, so
// every clone rounds as the scalar code does.
DANGERFIELD_X86_CLONES
void kinetic_piece(const double* nodes, const double* weights, std::size_t n, double lo, double w,
                   const double p[3], const double e[3], const double va[3], const double vb[3],
                   double d_min, double k2, KineticPiece& out) noexcept {
  const double inv_dmin = 1.0 / d_min;
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) {
    const double s = lo + w * nodes[k];
    const double wq = w * weights[k];
    const double dx = p[0] - s * e[0], dy = p[1] - s * e[1], dz = p[2] - s * e[2];
    const double nd = std::sqrt(dx * dx + dy * dy + dz * dz);
    const double inv_raw = 1.0 / nd;  // inf on the link's axis, where u = 0
    const double inv_nd = nd > 0.0 ? inv_raw : 0.0;
    const double inv_ndc = nd < d_min ? inv_dmin : inv_nd;
    const double vx = (1.0 - s) * va[0] + s * vb[0], vy = (1.0 - s) * va[1] + s * vb[1],
                 vz = (1.0 - s) * va[2] + s * vb[2];
    const double nv = std::sqrt(vx * vx + vy * vy + vz * vz);
    const double ux = inv_nd * dx, uy = inv_nd * dy, uz = inv_nd * dz;
    const double wk = wq * k2 * (inv_ndc * inv_ndc);
    const double inv_nv = 1.0 / nv;  // inf at rest: that lane's terms are not used
    const double uv = ux * vx + uy * vy + uz * vz;
    const bool moving = nv != 0.0;
    const double dgx = moving ? inv_nv * vx + ux : ux, dgy = moving ? inv_nv * vy + uy : uy,
                 dgz = moving ? inv_nv * vz + uz : uz;
    out.ddf[k] = moving ? wk * (nv + uv) : 0.0;
    out.moving[k] = moving ? 1.0 : 0.0;
    out.gx[k] = wk * dgx;
    out.gy[k] = wk * dgy;
    out.gz[k] = wk * dgz;
    const double wks = wk * s;
    out.hx[k] = wks * dgx;
    out.hy[k] = wks * dgy;
    out.hz[k] = wks * dgz;
  }
}

}  // namespace dangerfield::detail
