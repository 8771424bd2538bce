// Inverse kinematics in a named branch (waypoints taught as poses): on every
// shipped robot, the branch indicators tell the solutions apart (one per
// branch, up to whole turns; a redundant arm's branch holds a family), and
// the solver finds the taught configuration again from its pose and branch,
// from any start (a redundant arm: a configuration of that pose and branch).
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "dangerfield/inverse_kinematics.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using testing::Rng;
using testing::test_count;

Eigen::Isometry3d tool_at(const RobotModel& model, const VecX& q) {
  RobotData data(model);
  forward_kinematics(model, data, q);
  return tool_pose(model, data);
}

// Equal up to whole turns of each revolute joint.
bool same_up_to_turns(const VecX& a, const VecX& b) {
  for (Eigen::Index k = 0; k < a.size(); ++k) {
    const double d = std::remainder(a[k] - b[k], 2.0 * M_PI);
    if (std::abs(d) > 1e-6) return false;
  }
  return true;
}

// A configuration at least `margin` (in indicator value, and 0.1 rad from
// the limits) away from every singularity between branches.
VecX regular_config(Rng& rng, const RobotModel& model, double margin) {
  RobotData data(model);
  VecX v(static_cast<Eigen::Index>(model.branches().size()));
  for (;;) {
    VecX q = rng.config(model);
    for (int k = 0; k < model.dof(); ++k) {
      const JointLimits& l = model.joints()[static_cast<std::size_t>(k)].limits;
      q[k] = std::clamp(q[k], l.lower + 0.1, l.upper - 0.1);
    }
    forward_kinematics(model, data, q);
    branch_values(model, data, q, v);
    if (v.cwiseAbs().minCoeff() > margin) return q;
  }
}

class InverseKinematics : public ::testing::TestWithParam<std::string> {
 protected:
  RobotModel model = io::load_robot(GetParam());
  // A redundant arm's branch holds a family of solutions (the self-motion):
  // the tests then ask for a solution in the branch, not for the one.
  bool redundant = testing::robot_expectations(GetParam()).redundant();
};

TEST_P(InverseKinematics, TheBranchesTellTheSolutionsApart) {
  ASSERT_FALSE(model.branches().empty()) << "a shipped arm names its branches";
  Rng rng(71);
  IkOptions many;
  many.random_starts = 300;
  const int n = test_count(12);
  int multi = 0;
  for (int i = 0; i < n; ++i) {
    const VecX q = regular_config(rng, model, 0.05);
    const Eigen::Isometry3d pose = tool_at(model, q);
    const auto all = inverse_kinematics_all(model, pose, q, many);
    bool found_q = false;
    std::map<Branch, VecX> by_branch;
    for (const IkSolution& s : all) {
      const Eigen::Isometry3d p = tool_at(model, s.q);
      ASSERT_LT((p.translation() - pose.translation()).norm(), 1e-8);
      ASSERT_LT((p.linear() - pose.linear()).norm(), 1e-7);
      found_q = found_q || same_up_to_turns(s.q, q);
      if (std::count(s.branch.begin(), s.branch.end(), 0) > 0) continue;  // on a singularity
      const auto [it, inserted] = by_branch.emplace(s.branch, s.q);
      EXPECT_TRUE(inserted || redundant || same_up_to_turns(it->second, s.q))
          << "case " << i << ": two solutions in " << describe(model, s.branch) << ": "
          << it->second.transpose() << " and " << s.q.transpose();
    }
    EXPECT_TRUE(found_q || redundant) << "case " << i;
    EXPECT_TRUE(by_branch.count(branch_of(model, q)) == 1)
        << "case " << i << ": no solution in " << describe(model, branch_of(model, q));
    multi += by_branch.size() > 1;
  }
  EXPECT_GT(multi, n / 2) << "poses rarely had several branches: the test would be vacuous";
}

TEST_P(InverseKinematics, FindsTheTaughtConfigurationFromItsPoseAndBranch) {
  Rng rng(72);
  const int n = test_count(40);
  for (int i = 0; i < n; ++i) {
    const VecX q = regular_config(rng, model, 0.05);
    const Branch branch = branch_of(model, q);
    // From the taught configuration's neighbourhood and from anywhere.
    VecX near = q;
    for (int k = 0; k < model.dof(); ++k) near[k] += rng.uniform(-0.2, 0.2);
    for (const VecX& seed : {near, rng.config(model)}) {
      const auto sol = inverse_kinematics(model, tool_at(model, q), seed, branch);
      ASSERT_TRUE(sol.has_value()) << "case " << i << " " << describe(model, branch);
      const Eigen::Isometry3d p = tool_at(model, *sol), pose = tool_at(model, q);
      EXPECT_LT((p.translation() - pose.translation()).norm(), 1e-8);
      EXPECT_LT((p.linear() - pose.linear()).norm(), 1e-7);
      EXPECT_TRUE(redundant || same_up_to_turns(*sol, q))
          << "case " << i << ": " << sol->transpose() << " vs " << q.transpose();
      EXPECT_EQ(branch_of(model, *sol), branch);
    }
  }
}

// A pose beyond the reach has no solution in any branch.
TEST_P(InverseKinematics, NoSolutionBeyondTheReach) {
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Vec3(model.reach_bound() + 0.1, 0.0, 0.3);
  EXPECT_TRUE(inverse_kinematics_all(model, far, VecX::Zero(model.dof())).empty());
  EXPECT_FALSE(inverse_kinematics(model, far, VecX::Zero(model.dof()), Branch{}).has_value());
}

INSTANTIATE_TEST_SUITE_P(ShippedRobots, InverseKinematics,
                         ::testing::ValuesIn(testing::shipped_robots()));

}  // namespace
}  // namespace dangerfield
