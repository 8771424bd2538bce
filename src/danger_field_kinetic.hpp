// The kinetic integrand at the nodes of one Gauss-Legendre piece of a link,
// for the paper's exponents (l2 = 1, l3 = 2), node by node as link_field()'s
// scalar loop computes it, but all nodes at once so that the compiler can
// use the CPU's vector units (the square roots and divisions). Each lane
// makes the same IEEE operations in the same order as the scalar code, so
// the results are bit for bit the same; the caller adds them up in node
// order, keeping the sums' rounding too.
#pragma once

#include <cstddef>

namespace dangerfield::detail {

inline constexpr std::size_t kMaxPieceNodes = 64;  // GaussLegendre's largest order

struct KineticPiece {
  double ddf[kMaxPieceNodes];     // wk (|v| + u.v), wk = w k2 |d|^-2, where the link moves
  double moving[kMaxPieceNodes];  // 1 where |v| > 0, else 0 (no DDF term)
  double gx[kMaxPieceNodes], gy[kMaxPieceNodes], gz[kMaxPieceNodes];  // wk dg/dv
  double hx[kMaxPieceNodes], hy[kMaxPieceNodes], hz[kMaxPieceNodes];  // (wk s) dg/dv
};

/// Nodes lo + w x_k, weights w w_k (k < n <= kMaxPieceNodes) of a link from
/// a along e, its ends' velocities va, vb, the obstacle point a + p.
/// Real-time safe.
void kinetic_piece(const double* nodes, const double* weights, std::size_t n, double lo, double w,
                   const double p[3], const double e[3], const double va[3], const double vb[3],
                   double d_min, double k2, KineticPiece& out) noexcept;

}  // namespace dangerfield::detail
