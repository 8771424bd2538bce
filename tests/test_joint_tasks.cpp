// Every taught joint waypoint is reached, in its taught configuration, in
// about the time of a synchronised trapezoidal profile; nobody in the cell,
// then with a person standing near the path who leaves. Every shipped robot.
#include <gtest/gtest.h>

#include "dangerfield/io/robot_loader.hpp"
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

TEST_P(JointTasks, APersonStandingNearThePathThenLeavingLeavesNoTaskStalled) {
  const testing::JointTaskStats st =
      testing::run_joint_tasks(model, test_count(60), 17, testing::beside_the_path);
  st.print(GetParam().c_str());
  EXPECT_GT(st.suspended, st.tasks / 10) << "the person rarely mattered: the test would be vacuous";
  EXPECT_EQ(st.completed, st.tasks);
  EXPECT_EQ(st.stalled, 0);
  EXPECT_EQ(st.reached_in_configuration, st.waypoints);
}

INSTANTIATE_TEST_SUITE_P(ShippedRobots, JointTasks, ::testing::ValuesIn(testing::shipped_robots()));

}  // namespace
}  // namespace dangerfield
