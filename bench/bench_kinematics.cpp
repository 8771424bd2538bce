// Forward kinematics plus all Jacobians (tool and both ends of every link),
// the per-cycle kinematic work of the generator.
#include <benchmark/benchmark.h>

#include "dangerfield/io/robot_loader.hpp"
#include "test_util.hpp"

namespace {

using namespace dangerfield;

void fk_and_jacobians(benchmark::State& state, const char* robot) {
  const RobotModel model = io::load_robot(robot);
  RobotData data(model);
  testing::Rng rng(11);
  std::vector<VecX> qs;
  for (int i = 0; i < 256; ++i) qs.push_back(rng.config(model));
  std::size_t i = 0;
  for (auto _ : state) {
    forward_kinematics(model, data, qs[i]);
    compute_tool_jacobian(model, data);
    compute_link_jacobians(model, data);
    benchmark::DoNotOptimize(data.tool_jacobian.data());
    benchmark::ClobberMemory();
    i = (i + 1) & 255;
  }
}

void forward_only(benchmark::State& state, const char* robot) {
  const RobotModel model = io::load_robot(robot);
  RobotData data(model);
  testing::Rng rng(12);
  std::vector<VecX> qs;
  for (int i = 0; i < 256; ++i) qs.push_back(rng.config(model));
  std::size_t i = 0;
  for (auto _ : state) {
    forward_kinematics(model, data, qs[i]);
    benchmark::DoNotOptimize(data.frame_poses.data());
    benchmark::ClobberMemory();
    i = (i + 1) & 255;
  }
}

BENCHMARK_CAPTURE(forward_only, BM_ForwardKinematics_irb140, "irb140");
BENCHMARK_CAPTURE(fk_and_jacobians, BM_FkAllJacobians_irb140, "irb140");
BENCHMARK_CAPTURE(fk_and_jacobians, BM_FkAllJacobians_ur5e, "ur5e");

}  // namespace
