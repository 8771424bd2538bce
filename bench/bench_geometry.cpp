// Our closest-point routines against FCL 0.7's equivalent queries on the same
// inputs (tests/fcl_reference.hpp: the calls the tests use as reference).
#include <benchmark/benchmark.h>

#include <vector>

#include "fcl_reference.hpp"
#include "test_util.hpp"

namespace {

using namespace dangerfield;

constexpr int kCases = 1024;  // inputs cycled through, so that no branch predictor learns one

struct Inputs {
  std::vector<Segment> s1, s2;
  std::vector<Triangle> tri;
  std::vector<Sphere> sph;
  Inputs() {
    testing::Rng rng(7);
    for (int i = 0; i < kCases; ++i) {
      s1.push_back({rng.vec3(), rng.vec3()});
      s2.push_back({rng.vec3(), rng.vec3()});
      tri.push_back({rng.vec3(), rng.vec3(), rng.vec3()});
      sph.push_back({rng.vec3(), rng.uniform(0.0, 0.3)});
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

BENCHMARK(BM_SegmentPoint_Ours);
BENCHMARK(BM_SegmentPoint_FCL);
BENCHMARK(BM_SegmentSegment_Ours);
BENCHMARK(BM_SegmentSegment_FCL);
BENCHMARK(BM_SegmentTriangle_Ours);
BENCHMARK(BM_SegmentTriangle_FCL);
BENCHMARK(BM_SegmentSphere_Ours);
BENCHMARK(BM_SegmentSphere_FCL);

}  // namespace
