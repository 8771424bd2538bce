#include "dangerfield/mesh.hpp"

#include <algorithm>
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

ClosestPoints closest_points(const Segment& seg, const TriangleMesh& mesh, MeshQueryStats* stats,
                             int* hint) noexcept {
  const auto nodes = mesh.nodes();
  const auto tris = mesh.triangles();
  struct Entry {
    int node;
    double bound;
  };
  // Depth-first, the nearer child on top: at most one pending sibling per level.
  std::array<Entry, TriangleMesh::kMaxDepth + 1> stack;
  int top = 0;
  MeshQueryStats local;
  ClosestPoints best{std::numeric_limits<double>::infinity(), seg.a, seg.a, 0.0};
  int best_triangle = -1;
  // The hinted triangle first: its distance prunes from the root.
  if (hint != nullptr && *hint >= 0 && *hint < static_cast<int>(tris.size())) {
    ++local.triangles_tested;
    best = closest_points(seg, tris[static_cast<std::size_t>(*hint)]);
    best_triangle = *hint;
  }
  stack[top++] = {0, closest_points(seg, nodes[0].box).distance};
  ++local.nodes_visited;
  while (top > 0) {
    const Entry e = stack[--top];
    if (e.bound >= best.distance) continue;
    const TriangleMesh::Node& node = nodes[e.node];
    if (node.count > 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        if (i == best_triangle) continue;  // the hint, tested already
        ++local.triangles_tested;
        const ClosestPoints c = closest_points(seg, tris[i]);
        if (c.distance < best.distance) {
          best = c;
          best_triangle = i;
        }
      }
      if (best.distance == 0.0) break;
      continue;
    }
    const int left = e.node + 1, right = node.right;
    const double dl = closest_points(seg, nodes[left].box).distance;
    const double dr = closest_points(seg, nodes[right].box).distance;
    local.nodes_visited += 2;
    const bool left_first = dl <= dr;
    const Entry near{left_first ? left : right, left_first ? dl : dr};
    const Entry far{left_first ? right : left, left_first ? dr : dl};
    if (far.bound < best.distance) stack[top++] = far;
    if (near.bound < best.distance) stack[top++] = near;
  }
  if (stats != nullptr) *stats = local;
  if (hint != nullptr) *hint = best_triangle;
  return best;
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
