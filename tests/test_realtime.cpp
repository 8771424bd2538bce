// Real-time discipline: the per-cycle calls allocate nothing. Global operator
// new is replaced in this test binary and counts while a guard is active.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "test_util.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

// A replacement allocator on malloc/free: GCC's pairing check does not know
// that these are the replacements of each other.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed))
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace dangerfield {
namespace {

// Counts the allocations made while it lives.
struct AllocationCounter {
  AllocationCounter() {
    g_allocations = 0;
    g_counting = true;
  }
  ~AllocationCounter() { g_counting = false; }
  long count() const { return g_allocations.load(); }
};

TEST(RealTime, CounterSeesAllocations) {
  AllocationCounter counter;
  auto* v = new std::vector<double>(100);
  EXPECT_GE(counter.count(), 2);  // the vector and its buffer: the counter works
  delete v;
}

TEST(RealTime, KinematicsAndFieldCycleAllocatesNothing) {
  for (const char* robot : {"irb140", "ur5e"}) {
    const RobotModel model = io::load_robot(robot);
    RobotData data(model);
    const DangerField field(model, FieldParams{}, 6);
    FieldResult result = field.make_result();
    testing::Rng rng(401);
    // The paper's person: 4 arm segments, a torso triangle, a head sphere.
    const std::vector<Obstacle> person{Segment{{0.6, 0.3, 1.4}, {0.6, 0.3, 1.1}},
                                       Segment{{0.6, 0.3, 1.1}, {0.5, 0.2, 0.9}},
                                       Segment{{0.6, -0.1, 1.4}, {0.6, -0.1, 1.1}},
                                       Segment{{0.6, -0.1, 1.1}, {0.5, 0.0, 0.9}},
                                       Triangle{{0.6, 0.3, 1.4}, {0.6, -0.1, 1.4}, {0.6, 0.1, 0.9}},
                                       Sphere{{0.6, 0.1, 1.6}, 0.12}};
    std::vector<VecX> qs, qds;
    for (int i = 0; i < 100; ++i) {
      qs.push_back(rng.config(model));
      qds.push_back(VecX::Constant(model.dof(), rng.uniform(-1, 1)));
    }
    double sink = 0.0;
    AllocationCounter counter;
    for (std::size_t i = 0; i < qs.size(); ++i) {
      forward_kinematics(model, data, qs[i]);
      compute_tool_jacobian(model, data);
      compute_link_jacobians(model, data);
      if (field.evaluate(data, qds[i], person, result) != FieldStatus::kOk) sink += 1e9;
      double s = 0, k = 0;
      field.field_at(data, qds[i], Vec3(0.5, 0.5, 0.5), &s, &k);
      sink += result.df + s + k + check_limits(model, qs[i], qds[i], VecX()).joint;
      sink +=
          closest_points(data.link_segments[0], Triangle{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}).distance;
    }
    EXPECT_EQ(counter.count(), 0) << robot;
    EXPECT_TRUE(std::isfinite(sink));
  }
}

}  // namespace
}  // namespace dangerfield
