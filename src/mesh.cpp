#include "dangerfield/mesh.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "dangerfield/error.hpp"

namespace dangerfield {
namespace {

bool finite(const Triangle& t) noexcept {
  return t.a.allFinite() && t.b.allFinite() && t.c.allFinite();
}

Aabb bounds_of(std::span<const Triangle> tris) noexcept {
  Aabb box{Vec3::Constant(std::numeric_limits<double>::infinity()),
           Vec3::Constant(-std::numeric_limits<double>::infinity())};
  for (const Triangle& t : tris)
    for (const Vec3* v : {&t.a, &t.b, &t.c}) {
      box.lo = box.lo.cwiseMin(*v);
      box.hi = box.hi.cwiseMax(*v);
    }
  return box;
}

}  // namespace

TriangleMesh::TriangleMesh(std::span<const Vec3> vertices,
                           std::span<const std::array<int, 3>> faces) {
  triangles_.reserve(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    for (const int i : faces[f])
      if (i < 0 || static_cast<std::size_t>(i) >= vertices.size())
        throw Error("mesh face " + std::to_string(f),
                    "vertex index " + std::to_string(i) + " outside 0.." +
                        std::to_string(vertices.size()) + " (exclusive)");
    triangles_.push_back({vertices[faces[f][0]], vertices[faces[f][1]], vertices[faces[f][2]]});
  }
  build();
}

TriangleMesh::TriangleMesh(std::vector<Triangle> triangles) : triangles_(std::move(triangles)) {
  build();
}

void TriangleMesh::build() {
  if (triangles_.empty()) throw Error("mesh", "expected at least one triangle");
  for (std::size_t f = 0; f < triangles_.size(); ++f)
    if (!finite(triangles_[f]))
      throw Error("mesh face " + std::to_string(f), "expected finite vertex coordinates");
  if (triangles_.size() > static_cast<std::size_t>(std::numeric_limits<int>::max() / 2))
    throw Error("mesh", "expected fewer triangles than " +
                            std::to_string(std::numeric_limits<int>::max() / 2));
  std::vector<Vec3> centroids(triangles_.size());
  for (std::size_t i = 0; i < triangles_.size(); ++i)
    centroids[i] = (triangles_[i].a + triangles_[i].b + triangles_[i].c) / 3.0;
  nodes_.reserve(2 * (triangles_.size() / kLeafSize + 1));
  build_node(0, static_cast<int>(triangles_.size()), 1, centroids);
  // Median splits bound the depth by ceil(log2(T / kLeafSize)) + 1 (~30 for
  // 2^31 triangles): the query's stack holds kMaxDepth + 1 entries.
  if (depth_ > kMaxDepth) throw std::logic_error("mesh: hierarchy deeper than kMaxDepth");
  static std::atomic<std::uint64_t> next_id{1};
  id_ = next_id.fetch_add(1, std::memory_order_relaxed);
}

MeshQueryCache::MeshQueryCache(const TriangleMesh& mesh)
    : mesh_id_(mesh.id()),
      node_key_(mesh.nodes().size()),
      subtree_key_(mesh.nodes().size()),
      triangle_key_(mesh.triangles().size()) {
  clear();
}

void MeshQueryCache::clear() noexcept {
  has_last_ = false;
  travel_ = 0.0;
  backoff_ = skip_ = 0;
  std::fill(node_key_.begin(), node_key_.end(), -std::numeric_limits<double>::infinity());
  std::fill(subtree_key_.begin(), subtree_key_.end(), -std::numeric_limits<double>::infinity());
  std::fill(triangle_key_.begin(), triangle_key_.end(), -std::numeric_limits<double>::infinity());
}

double MeshQueryCache::move_to(const Segment& segment) noexcept {
  // Every point a + s (b - a) moves by (1 - s) da + s db: at most max(|da|, |db|).
  if (has_last_) {
    const double moved = std::max((segment.a - last_.a).norm(), (segment.b - last_.b).norm());
    if (!std::isfinite(moved)) {
      clear();
    } else {
      travel_ += moved;
    }
  }
  // Re-base now and then so that the travel, and its rounding, stay small:
  // key - travel is kept, rounded (covered by the query's margin).
  constexpr double kRebase_m = 0.1;
  if (travel_ > kRebase_m) {
    for (double& k : node_key_) k -= travel_;
    for (double& k : subtree_key_) k -= travel_;
    for (double& k : triangle_key_) k -= travel_;
    travel_ = 0.0;
  }
  last_ = segment;
  has_last_ = true;
  return travel_;
}

// Builds the subtree of triangles [first, first + count) and returns its index.
int TriangleMesh::build_node(int first, int count, int depth, std::vector<Vec3>& centroids) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.push_back({bounds_of(std::span(triangles_).subspan(first, count)), first, count, -1});
  depth_ = std::max(depth_, depth);
  if (count <= kLeafSize) return index;
  // Median centroid along the longest axis of the centroids' bounds.
  Vec3 lo = centroids[first], hi = centroids[first];
  for (int i = first; i < first + count; ++i) {
    lo = lo.cwiseMin(centroids[i]);
    hi = hi.cwiseMax(centroids[i]);
  }
  int axis = 0;
  (hi - lo).maxCoeff(&axis);
  const int half = count / 2;
  std::vector<int> order(count);
  std::iota(order.begin(), order.end(), first);
  std::nth_element(order.begin(), order.begin() + half, order.end(),
                   [&](int x, int y) { return centroids[x][axis] < centroids[y][axis]; });
  std::vector<Triangle> tris(count);
  std::vector<Vec3> cents(count);
  for (int i = 0; i < count; ++i) {
    tris[i] = triangles_[order[i]];
    cents[i] = centroids[order[i]];
  }
  std::copy(tris.begin(), tris.end(), triangles_.begin() + first);
  std::copy(cents.begin(), cents.end(), centroids.begin() + first);
  nodes_[index].count = 0;
  build_node(first, half, depth + 1, centroids);
  const int right = build_node(first + half, count - half, depth + 1, centroids);
  nodes_[index].right = right;
  return index;
}

namespace detail {

// One query of closest_points(Segment, TriangleMesh): the hinted triangle,
// then the proof that it is still the nearest (with a cache), else the walk.
class MeshWalk {
 public:
  MeshWalk(const Segment& seg, const TriangleMesh& mesh, MeshQueryCache* cache) noexcept
      : seg_(seg),
        nodes_(mesh.nodes()),
        tris_(mesh.triangles()),
        // The cache's bounds, if it is this mesh's: a box or triangle whose
        // bound is at least the best so far is skipped, as the exact distance
        // (never below the bound) would have been rejected.
        cached_(cache != nullptr && cache->is_for(mesh) && seg.a.allFinite() && seg.b.allFinite()),
        cache_(cached_ ? cache : nullptr),
        travel_(cached_ ? cache->move_to(seg) : 0.0),
        best_{std::numeric_limits<double>::infinity(), seg.a, seg.a, 0.0} {}

  // The hinted triangle first: its distance prunes from the root.
  void start_from(int hint) noexcept {
    if (hint < 0 || hint >= static_cast<int>(tris_.size())) return;
    best_ = triangle(hint);
    best_triangle_ = hint;
  }

  // With bounds, first try to show that no triangle is nearer than the hint:
  // the walk would then keep the hint. Most cycles it is still the nearest,
  // and only its tied neighbours (whose bounds cannot tell) and the triangles
  // the link came close to are computed. After a few triangles without a
  // proof, the walk takes over. Where the hint is often beaten (a fine mesh),
  // a failed proof is work thrown away: after each failure the next few
  // queries go straight to the walk, twice as many after each failure in a row.
  bool hint_is_nearest() noexcept {
    if (!cached_ || best_triangle_ < 0) return false;
    if (cache_->skip_ > 0) {
      --cache_->skip_;
      return false;
    }
    budget_ = 4 * TriangleMesh::kLeafSize;
    nearer_ = false;
    (void)verify(0, best_.distance);
    if (!nearer_) {
      cache_->backoff_ = 0;
      return true;
    }
    cache_->backoff_ = std::min(2 * cache_->backoff_ + 1, 31);
    cache_->skip_ = cache_->backoff_;
    return false;
  }

  // Depth-first, the nearer child on top: at most one pending sibling per level.
  void walk() noexcept {
    std::array<Entry, TriangleMesh::kMaxDepth + 1> stack;
    int top = 0;
    if (!(cached_ && beaten(cache_->node_key_[0], best_.distance)))
      stack[top++] = {0, box_distance(0)};
    while (top > 0) {
      const Entry e = stack[--top];
      if (e.bound >= best_.distance) continue;
      const TriangleMesh::Node& node = nodes_[static_cast<std::size_t>(e.node)];
      if (node.count > 0) {
        test_leaf(node);
        if (best_.distance == 0.0) break;
        continue;
      }
      // A child skipped by its bound is one the exact distance would not push.
      const int left = e.node + 1, right = node.right;
      const double dl = skipped(left) ? kInf : box_distance(left);
      const double dr = skipped(right) ? kInf : box_distance(right);
      const bool left_first = dl <= dr;
      const Entry near{left_first ? left : right, left_first ? dl : dr};
      const Entry far{left_first ? right : left, left_first ? dr : dl};
      if (far.bound < best_.distance) stack[top++] = far;
      if (near.bound < best_.distance) stack[top++] = near;
    }
  }

  const ClosestPoints& best() const noexcept { return best_; }
  int best_triangle() const noexcept { return best_triangle_; }
  const MeshQueryStats& stats() const noexcept { return stats_; }

 private:
  struct Entry {
    int node;
    double bound;
  };
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  static constexpr double kNone = -std::numeric_limits<double>::infinity();

  // A bound `key` shows that its box or triangle cannot beat `best`. The
  // margin covers the rounding of the distances and of the travel (a few ulp
  // of metres).
  bool beaten(double key, double best) const noexcept {
    return key - travel_ - (1e-9 + 1e-12 * std::abs(key)) >= best;
  }
  bool skipped(int n) const noexcept {
    return cached_ && beaten(cache_->node_key_[static_cast<std::size_t>(n)], best_.distance);
  }
  // The exact distances, recorded as keys.
  double box_distance(int n) noexcept {
    ++stats_.nodes_visited;
    const double d = closest_points(seg_, nodes_[static_cast<std::size_t>(n)].box).distance;
    if (cached_) cache_->node_key_[static_cast<std::size_t>(n)] = d + travel_;
    return d;
  }
  ClosestPoints triangle(int t) noexcept {
    ++stats_.triangles_tested;
    const ClosestPoints c = closest_points(seg_, tris_[static_cast<std::size_t>(t)]);
    if (cached_) cache_->triangle_key_[static_cast<std::size_t>(t)] = c.distance + travel_;
    return c;
  }
  void test_leaf(const TriangleMesh::Node& node) noexcept {
    for (int i = node.first; i < node.first + node.count; ++i) {
      if (i == best_triangle_) continue;  // the hint, tested already
      if (cached_ && beaten(cache_->triangle_key_[static_cast<std::size_t>(i)], best_.distance))
        continue;
      const ClosestPoints c = triangle(i);
      if (c.distance < best_.distance) {
        best_ = c;
        best_triangle_ = i;
      }
    }
  }
  // The subtree of node n has no triangle nearer than d: passed over on its
  // triangles' bounds (their least key, kept per node), or on its box's; a
  // box distance is computed only above triangles never computed. Sets
  // nearer_ when one is (or the budget is spent); returns the subtree's key.
  double verify(int n, double d) noexcept {
    double& sub = cache_->subtree_key_[static_cast<std::size_t>(n)];
    if (beaten(sub, d) || beaten(cache_->node_key_[static_cast<std::size_t>(n)], d)) return sub;
    if (cache_->node_key_[static_cast<std::size_t>(n)] == kNone && sub == kNone &&
        beaten(box_distance(n) + travel_, d))
      return sub;
    const TriangleMesh::Node& node = nodes_[static_cast<std::size_t>(n)];
    double least = kInf;
    if (node.count == 0) {
      least = verify(n + 1, d);
      if (nearer_) return sub;
      least = std::min(least, verify(node.right, d));
      if (nearer_) return sub;
    } else {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const double key = cache_->triangle_key_[static_cast<std::size_t>(i)];
        if (i != best_triangle_ && !beaten(key, d)) {
          nearer_ = --budget_ < 0 || triangle(i).distance < d;
          if (nearer_) return sub;
        }
        least = std::min(least, cache_->triangle_key_[static_cast<std::size_t>(i)]);
      }
    }
    sub = least;
    return least;
  }

  const Segment& seg_;
  std::span<const TriangleMesh::Node> nodes_;
  std::span<const Triangle> tris_;
  bool cached_;
  MeshQueryCache* cache_;
  double travel_;
  MeshQueryStats stats_;
  ClosestPoints best_;
  int best_triangle_ = -1;
  int budget_ = 0;
  bool nearer_ = false;
};

}  // namespace detail

ClosestPoints closest_points(const Segment& seg, const TriangleMesh& mesh, MeshQueryStats* stats,
                             int* hint, MeshQueryCache* cache) noexcept {
  detail::MeshWalk query(seg, mesh, cache);
  if (hint != nullptr) query.start_from(*hint);
  if (query.hint_is_nearest()) {
    if (stats != nullptr) *stats = query.stats();
    return query.best();  // the hint stays
  }
  query.walk();
  if (stats != nullptr) *stats = query.stats();
  if (hint != nullptr) *hint = query.best_triangle();
  return query.best();
}

ClosestPoints closest_points(const Capsule& capsule, const TriangleMesh& mesh) noexcept {
  return inflate(closest_points(capsule.axis, mesh), capsule.radius);
}

std::array<Triangle, 12> box_triangles(const Box& box) noexcept {
  // Corner k has the sign pattern of bits (x: 1, y: 2, z: 4).
  std::array<Vec3, 8> v;
  for (int k = 0; k < 8; ++k) {
    const Vec3 sign((k & 1) ? 1.0 : -1.0, (k & 2) ? 1.0 : -1.0, (k & 4) ? 1.0 : -1.0);
    v[k] = box.center + box.rotation * sign.cwiseProduct(box.half_extents);
  }
  // Each face as a quad around its rim, split on a diagonal, then wound so
  // that the normal points away from the centre.
  constexpr int kFaces[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1},
                                {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  std::array<Triangle, 12> out;
  for (int f = 0; f < 6; ++f) {
    const int* q = kFaces[f];
    out[2 * f] = {v[q[0]], v[q[1]], v[q[2]]};
    out[2 * f + 1] = {v[q[0]], v[q[2]], v[q[3]]};
    for (Triangle* t : {&out[2 * f], &out[2 * f + 1]})
      if ((t->b - t->a).cross(t->c - t->a).dot(t->a + t->b + t->c - 3.0 * box.center) < 0.0)
        std::swap(t->b, t->c);
  }
  return out;
}

}  // namespace dangerfield
