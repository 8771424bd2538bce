// Point clouds (structure of arrays) and their voxel filter.
#include "dangerfield/point_cloud.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "require.hpp"

namespace dangerfield {

void PointCloud::reserve(std::size_t n) {
  x.reserve(n);
  y.reserve(n);
  z.reserve(n);
  w.reserve(n);
}

void PointCloud::clear() noexcept {
  x.clear();
  y.clear();
  z.clear();
  w.clear();
}

void PointCloud::push_back(const Vec3& p, double weight) {
  x.push_back(p.x());
  y.push_back(p.y());
  z.push_back(p.z());
  w.push_back(weight);
}

bool PointCloud::valid() const noexcept {
  if (y.size() != x.size() || z.size() != x.size() || w.size() != x.size()) return false;
  return view().valid();
}

bool PointCloudView::valid() const noexcept {
  if (n > 0 && (x == nullptr || y == nullptr || z == nullptr || w == nullptr)) return false;
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]) || !std::isfinite(z[i]) ||
        !std::isfinite(w[i]) || w[i] < 0.0)
      return false;
  return true;
}

const char* to_string(CloudPrecision precision) noexcept {
  return precision == CloudPrecision::kFloat32 ? "float32" : "double";
}

bool cloud_precision_from_string(const std::string& name, CloudPrecision& out) noexcept {
  for (const CloudPrecision p : {CloudPrecision::kDouble, CloudPrecision::kFloat32})
    if (name == to_string(p)) {
      out = p;
      return true;
    }
  return false;
}

void CloudParams::validate() const {
  detail::require(cutoff_m > 0.0, "cutoff_m", "a value > 0 (m; infinity: no cut-off)", cutoff_m);
  detail::require(std::isfinite(exact_ratio) && exact_ratio >= 0.0, "exact_ratio",
                  "a finite value >= 0", exact_ratio);
}

CloudWorkspace::CloudWorkspace(std::size_t n)
    : capacity(n), px(n), py(n), pz(n), w(n), exact(n), fx(n), fy(n), fz(n), fw(n), fh2(n) {}

VoxelFilter::VoxelFilter(double voxel_m, std::size_t capacity)
    : voxel_(voxel_m), capacity_(capacity), keys_(capacity), order_(capacity) {
  detail::require(std::isfinite(voxel_m) && voxel_m > 0.0, "voxel_m", "a finite value > 0 (m)",
                  voxel_m);
}

bool VoxelFilter::filter(const PointCloud& in, PointCloud& out) noexcept {
  out.clear();
  const std::size_t n = in.size();
  if (n > capacity_ || out.x.capacity() < n) return false;
  // 21 bits per axis, offset so that the key is unsigned.
  constexpr double kHalf = 1 << 20;
  for (std::size_t i = 0; i < n; ++i) {
    const double c[3] = {std::floor(in.x[i] / voxel_), std::floor(in.y[i] / voxel_),
                         std::floor(in.z[i] / voxel_)};
    std::uint64_t key = 0;
    for (const double v : c) {
      if (!(v >= -kHalf && v < kHalf)) return false;
      key = (key << 21) | static_cast<std::uint64_t>(v + kHalf);
    }
    keys_[i] = key;
    order_[i] = static_cast<std::uint32_t>(i);
  }
  std::sort(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(n),
            [&](std::uint32_t a, std::uint32_t b) { return keys_[a] < keys_[b]; });
  for (std::size_t i = 0; i < n;) {
    std::size_t j = i;
    double sx = 0.0, sy = 0.0, sz = 0.0, sw = 0.0;
    for (; j < n && keys_[order_[j]] == keys_[order_[i]]; ++j) {
      const std::uint32_t k = order_[j];
      sx += in.w[k] * in.x[k];
      sy += in.w[k] * in.y[k];
      sz += in.w[k] * in.z[k];
      sw += in.w[k];
    }
    // A voxel of zero weight keeps its first point (it contributes nothing).
    const std::uint32_t first = order_[i];
    if (sw > 0.0)
      out.push_back(Vec3(sx / sw, sy / sw, sz / sw), sw);
    else
      out.push_back(in.point(first), 0.0);
    i = j;
  }
  return true;
}

}  // namespace dangerfield
