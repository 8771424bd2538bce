// Null-space evasion of a redundant arm (docs/generator.md, "Null-space
// evasion"): the evasive action moves the elbow, not the tool.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "dangerfield/generator.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using testing::Rng;

const RobotModel& iiwa() {
  static const RobotModel model = io::load_robot("iiwa14");
  return model;
}

// A configuration at least 0.5 rad inside every limit.
VecX inner_config(const RobotModel& m, Rng& rng) {
  VecX q = rng.config(m);
  const VecX lo = m.lower_limits(), hi = m.upper_limits();
  for (int k = 0; k < m.dof(); ++k) q[k] = std::clamp(q[k], lo[k] + 0.5, hi[k] - 0.5);
  return q;
}

// The paper's person moved so that their torso is 0.3 m sideways of the
// arm's middle link at q.
std::vector<Obstacle> person_beside_the_elbow(const RobotModel& m, const VecX& q, Rng& rng) {
  RobotData data(m);
  forward_kinematics(m, data, q);
  const Segment& mid = data.link_segments[data.link_segments.size() / 2];
  const Vec3 side = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), 0.0).normalized();
  const Vec3 torso(0.78, 0.23, 1.2);  // paper_person's torso, about
  return testing::paper_person(mid.b + 0.3 * side - torso);
}

// mu after the projection leaves the tool alone: |J mu| is at most the
// damped least squares' residue lambda^2 / (sigma_min^2 + lambda^2) of |J
// mu_paper|; the projected mu still moves the arm the same way in SDF
// (grad SDF . mu keeps its sign: N is symmetric positive semi-definite); a
// non-redundant arm keeps the paper's mu.
TEST(NullSpace, TheEvasionLeavesTheToolAlone) {
  Rng rng(3535);
  const int runs = testing::test_count(200);
  int evading = 0;
  double worst_ratio = 0.0;
  static const RobotModel irb140 = io::load_robot("irb140");
  for (const RobotModel* m : {&iiwa(), &irb140}) {
    const bool redundant = m->dof() > 6;
    for (int r = 0; r < runs; ++r) {
      GeneratorParams p;
      TrajectoryGenerator gen(*m, p);
      GeneratorInput in = gen.make_input();
      GeneratorOutput out = gen.make_output();
      const VecX q = inner_config(*m, rng);
      const auto person = person_beside_the_elbow(*m, q, rng);
      in.obstacles = person;
      RobotData data(*m);
      forward_kinematics(*m, data, q);
      Eigen::Isometry3d target = tool_pose(*m, data);
      target.translation() += rng.vec3(0.1);
      in.target = target;
      ASSERT_EQ(gen.reset(q, VecX::Zero(m->dof())), GeneratorStatus::kOk);
      ASSERT_EQ(gen.update(in, out), GeneratorStatus::kOk);  // the hold step
      const VecX at = out.q;
      ASSERT_EQ(gen.update(in, out), GeneratorStatus::kOk);
      const VecX paper = out.mu + out.mu_tool;
      if (!redundant) {
        EXPECT_EQ(out.mu_tool.norm(), 0.0);
        continue;
      }
      if (paper.norm() < 1e-9) continue;
      ++evading;
      forward_kinematics(*m, data, at);
      compute_tool_jacobian(*m, data);
      const Matrix6X& j = data.tool_jacobian;
      const Eigen::JacobiSVD<Matrix6X> svd(j);
      const double s = svd.singularValues().minCoeff(), l = p.gains.null_space_damping;
      const double bound = l * l / (s * s + l * l);
      const double ratio = (j * out.mu).norm() / (j * paper).norm();
      worst_ratio = std::max(worst_ratio, ratio / bound);
      EXPECT_LE(ratio, bound * (1 + 1e-9) + 1e-12) << "run " << r;
      const double before = out.grad_sdf_total.dot(paper), after = out.grad_sdf_total.dot(out.mu);
      EXPECT_TRUE(after * before >= 0.0) << "run " << r << ": " << before << " then " << after;
    }
  }
  std::printf("%d evading runs on the iiwa: |J mu| at most %.3f of the damped bound\n", evading,
              worst_ratio);
  EXPECT_GT(evading, runs / 2);
}

// What it is for: the iiwa moves its tool 0.3 m while a person stands beside
// its elbow (the brake off, so that only mu differs). The projection keeps
// the tool nearer the path it takes with nobody there than the paper's mu
// does, and it does not bring the arm nearer the person than no evasion
// (the mean clearance over the move, summed over the moves). What it gains
// is small: eq. 6's mu only takes out the attraction's part toward the
// person, and the null space holds little of it (docs/generator.md,
// "Null-space evasion").
TEST(NullSpace, TheToolKeepsItsPathAndTheArmNoNearerThePerson) {
  Rng rng(3536);
  const int runs = std::max(8, testing::test_count(40));
  struct Run {
    double mean_clearance = 0.0, least_clearance = 1e300, tool_off_path = 0.0;
  };
  int cases = 0, nearer_path = 0;
  double sum_gain = 0.0, sum_null_off = 0.0, sum_paper_off = 0.0, least_gain = 1e300;
  for (int r = 0; r < runs; ++r) {
    const VecX q0 = inner_config(iiwa(), rng);
    const auto person = person_beside_the_elbow(iiwa(), q0, rng);
    RobotData data(iiwa());
    forward_kinematics(iiwa(), data, q0);
    Eigen::Isometry3d target = tool_pose(iiwa(), data);
    target.translation() += 0.3 * rng.vec3(1.0).normalized();
    // alpha 0, the paper's mu, the null-space mu; nobody: the path.
    std::vector<Vec3> path;
    const auto run = [&](double alpha, bool null_space, bool with_person) {
      GeneratorParams p;
      p.gains.alpha = alpha;
      p.gains.beta = 0.0;
      p.gains.null_space_evasion = null_space;
      p.limits.velocity_scale = 0.5;
      TrajectoryGenerator gen(iiwa(), p);
      GeneratorInput in = gen.make_input();
      GeneratorOutput out = gen.make_output();
      if (with_person) in.obstacles = person;
      in.target = target;
      Run result;
      int steps = 0;
      EXPECT_EQ(gen.reset(q0, VecX::Zero(7)), GeneratorStatus::kOk);
      for (int k = 0; k < 750; ++k) {  // 3 s
        if (gen.update(in, out) != GeneratorStatus::kOk) break;
        forward_kinematics(iiwa(), data, out.q);
        const Vec3 tool = tool_pose(iiwa(), data).translation();
        if (!with_person) {
          path.push_back(tool);
          continue;
        }
        result.mean_clearance += out.min_clearance;
        ++steps;
        result.least_clearance = std::min(result.least_clearance, out.min_clearance);
        double off = 1e300;
        for (const Vec3& x : path) off = std::min(off, (x - tool).norm());
        result.tool_off_path = std::max(result.tool_off_path, off);
      }
      result.mean_clearance /= std::max(1, steps);
      return result;
    };
    (void)run(1.0, true, false);
    const Run none = run(0.0, true, true), paper = run(1.0, false, true),
              null = run(1.0, true, true);
    if (none.least_clearance > 0.5) continue;  // the person was not near enough to matter
    ++cases;
    nearer_path += null.tool_off_path <= paper.tool_off_path;
    sum_gain += null.mean_clearance - none.mean_clearance;
    least_gain = std::min(least_gain, null.mean_clearance - none.mean_clearance);
    sum_null_off += null.tool_off_path;
    sum_paper_off += paper.tool_off_path;
  }
  std::printf(
      "%d moves near a person: mean clearance %+.5f m over no evasion (least %+.5f m); "
      "the tool nearer its path than with the paper's mu in %d (mean off the path "
      "%.4f m against %.4f m)\n",
      cases, sum_gain / std::max(1, cases), least_gain, nearer_path,
      sum_null_off / std::max(1, cases), sum_paper_off / std::max(1, cases));
  ASSERT_GT(cases, runs / 4);
  EXPECT_GE(sum_gain, 0.0);
  EXPECT_GT(nearer_path, cases * 3 / 4);
}

}  // namespace
}  // namespace dangerfield
