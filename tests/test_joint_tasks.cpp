// Every taught joint waypoint is reached, in its taught configuration, in
// about the time of a synchronised trapezoidal profile; nobody in the cell,
// then with a person standing near the path who leaves. Every shipped robot.
#include <gtest/gtest.h>

#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/person.hpp"
#include "joint_tasks.hpp"

namespace dangerfield {
namespace {

using testing::test_count;

class JointTasks : public ::testing::TestWithParam<std::string> {
 protected:
  RobotModel model = io::load_robot(GetParam());
};

TEST_P(JointTasks, EveryTaughtWaypointIsReachedInItsConfiguration) {
  const testing::JointTaskStats st =
      testing::run_joint_tasks(model, test_count(150), 16, testing::nobody);
  st.print(GetParam().c_str());
  EXPECT_EQ(st.completed, st.tasks);
  EXPECT_EQ(st.stalled, 0);
  EXPECT_EQ(st.reached_in_configuration, st.waypoints);
  EXPECT_LE(st.worst_joint_error_deg, 0.5);
  EXPECT_LE(testing::JointTaskStats::quantile(st.ratios, 0.5), 1.3);
  EXPECT_LE(testing::JointTaskStats::quantile(st.ratios, 0.95), 1.6);
}

// A person stands near the path (beside a point of a move, outside the arm)
// for 4-12 s, then leaves: the arm may wait or go round, but no task stays
// stalled once they are gone.
testing::StandingPerson beside_the_path(testing::Rng& rng, const RobotModel& model,
                                        const Task& task) {
  const Waypoint& a = task.waypoints[static_cast<std::size_t>(rng.integer(0, 1))];
  const Waypoint& b = task.waypoints[static_cast<std::size_t>(rng.integer(1, 2))];
  RobotData data(model);
  forward_kinematics(model, data, a.q + rng.uniform(0.2, 0.8) * (b.q - a.q));
  const Vec3 tool = tool_pose(model, data).translation();
  Vec3 out(tool.x(), tool.y(), 0.0);
  out = out.norm() > 1e-3 ? out.normalized() : Vec3(1, 0, 0);
  const Vec3 feet = Vec3(tool.x(), tool.y(), 0.0) + rng.uniform(0.3, 0.8) * out;
  // The paper's person stands about (0.78, 0.25) on the floor at z = -0.3.
  return {testing::paper_person(Vec3(feet.x() - 0.78, feet.y() - 0.25, -0.3)),
          rng.uniform(4.0, 12.0)};
}

TEST_P(JointTasks, APersonStandingNearThePathThenLeavingLeavesNoTaskStalled) {
  const testing::JointTaskStats st =
      testing::run_joint_tasks(model, test_count(60), 17, beside_the_path);
  st.print(GetParam().c_str());
  EXPECT_GT(st.suspended, st.tasks / 10) << "the person rarely mattered: the test would be vacuous";
  EXPECT_EQ(st.completed, st.tasks);
  EXPECT_EQ(st.stalled, 0);
  EXPECT_EQ(st.reached_in_configuration, st.waypoints);
}

INSTANTIATE_TEST_SUITE_P(ShippedRobots, JointTasks, ::testing::ValuesIn(testing::shipped_robots()));

}  // namespace
}  // namespace dangerfield
