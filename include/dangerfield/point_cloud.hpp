// Dense obstacles: point clouds (depth cameras, sampled surfaces), each
// point an obstacle point for every link. Stored as a structure of arrays so
// that the field's inner loop vectorises; DangerField::evaluate_cloud()
// computes their field (dangerfield/danger_field.hpp).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "dangerfield/geometry.hpp"

namespace dangerfield {

/// A cloud's points where they already are, without a copy: four arrays of
/// `n` values (x, y, z in m, base frame; the weights), e.g. a PointCloud's
/// vectors or the rows of a (4, N) array. The arrays must outlive the view.
struct PointCloudView {
  const double* x = nullptr;
  const double* y = nullptr;
  const double* z = nullptr;
  const double* w = nullptr;
  std::size_t n = 0;
  std::size_t size() const noexcept { return n; }
  Vec3 point(std::size_t i) const noexcept { return {x[i], y[i], z[i]}; }
  /// Every coordinate finite and every weight finite and >= 0. Real-time safe.
  bool valid() const noexcept;
};

/// Points (m, base frame) with weights: a weight is how many sensor points a
/// point stands for (1 for raw points, the count for a voxel's centroid), and
/// multiplies its field.
struct PointCloud {
  std::vector<double> x, y, z, w;

  std::size_t size() const noexcept { return x.size(); }
  bool empty() const noexcept { return x.empty(); }
  void reserve(std::size_t n);
  void clear() noexcept;
  /// Setup or offline (may allocate beyond the reserved capacity).
  void push_back(const Vec3& p, double weight = 1.0);
  Vec3 point(std::size_t i) const noexcept { return {x[i], y[i], z[i]}; }
  /// Every coordinate finite and every weight finite and >= 0 (and the four
  /// vectors of one size). Real-time safe.
  bool valid() const noexcept;
  /// The points as a view (valid while the cloud is not changed). Real-time safe.
  PointCloudView view() const noexcept {
    return {x.data(), y.data(), z.data(), w.data(), x.size()};
  }
};

/// The arithmetic of evaluate_cloud()'s fast points (the fixed rule).
enum class CloudPrecision {
  kDouble,   ///< Double precision: the reference.
  kFloat32,  ///< Single-precision lanes (twice as many per vector), summed in
             ///< blocks of 2048 points and then in double; the points near a
             ///< link stay exact in double. Error against kDouble:
             ///< docs/benchmarks.md ("Point clouds in single precision").
};

/// "double" or "float32". Real-time safe.
const char* to_string(CloudPrecision precision) noexcept;
/// The precision a name gives; false (out unchanged) for another name.
bool cloud_precision_from_string(const std::string& name, CloudPrecision& out) noexcept;

/// How evaluate_cloud() treats the points of each link.
struct CloudParams {
  /// Points further than this from a link's axis are skipped for that link
  /// (m), > 0. Error bound per skipped point and link, docs/benchmarks.md:
  /// SDF <= k1 w / R, DDF <= 2 k2 w max(|va|, |vb|) / R^2 (defaults l1 = 1, l3 = 2).
  double cutoff_m = std::numeric_limits<double>::infinity();
  /// Points closer than this fraction of the link's length to its axis get the
  /// graded integration of link_field(); the others a fixed 16-node
  /// Gauss-Legendre rule on each side of the link's slowest point. At 0.2 its
  /// worst relative error seen is 1e-5 on SDF and dSDF/dq, 8e-4 on DDF and
  /// dDF/dqd (tests/test_point_cloud.cpp).
  double exact_ratio = 0.2;
  CloudPrecision precision = CloudPrecision::kDouble;
  void validate() const;  ///< Throws Error naming the value.
};

/// What one evaluate_cloud() did, per link-point pair.
struct CloudStats {
  long fast = 0;   ///< Fixed-rule (vectorised) pairs.
  long exact = 0;  ///< Graded pairs (near the link, or exponents other than 1, 1, 2).
  long cut = 0;    ///< Beyond the cut-off.
};

/// Scratch of evaluate_cloud(), allocated once for up to `capacity` points.
struct CloudWorkspace {
  explicit CloudWorkspace(std::size_t capacity);
  std::size_t capacity;
  std::vector<double> px, py, pz, w;  // the fast points of one link, relative to its end a
  std::vector<std::uint32_t> exact;   // indices of its exact points
  // kFloat32: every point relative to a, its weight where it is fast (else 0),
  // its squared distance to the link.
  std::vector<float> fx, fy, fz, fw, fh2;
};

/// Voxel down-sampling: one point per occupied voxel of edge `voxel_m`, at the
/// weighted centroid of the points in it, with their total weight. Each point
/// moves by at most sqrt(3) voxel_m. Buffers are sized once for `capacity`
/// points; filter() is then real-time safe.
class VoxelFilter {
 public:
  VoxelFilter(double voxel_m, std::size_t capacity);
  /// Filters `in` into `out` (out is cleared; capacity must hold in.size()).
  /// Returns false, leaving out empty, if in has more points than the capacity
  /// or a point outside +-(2^20 voxels) of the origin.
  bool filter(const PointCloud& in, PointCloud& out) noexcept;
  double voxel_m() const noexcept { return voxel_; }

 private:
  double voxel_;
  std::size_t capacity_;
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> order_;
};

}  // namespace dangerfield
