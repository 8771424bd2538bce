// Forward kinematics plus all Jacobians (tool and both ends of every link),
// the per-cycle kinematic work of the generator.
#include <benchmark/benchmark.h>

#include "dangerfield/generator.hpp"
#include "dangerfield/inverse_kinematics.hpp"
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

// Inverse kinematics of a pose in its branch, from a start near it and from
// anywhere (the load-time cost of a pose waypoint; never in the cycle).
void ik_in_branch(benchmark::State& state, const char* robot, bool near) {
  const RobotModel model = io::load_robot(robot);
  RobotData data(model);
  testing::Rng rng(13);
  struct Case {
    Eigen::Isometry3d pose;
    VecX seed;
    Branch branch;
  };
  std::vector<Case> cases;
  for (int i = 0; i < 64; ++i) {
    const VecX q = rng.config(model);
    forward_kinematics(model, data, q);
    VecX seed = near ? VecX(q + 0.2 * VecX::Random(model.dof())) : rng.config(model);
    cases.push_back({tool_pose(model, data), seed, branch_of(model, q)});
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const Case& c = cases[i];
    benchmark::DoNotOptimize(inverse_kinematics(model, c.pose, c.seed, c.branch));
    i = (i + 1) & 63;
  }
}

// One generator step towards a joint goal and towards the same goal's pose
// (nobody near): the attraction's own cost in the cycle.
void generator_step(benchmark::State& state, bool joint_goal) {
  const RobotModel model = io::load_robot("irb140");
  TrajectoryGenerator gen(model, GeneratorParams{});
  GeneratorInput in = gen.make_input();
  GeneratorOutput out = gen.make_output();
  VecX q0(6), qg(6);
  q0 << -0.8, 0.4, -0.2, 0.0, 0.9, 0.0;
  qg << 0.8, 0.3, -0.1, 0.0, 0.8, 0.0;
  RobotData data(model);
  forward_kinematics(model, data, qg);
  if (joint_goal) {
    in.has_joint_target = true;
    in.joint_target.q = qg;
    gen.plan_joint_move(q0, qg, in.joint_target);
  } else {
    in.target = tool_pose(model, data);
  }
  int k = 0;
  for (auto _ : state) {
    if (k++ % 500 == 0) (void)gen.reset(q0, VecX::Zero(6));
    benchmark::DoNotOptimize(gen.update(in, out));
  }
}

BENCHMARK_CAPTURE(ik_in_branch, BM_InverseKinematicsFromNear_irb140, "irb140", true);
BENCHMARK_CAPTURE(ik_in_branch, BM_InverseKinematicsFromAnywhere_irb140, "irb140", false);
BENCHMARK_CAPTURE(ik_in_branch, BM_InverseKinematicsFromAnywhere_ur5e, "ur5e", false);
BENCHMARK_CAPTURE(generator_step, BM_GeneratorStepJointGoal, true);
BENCHMARK_CAPTURE(generator_step, BM_GeneratorStepPoseGoal, false);
BENCHMARK_CAPTURE(forward_only, BM_ForwardKinematics_irb140, "irb140");
BENCHMARK_CAPTURE(fk_and_jacobians, BM_FkAllJacobians_irb140, "irb140");
BENCHMARK_CAPTURE(fk_and_jacobians, BM_FkAllJacobians_ur5e, "ur5e");

}  // namespace
