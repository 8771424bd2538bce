// Triangle meshes as obstacles (the paper's "generic triangular meshed
// surface"): an immutable mesh with a bounding-volume hierarchy of axis-aligned
// boxes, and the closest point of the mesh to a robot link.
//
// Conventions: metres, the frame of the robot's base (place the mesh when it
// is built; it does not move). The mesh is a surface: a link inside a closed
// mesh is at the distance of the nearest face, not in contact.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "dangerfield/geometry.hpp"

namespace dangerfield {

/// A triangle mesh with its bounding-volume hierarchy, built once (setup:
/// allocates, throws) and read-only afterwards.
///
/// The hierarchy is a binary tree of AABBs, split at the median centroid along
/// the longest axis of the centroids' bounds, at most kLeafSize triangles per
/// leaf. Median splits keep it balanced: depth <= ceil(log2(T / kLeafSize)) + 1,
/// which bounds the query's fixed-size stack.
class TriangleMesh {
 public:
  static constexpr int kLeafSize = 4;
  static constexpr int kMaxDepth = 48;

  /// One node in depth-first order: an inner node's children are the next
  /// node and `right`; a leaf holds triangles [first, first + count).
  struct Node {
    Aabb box;
    int first = 0;
    int count = 0;  ///< > 0 for a leaf.
    int right = -1;
  };

  /// From vertices and faces (indices into vertices). Throws
  /// dangerfield::Error for no faces, a non-finite vertex or an index out
  /// of range (naming the face). Degenerate faces are kept (closest_points
  /// handles them).
  TriangleMesh(std::span<const Vec3> vertices, std::span<const std::array<int, 3>> faces);
  /// From triangles; throws for none or a non-finite coordinate.
  explicit TriangleMesh(std::vector<Triangle> triangles);

  /// The triangles in the hierarchy's order.
  std::span<const Triangle> triangles() const noexcept { return triangles_; }
  std::span<const Node> nodes() const noexcept { return nodes_; }
  const Aabb& bounds() const noexcept { return nodes_.front().box; }
  int depth() const noexcept { return depth_; }
  /// Distinct for every mesh built (copies share it: same triangles), so that
  /// a MeshQueryCache knows the mesh it was made for.
  std::uint64_t id() const noexcept { return id_; }

 private:
  void build();
  int build_node(int first, int count, int depth, std::vector<Vec3>& centroids);

  std::vector<Triangle> triangles_;
  std::vector<Node> nodes_;
  int depth_ = 0;
  std::uint64_t id_ = 0;
};

/// Work done by one mesh query.
struct MeshQueryStats {
  int nodes_visited = 0;     ///< Hierarchy nodes whose box was reached.
  int triangles_tested = 0;  ///< Segment-triangle queries.
};

/// What earlier queries of one moving segment (a link) learnt of one mesh:
/// lower bounds on the segment's distance to each node and triangle. A
/// distance found at an earlier query, less how far the segment has moved
/// since, bounds it now (the distance to a fixed set is 1-Lipschitz in the
/// segment's end points, and the motion is max(|da|, |db|), summed over the
/// queries in between). A query given the cache skips the box and triangle
/// distances that its bound already shows cannot beat the best so far, and
/// makes the same decisions as without it, so its result is bit for bit the
/// same. Made at setup (allocates one double per node and triangle); the
/// query never allocates.
namespace detail {
class MeshWalk;
}  // namespace detail

class MeshQueryCache {
 public:
  MeshQueryCache() = default;  ///< for no mesh: a query ignores it
  explicit MeshQueryCache(const TriangleMesh& mesh);

  bool is_for(const TriangleMesh& mesh) const noexcept {
    return mesh_id_ != 0 && mesh_id_ == mesh.id();  // the id's mesh sized the keys
  }
  /// Forgets every bound (the next query computes what a query without the
  /// cache does). Real-time safe.
  void clear() noexcept;

 private:
  friend class detail::MeshWalk;  // closest_points(Segment, TriangleMesh)'s
  // Moves to `segment`; returns the travel the keys are relative to.
  double move_to(const Segment& segment) noexcept;

  std::uint64_t mesh_id_ = 0;
  bool has_last_ = false;
  Segment last_{};
  // Each key is a distance found plus the travel when it was found (-inf:
  // none), so that its bound now is key - travel_.
  double travel_ = 0.0;
  int backoff_ = 0, skip_ = 0;       // queries without the hint's proof, after failures
  std::vector<double> node_key_;     // the node's box
  std::vector<double> subtree_key_;  // the least of its triangles' keys
  std::vector<double> triangle_key_;
};

/// The mesh's point closest to the segment (witnesses and s as for the
/// primitives). Branch and bound over the hierarchy: the exact segment-AABB
/// distance of each child is its lower bound, the nearer child first, pruned
/// against the best triangle so far; stops at contact. The result is the
/// exact minimum over all triangles (a tie may pick another minimiser).
/// `hint` (optional): in, a triangle to try first (any index; -1 none), whose
/// distance then prunes from the root (the last cycle's nearest triangle is
/// usually still the nearest); out, the nearest triangle's index.
/// `cache` (optional; ignored unless made for this mesh): the bounds of this
/// segment's earlier queries, updated; the result is the same with or
/// without it, at less work when the segment moved little.
/// Real-time safe.
ClosestPoints closest_points(const Segment& segment, const TriangleMesh& mesh,
                             MeshQueryStats* stats = nullptr, int* hint = nullptr,
                             MeshQueryCache* cache = nullptr) noexcept;
ClosestPoints closest_points(const Capsule& capsule, const TriangleMesh& mesh) noexcept;

/// The 12 triangles of a box's surface (2 per face, outward winding).
std::array<Triangle, 12> box_triangles(const Box& box) noexcept;

}  // namespace dangerfield
