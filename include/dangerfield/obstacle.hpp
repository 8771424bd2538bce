// Obstacles: the primitives a person, a tracker or a cell is made of, and
// everything the library does with one of them. Adding a type to `Obstacle`
// means handling it here (every std::visit ends in a static_assert, so the
// compiler names each place) and in the file reader (src/io/obstacle_reader.cpp);
// docs/architecture.md has the checklist.
#pragma once

#include <deque>
#include <iterator>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "dangerfield/geometry.hpp"
#include "dangerfield/mesh.hpp"
#include "dangerfield/point_cloud.hpp"

namespace dangerfield {

/// Obstacle primitives (m): a point, a segment, a triangle, a sphere, a
/// capsule (a limb with its radius), an oriented box, a triangle mesh. For a
/// solid the field is evaluated at its surface point closest to the link, for
/// a mesh at its point closest to the link.
struct Point {
  Vec3 p;
};
/// A triangle mesh by reference: the mesh must outlive every use of the obstacle.
struct MeshRef {
  const TriangleMesh* mesh = nullptr;
};
using Obstacle = std::variant<Point, Segment, Triangle, Sphere, Capsule, Box, MeshRef>;

/// What a controller knows of one obstacle primitive beside its shape: one
/// per primitive, beside the obstacle list (PeopleTracks::obstacle_info()).
struct ObstacleInfo {
  /// C of ISO 13855 for this primitive (m, >= 0 and finite): how far the body
  /// part it stands for may reach past it (an untracked leg from its hip, the
  /// legs of the paper's person past the torso); SSM adds it to S_p.
  double intrusion_m = 0.0;
  /// The age of this primitive's data at this cycle (s, >= 0; +inf: unknown):
  /// capture to now, the tracker's latency included; a part the last frames
  /// did not see is as old as the frame that did (PeopleTracks). Its T_r
  /// and its growth count it.
  double age_s = 0.0;
  /// Its person has a hand on the tool: while the supervisor is hand guiding
  /// (suspended under a push), this person's pairs leave the SSM guard and
  /// the field's growth, and no one else's do.
  bool on_tool = false;
  /// Its person's first frame: just seen for the first time. A person first
  /// seen inside S_p is a protective stop for the SSM controllers: no
  /// reachable set of an earlier frame accounted for them.
  bool first_frame = false;
};

/// The names of the obstacle types in the file formats, in the variant's
/// order: one table for type_name() and the readers' messages.
inline constexpr std::string_view kObstacleTypeNames[] = {
    "point", "segment", "triangle", "sphere", "capsule", "box", "mesh"};
static_assert(std::size(kObstacleTypeNames) == std::variant_size_v<Obstacle>,
              "kObstacleTypeNames: one name per obstacle type");

/// The name of an obstacle's type in the file formats. Real-time safe.
inline std::string_view type_name(const Obstacle& obstacle) noexcept {
  return kObstacleTypeNames[obstacle.index()];
}

/// True if every coordinate is finite, radii and box extents are >= 0, a
/// box's rotation is a rotation (is_rotation()) and a mesh reference is set
/// (a mesh is checked when it is built). Real-time safe.
bool is_valid(const Obstacle& obstacle) noexcept;

/// Closest points of one robot link to one obstacle primitive (the
/// primitive's own closest_points() of geometry.hpp / mesh.hpp). Real-time safe.
ClosestPoints closest_points(const Segment& link, const Obstacle& obstacle) noexcept;

/// Signed clearance of a link (its axis and radius, m) to an obstacle: the
/// distance between the surfaces, and when they overlap minus the depth of
/// the overlap. Solids: a sphere and a capsule through their centre and axis
/// distance, a box by penetration_depth() (so -radius - depth inside it).
/// Points, segments, triangles and meshes have no inside: their clearance is
/// at least -radius (a link crossing a mesh is -radius deep). Real-time safe.
double signed_clearance(const Segment& link, double radius, const Obstacle& obstacle) noexcept;
/// The same with `cp` = closest_points(link, obstacle) already computed:
/// apart, the clearance is cp's distance less the radius; only shapes that
/// touch or overlap are measured again (their depth). Real-time safe.
inline double signed_clearance(const Segment& link, double radius, const Obstacle& obstacle,
                               const ClosestPoints& cp) noexcept {
  return cp.distance > 0.0 ? cp.distance - radius : signed_clearance(link, radius, obstacle);
}

/// Samples the surfaces of obstacle primitives about `spacing_m` apart and
/// appends the points to `out`, each primitive's points weighing
/// `weight_per_primitive` in all: points as themselves, segments along their
/// length, triangles on a grid over the face, spheres on a Fibonacci lattice,
/// capsules in rings over the cylinder and both caps, boxes and meshes
/// triangle by triangle (each its share of the weight by area; shared edges
/// are sampled by both of their triangles). Real-time safe within
/// out's reserved capacity (it allocates beyond it). spacing_m > 0.
void sample_surfaces(std::span<const Obstacle> obstacles, double spacing_m, PointCloud& out,
                     double weight_per_primitive = 1.0);

/// Triangles that draw an obstacle (for the 3-D replay; setup, allocates):
/// a triangle as itself, a box's 12, a mesh's own; a sphere and a capsule
/// tessellated with edges of about `edge_m` (> 0) on their surface; a point
/// and a segment, which have no surface, as a thin marker of `edge_m` / 4
/// across (an octahedron, a triangular prism). Appends to `out`.
void append_drawing(const Obstacle& obstacle, double edge_m, std::vector<Triangle>& out);

/// Owns the meshes that MeshRef obstacles point to: addresses stay valid for
/// the store's lifetime (a deque never moves its elements).
class MeshStore {
 public:
  const TriangleMesh& add(TriangleMesh mesh) { return meshes_.emplace_back(std::move(mesh)); }
  std::size_t size() const noexcept { return meshes_.size(); }

 private:
  std::deque<TriangleMesh> meshes_;
};

/// A cell's fixed obstacles (base frame), their names, and the meshes the
/// MeshRefs among them point to (shared: copies stay valid).
struct StaticObstacles {
  std::vector<Obstacle> obstacles;
  std::vector<std::string> names;
  std::shared_ptr<MeshStore> meshes = std::make_shared<MeshStore>();
};

}  // namespace dangerfield
