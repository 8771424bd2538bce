// Forward kinematics plus all Jacobians (tool and both ends of every link),
// the per-cycle kinematic work of the generator.
#include <benchmark/benchmark.h>

#include "dangerfield/io/robot_loader.hpp"
#include "test_util.hpp"

namespace {

using namespace dangerfield;

// Runs `cycle` over 256 random configurations of the robot, cycled.
template <typename Cycle>
void over_configs(benchmark::State& state, const char* robot, std::uint64_t seed, Cycle cycle) {
  const RobotModel model = io::load_robot(robot);
  RobotData data(model);
  testing::Rng rng(seed);
  std::vector<VecX> qs;
  for (int i = 0; i < 256; ++i) qs.push_back(rng.config(model));
  std::size_t i = 0;
  for (auto _ : state) {
    cycle(model, data, qs[i]);
    benchmark::ClobberMemory();
    i = (i + 1) & 255;
  }
}

void fk_and_jacobians(benchmark::State& state, const char* robot) {
  over_configs(state, robot, 11, [](const RobotModel& model, RobotData& data, const VecX& q) {
    forward_kinematics(model, data, q);
    compute_tool_jacobian(model, data);
    compute_link_jacobians(model, data);
    benchmark::DoNotOptimize(data.tool_jacobian.data());
  });
}

void forward_only(benchmark::State& state, const char* robot) {
  over_configs(state, robot, 12, [](const RobotModel& model, RobotData& data, const VecX& q) {
    forward_kinematics(model, data, q);
    benchmark::DoNotOptimize(data.frame_poses.data());
  });
}

BENCHMARK_CAPTURE(forward_only, BM_ForwardKinematics_irb140, "irb140");
BENCHMARK_CAPTURE(fk_and_jacobians, BM_FkAllJacobians_irb140, "irb140");
BENCHMARK_CAPTURE(fk_and_jacobians, BM_FkAllJacobians_ur5e, "ur5e");

}  // namespace
