// The cell loop's units without sockets: the measured-joint filter and the
// force channel, row by row of the fault policy in docs/drivers.md, and the
// recorder.
#include <gtest/gtest.h>

#include <fstream>

#include "dangerfield/cell/force_channel.hpp"
#include "dangerfield/cell/joint_filter.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "recorder.hpp"
#include "test_util.hpp"

namespace dangerfield::cell {
namespace {

constexpr double kPeriod = 0.004, kTolerance = 0.01;

class JointFilter : public ::testing::Test {
 protected:
  RobotModel model = io::load_robot("irb140");
  MeasuredJointFilter filter{model, kPeriod, kTolerance, 3};
  VecX q = VecX::Zero(model.dof());
  std::uint32_t seqno = 0;

  RobotState state(const VecX& joints, bool new_session = false) {
    RobotState s;
    s.seqno = seqno++;
    s.joints = static_cast<int>(joints.size());
    for (Eigen::Index k = 0; k < joints.size(); ++k)
      s.q_rad[static_cast<std::size_t>(k)] = joints[k];
    s.may_move = true;
    s.new_session = new_session;
    return s;
  }
  VecX home() const { return VecX::Constant(model.dof(), 0.1); }
};

// "wrong joint count, out of range, implausible jump: answered with the held
// reference" (rejected, no fault).
TEST_F(JointFilter, AWrongCountAnOutOfRangeJointOrAJumpIsRejected) {
  ASSERT_TRUE(filter.check(state(home(), true), q).ok);
  EXPECT_DOUBLE_EQ(q[0], 0.1);
  const auto rejected = [&](const VecX& joints) {
    const auto v = filter.check(state(joints), q);
    EXPECT_FALSE(v.ok);
    EXPECT_FALSE(v.fault);
    EXPECT_TRUE(filter.check(state(home()), q).ok);  // ends the row
  };
  rejected(VecX::Constant(model.dof() - 1, 0.1));
  VecX beyond = home();
  beyond[1] = model.upper_limits()[1] + 2 * kTolerance;
  rejected(beyond);
  VecX jump = home();
  jump[0] += 2.0 * model.velocity_limits()[0] * kPeriod + 2 * kTolerance;
  rejected(jump);
  EXPECT_EQ(filter.rejected(), 3);
  // Within the tolerance of a limit, and at the speed limit: plausible.
  VecX edge = home();
  edge[1] = model.upper_limits()[1] + 0.5 * kTolerance;
  seqno += static_cast<std::uint32_t>(
      std::ceil((edge[1] - 0.1) / (2.0 * model.velocity_limits()[1] * kPeriod)));
  EXPECT_TRUE(filter.check(state(edge), q).ok);
}

// "max_consecutive_invalid (3) of the above in a row: protective stop";
// malformed datagrams count in the row; a plausible state ends it.
TEST_F(JointFilter, ThreeInARowAreAFaultMalformedDatagramsIncluded) {
  ASSERT_TRUE(filter.check(state(home(), true), q).ok);
  const VecX wrong = VecX::Constant(model.dof() + 1, 0.1);
  EXPECT_FALSE(filter.check(state(wrong), q).fault);
  EXPECT_FALSE(filter.check(state(wrong), q).fault);
  const auto third = filter.check(state(wrong), q);
  EXPECT_FALSE(third.ok);
  EXPECT_TRUE(third.fault);
  filter.fault_handled();
  EXPECT_FALSE(filter.check(state(wrong), q).fault);  // a new row
  EXPECT_TRUE(filter.check(state(home()), q).ok);
  // Two malformed datagrams and one rejected state.
  filter.note_malformed(2);
  EXPECT_TRUE(filter.check(state(wrong), q).fault);
  filter.fault_handled();
  // Three malformed datagrams, then a plausible state: it is used, and it
  // reports the row (the loop then stops the arm).
  filter.note_malformed(5);
  const auto after = filter.check(state(home()), q);
  EXPECT_TRUE(after.ok);
  EXPECT_TRUE(after.fault);
  EXPECT_FALSE(filter.check(state(home()), q).fault);  // the row ended
}

// A new session is judged afresh: no jump check against the last one.
TEST_F(JointFilter, ANewSessionStartsWithoutTheJumpCheck) {
  ASSERT_TRUE(filter.check(state(home(), true), q).ok);
  VecX far = home();
  far[0] += 1.0;
  EXPECT_FALSE(filter.check(state(far), q).ok);
  EXPECT_TRUE(filter.check(state(far, true), q).ok);
}

ForceSensorConfig sensor() {
  ForceSensorConfig c;
  c.max_force_n = 100.0;
  c.max_torque_nm = 10.0;
  c.bias_s = 0.2;
  c.start_timeout_s = 1.0;
  c.netft.max_age_s = 0.05;
  return c;
}

drivers::Wrench push(double fz) {
  drivers::Wrench w = drivers::Wrench::Zero();
  w[2] = fz;
  return w;
}

// "beyond max_force_n or max_torque_nm: reading not used" (out_of_range).
TEST(ForceChannel, AReadingBeyondTheRatedRangeIsNotUsed) {
  const ForceSensorConfig c = sensor();
  ForceChannel f(c);
  f.add_record(push(5.0), 0.0);
  f.add_record(push(150.0), 0.01);
  drivers::Wrench twist = drivers::Wrench::Zero();
  twist[5] = 20.0;
  f.add_record(twist, 0.02);
  EXPECT_EQ(f.out_of_range(), 2);
  (void)f.bias_sample(0.0, true);  // one sample: the 5 N reading, the last usable
  f.finish_bias(Eigen::Matrix3d::Identity());
  f.add_record(push(8.0), 0.03);
  // The last usable reading (8 N) less the bias (5 N), not the 150 N one.
  EXPECT_NEAR(f.external_wrench(Eigen::Matrix3d::Identity())[2], 3.0, 1e-12);
}

// "sensor late at start: the arm is held; the bias starts with the first
// reading; run fails after start_timeout_s without one".
TEST(ForceChannel, TheBiasWaitsForTheFirstReadingThenAveragesBiasS) {
  const ForceSensorConfig c = sensor();
  ForceChannel f(c);
  EXPECT_TRUE(f.biasing());
  for (double t = 0.0; t < 0.9; t += kPeriod) EXPECT_FALSE(f.bias_sample(t, true));
  EXPECT_FALSE(f.start_timed_out(0.9, 0.0));
  EXPECT_TRUE(f.start_timed_out(1.01, 0.0));
  // Readings from 0.9 s: the bias is their mean over bias_s.
  double t = 0.9, sum = 0.0;
  int n = 0;
  bool done = false;
  for (; !done; t += kPeriod) {
    const double fz = 4.0 + (n % 2 == 0 ? 1.0 : -1.0);
    f.add_record(push(fz), t);
    sum += fz;
    ++n;
    done = f.bias_sample(t, true);
  }
  EXPECT_FALSE(f.start_timed_out(t, 0.0));  // it began in time
  EXPECT_NEAR(t - kPeriod - 0.9, c.bias_s, kPeriod + 1e-9);
  f.finish_bias(Eigen::Matrix3d::Identity());
  EXPECT_FALSE(f.biasing());
  f.add_record(push(sum / n), t);
  EXPECT_NEAR(f.external_wrench(Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
}

// "no usable reading for max_age_s, fewer than 3 bad records since the last
// good one: stale force" and "3 or more: h_ext unknown".
TEST(ForceChannel, ASilentSensorIsStaleOneStreamingBadRecordsIsUnknown) {
  const ForceSensorConfig c = sensor();
  ForceChannel f(c);
  f.add_record(push(1.0), 0.0);
  EXPECT_TRUE(f.fresh(0.04));
  EXPECT_FALSE(f.stale(0.04));
  EXPECT_FALSE(f.fresh(0.06));
  EXPECT_TRUE(f.stale(0.06));  // silent
  f.note_bad_records(2);
  EXPECT_TRUE(f.stale(0.06));        // two bad records: still silent rather than faulty
  f.add_record(push(500.0), 0.055);  // the third: out of range
  EXPECT_FALSE(f.stale(0.06));
  EXPECT_FALSE(f.fresh(0.06));    // unknown: neither fresh nor stale
  f.add_record(push(1.0), 0.07);  // a good reading clears it
  EXPECT_TRUE(f.fresh(0.08));
  EXPECT_TRUE(f.stale(0.2));  // then silent again
}

// The recorder: a CSV row per reply (written off the loop), the transitions
// handed to the caller, the compute time and the jitter against the robot's
// own spacing (a lost message is not the loop's jitter).
TEST(CycleRecorder, LogsEveryReplyAndMeasuresJitterAgainstTheRobotsSpacing) {
  const std::string path = ::testing::TempDir() + "cycles_unit.csv";
  const int dof = 6;
  std::vector<TransitionReason> handed;
  RunStats stats;
  {
    CycleRecorder rec(path, dof, kPeriod, [&](const Transition& t) { handed.push_back(t.reason); });
    SupervisorInput in;
    in.obstacles_age_s = 0.05;
    SupervisorOutput out;
    out.gamma = 1.0;
    out.state = SupervisorState::kRunning;
    const VecX q_send = VecX::Constant(dof, 0.2), q_meas = VecX::Constant(dof, 0.1);
    RobotState msg;
    // Messages 0, 1 and 3 (2 was lost), each answered 100 us after it was read.
    for (const auto& [seqno, t] :
         {std::pair{0u, 0.0}, std::pair{1u, kPeriod}, std::pair{3u, 3 * kPeriod}}) {
      msg.seqno = seqno;
      msg.age_s = 20e-6;
      rec.message(msg.age_s);
      rec.reply(t, t + 100e-6, msg, in, out, q_send, q_meas, stats);
    }
    Transition tr;
    tr.reason = TransitionReason::kStarted;
    rec.transition(tr);
    rec.finish(stats);
  }  // the writer drains and flushes
  EXPECT_EQ(stats.compute.count, 3);
  EXPECT_NEAR(stats.compute.p50_us, 100.0, 1.0);
  EXPECT_EQ(stats.jitter.count, 2);
  EXPECT_LT(stats.jitter.max_us, 1.0);  // 4 ms, then 8 ms over two periods: no jitter
  EXPECT_EQ(stats.message_age.count, 3);
  EXPECT_EQ(stats.log_dropped, 0);
  ASSERT_EQ(handed.size(), 1u);
  EXPECT_EQ(handed[0], TransitionReason::kStarted);
  std::ifstream f(path);
  std::string header, line;
  std::getline(f, header);
  EXPECT_EQ(header.rfind("t_s,seqno,state,gamma,waypoint,df,person_age_s,message_age_us,compute_us,"
                         "period_us,q_ref_1",
                         0),
            0u)
      << header;
  std::vector<std::string> rows;
  while (std::getline(f, line)) rows.push_back(line);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[2].rfind("0.0120,3,RUNNING,1.0000,0,", 0), 0u) << rows[2];
  EXPECT_NE(rows[2].find(",8000.0,0.2,"), std::string::npos) << rows[2];  // the period, then q_ref
}

}  // namespace
}  // namespace dangerfield::cell
