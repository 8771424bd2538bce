// Our closest-point routines against FCL 0.7's equivalent queries on the same
// inputs (tests/fcl_reference.hpp: the calls the tests use as reference).
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>
#include <vector>

#include "dangerfield/mesh.hpp"
#include "fcl_reference.hpp"
#include "mesh_shapes.hpp"
#include "test_util.hpp"

namespace {

using namespace dangerfield;

constexpr int kCases = 1024;  // inputs cycled through, so that no branch predictor learns one
constexpr double kMeshRadius = 0.6;  // m: a machine-sized closed surface

struct Inputs {
  std::vector<Segment> s1, s2;
  std::vector<Triangle> tri;
  std::vector<Sphere> sph;
  std::vector<Box> box;
  std::vector<Segment> near_mesh;  // links 2-50 cm outside the unit-scale sphere mesh
  Inputs() {
    testing::Rng rng(7);
    for (int i = 0; i < kCases; ++i) {
      s1.push_back({rng.vec3(), rng.vec3()});
      s2.push_back({rng.vec3(), rng.vec3()});
      tri.push_back({rng.vec3(), rng.vec3(), rng.vec3()});
      sph.push_back({rng.vec3(), rng.uniform(0.0, 0.3)});
      box.push_back({rng.vec3(), rng.rotation(), rng.vec3(0.4).cwiseAbs()});
      const Vec3 p = rng.unit() * (kMeshRadius + rng.uniform(0.02, 0.5));
      near_mesh.push_back({p, p + rng.unit() * rng.uniform(0.1, 0.5)});
    }
  }
};
const Inputs& inputs() {
  static const Inputs in;
  return in;
}

template <typename F>
void run(benchmark::State& state, F f) {
  int i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f(i));
    i = (i + 1) & (kCases - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_SegmentPoint_Ours(benchmark::State& st) {
  run(st, [&](int i) { return closest_points(inputs().s1[i], inputs().sph[i].center).distance; });
}
void BM_SegmentPoint_FCL(benchmark::State& st) {
  run(st, [&](int i) {
    return testing::fcl_segment_sphere(inputs().s1[i], {inputs().sph[i].center, 0.0}).distance;
  });
}
void BM_SegmentSegment_Ours(benchmark::State& st) {
  run(st, [&](int i) { return closest_points(inputs().s1[i], inputs().s2[i]).distance; });
}
void BM_SegmentSegment_FCL(benchmark::State& st) {
  run(st,
      [&](int i) { return testing::fcl_segment_segment(inputs().s1[i], inputs().s2[i]).distance; });
}
void BM_SegmentTriangle_Ours(benchmark::State& st) {
  run(st, [&](int i) { return closest_points(inputs().s1[i], inputs().tri[i]).distance; });
}
void BM_SegmentTriangle_FCL(benchmark::State& st) {
  run(st, [&](int i) {
    return testing::fcl_segment_triangle(inputs().s1[i], inputs().tri[i]).distance;
  });
}
void BM_SegmentSphere_Ours(benchmark::State& st) {
  run(st, [&](int i) { return closest_points(inputs().s1[i], inputs().sph[i]).distance; });
}
void BM_SegmentSphere_FCL(benchmark::State& st) {
  run(st,
      [&](int i) { return testing::fcl_segment_sphere(inputs().s1[i], inputs().sph[i]).distance; });
}

void BM_SegmentBox_Ours(benchmark::State& st) {
  run(st, [&](int i) { return closest_points(inputs().s1[i], inputs().box[i]).distance; });
}
void BM_SegmentBox_FCL(benchmark::State& st) {
  run(st,
      [&](int i) { return testing::fcl_segment_box(inputs().s1[i], inputs().box[i]).distance; });
}

// Sphere meshes of about T triangles, built once per T.
const std::vector<Triangle>& sphere_mesh_triangles(int t) {
  static std::map<int, std::vector<Triangle>> meshes;
  auto it = meshes.find(t);
  if (it == meshes.end())
    it = meshes.emplace(t, testing::sphere_of_about(t, Vec3::Zero(), kMeshRadius)).first;
  return it->second;
}

// The hierarchy: the closest point of the mesh to a link 2-50 cm away.
void BM_MeshClosest(benchmark::State& st) {
  const auto& tris = sphere_mesh_triangles(static_cast<int>(st.range(0)));
  const TriangleMesh mesh(tris);
  long tested = 0, visited = 0, queries = 0;
  int i = 0;
  for (auto _ : st) {
    MeshQueryStats stats;
    benchmark::DoNotOptimize(closest_points(inputs().near_mesh[i], mesh, &stats).distance);
    tested += stats.triangles_tested;
    visited += stats.nodes_visited;
    ++queries;
    i = (i + 1) & (kCases - 1);
  }
  st.counters["triangles"] = static_cast<double>(tris.size());
  st.counters["tested_per_query"] = static_cast<double>(tested) / static_cast<double>(queries);
  st.counters["nodes_per_query"] = static_cast<double>(visited) / static_cast<double>(queries);
}
// The baseline: every triangle.
void BM_MeshClosestBruteForce(benchmark::State& st) {
  const auto& tris = sphere_mesh_triangles(static_cast<int>(st.range(0)));
  run(st,
      [&](int i) { return testing::brute_force_closest(inputs().near_mesh[i], tris).distance; });
  st.counters["triangles"] = static_cast<double>(tris.size());
}
// FCL's OBBRSS hierarchy, mesh-mesh distance with the link as a one-triangle mesh.
void BM_MeshClosest_FCL(benchmark::State& st) {
  const auto& tris = sphere_mesh_triangles(static_cast<int>(st.range(0)));
  const testing::FclMesh mesh(tris);
  run(st, [&](int i) { return mesh.distance(inputs().near_mesh[i]).distance; });
  st.counters["triangles"] = static_cast<double>(tris.size());
}

// A link moving as in a control loop: 4 mm per query (1 m/s at 4 ms), its
// centre 5-40 cm outside the sphere mesh, turning as it goes round. Arg 0:
// the last nearest triangle as the hint (as before the cache); 1: the hint and
// a MeshQueryCache (what the field does). The results are identical (tests).
void BM_MeshClosestMovingLink(benchmark::State& st) {
  const auto& tris = sphere_mesh_triangles(static_cast<int>(st.range(1)));
  const TriangleMesh mesh(tris);
  MeshQueryCache cache(mesh);
  const bool cached = st.range(0) == 1;
  constexpr int kSteps = 4096;
  std::vector<Segment> path(kSteps);
  for (int k = 0; k < kSteps; ++k) {
    const double t = 0.004 * k;  // s
    const double phi = t * 1.0 / kMeshRadius, r = kMeshRadius + 0.225 + 0.175 * std::sin(1.3 * t);
    const Vec3 c(r * std::cos(phi), r * std::sin(phi), 0.2 * std::sin(0.7 * t));
    const Vec3 axis = Vec3(std::cos(2.1 * t), std::sin(2.1 * t), 0.5).normalized();
    path[static_cast<std::size_t>(k)] = {c - 0.2 * axis, c + 0.2 * axis};
  }
  long tested = 0, visited = 0, queries = 0;
  int hint = -1, k = 0;
  for (auto _ : st) {
    MeshQueryStats stats;
    benchmark::DoNotOptimize(closest_points(path[static_cast<std::size_t>(k)], mesh, &stats, &hint,
                                            cached ? &cache : nullptr)
                                 .distance);
    tested += stats.triangles_tested;
    visited += stats.nodes_visited;
    ++queries;
    k = (k + 1) % kSteps;
  }
  st.counters["triangles"] = static_cast<double>(tris.size());
  st.counters["tested_per_query"] = static_cast<double>(tested) / static_cast<double>(queries);
  st.counters["nodes_per_query"] = static_cast<double>(visited) / static_cast<double>(queries);
}

BENCHMARK(BM_SegmentPoint_Ours);
BENCHMARK(BM_SegmentPoint_FCL);
BENCHMARK(BM_SegmentSegment_Ours);
BENCHMARK(BM_SegmentSegment_FCL);
BENCHMARK(BM_SegmentTriangle_Ours);
BENCHMARK(BM_SegmentTriangle_FCL);
BENCHMARK(BM_SegmentSphere_Ours);
BENCHMARK(BM_SegmentSphere_FCL);
BENCHMARK(BM_SegmentBox_Ours);
BENCHMARK(BM_SegmentBox_FCL);
BENCHMARK(BM_MeshClosest)->RangeMultiplier(10)->Range(100, 100000);
BENCHMARK(BM_MeshClosest_FCL)->RangeMultiplier(10)->Range(100, 100000);
BENCHMARK(BM_MeshClosestBruteForce)->RangeMultiplier(10)->Range(100, 100000);
BENCHMARK(BM_MeshClosestMovingLink)->ArgsProduct({{0, 1}, {100, 1000, 10000, 100000}});

}  // namespace
