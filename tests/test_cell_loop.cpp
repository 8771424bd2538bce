// `dangerfield run`'s loop in-process: the cell given a mock robot link
// (CellRunner(config, std::unique_ptr<RobotLink>)) and a virtual clock the
// link advances one period per message, so the loop's logic is tested
// without sockets, threads or wall-clock windows: the robot follows every
// reference exactly, and what the loop did with each message is checked.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "cell_util.hpp"
#include "dangerfield/cell/cell.hpp"
#include "dangerfield/cell/robot_link.hpp"

namespace dangerfield {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kPeriod = 0.004;

cell::CellConfig loopback() { return testing::loopback_cell(); }
VecX start_q() { return testing::loopback_start_q(); }

// What the mock robot sends at a message (by its number from 0): its state
// is its last reference (a perfect servo), unless the script says otherwise.
struct Message {
  bool send = true;      // false: the robot is silent this period
  bool may_move = true;  // motors on, program running
  bool new_session = false;
  double age_s = 0.0;
  std::optional<VecX> q;      // sent instead of the followed reference
  std::optional<VecX> drift;  // the arm moved by this much (by hand, or a program of its own)
};

// The robot as a script over a virtual clock: each receive() is the next
// period's message; every reply is kept.
class MockLink final : public cell::RobotLink {
 public:
  MockLink(VecX q0, std::function<Message(long)> script, double& clock)
      : q_(std::move(q0)), script_(std::move(script)), clock_(clock) {}

  bool receive(cell::RobotState& out, double, double) noexcept override {
    clock_ += kPeriod;
    const Message m = script_(n_);
    ++n_;
    if (m.drift) q_ += *m.drift;
    if (!m.send) return false;
    out.seqno = static_cast<std::uint32_t>(n_);
    out.age_s = m.age_s;
    out.joints = static_cast<int>(q_.size());
    const VecX& q = m.q ? *m.q : q_;
    for (int k = 0; k < out.joints; ++k) out.q_rad[static_cast<std::size_t>(k)] = q[k];
    out.may_move = m.may_move;
    out.new_session = m.new_session || n_ == 1;
    last_sent_ = n_ - 1;
    return true;
  }
  bool reply(const Eigen::Ref<const VecX>& q_rad) noexcept override {
    replies.push_back({last_sent_, q_rad});
    q_ = q_rad;  // the servo follows the reference exactly
    return true;
  }
  long malformed() const noexcept override { return 0; }
  std::uint16_t port() const noexcept override { return 0; }
  void report(cell::RunStats&) const override {}

  struct Reply {
    long message;  // the message it answers
    VecX q;
  };
  std::vector<Reply> replies;
  long messages() const { return n_; }

 private:
  VecX q_;
  std::function<Message(long)> script_;
  double& clock_;
  long n_ = 0;
  long last_sent_ = -1;
};

struct LoopRun {
  cell::RunStats stats;
  std::vector<MockLink::Reply> replies;
  std::vector<Transition> transitions;
  long messages = 0;
  double clock_s = 0.0;
  int count(TransitionReason reason) const {
    int n = 0;
    for (const Transition& t : transitions) n += t.reason == reason;
    return n;
  }
};

// The cell run to its end against the scripted robot; SIGINT at message
// `stop_at` (-1: never; the task's end or duration_s stops it).
LoopRun run_loop(const cell::CellConfig& config, const std::function<Message(long)>& script,
                 long stop_at = -1) {
  LoopRun run;
  auto link = std::make_unique<MockLink>(start_q(), script, run.clock_s);
  MockLink* mock = link.get();
  std::atomic<bool> stop{false};
  cell::CellHooks hooks;
  hooks.clock = [&run] { return run.clock_s; };
  hooks.on_transition = [&run](const Transition& t) { run.transitions.push_back(t); };
  hooks.after_cycle = [&](long) {
    if (stop_at >= 0 && mock->messages() >= stop_at) stop = true;
  };
  cell::CellRunner runner(config, std::move(link));
  run.stats = runner.run(stop, hooks);
  run.replies = mock->replies;
  run.messages = mock->messages();
  return run;
}

const Message kGood{};

// The references never leave the limits nor jump: each step within the
// velocity limits over one period (the generator's own bound).
void expect_smooth(const RobotModel& model, const std::vector<MockLink::Reply>& replies) {
  const VecX lo = model.lower_limits(), hi = model.upper_limits(), v = model.velocity_limits();
  for (std::size_t k = 0; k < replies.size(); ++k) {
    const VecX& q = replies[k].q;
    ASSERT_TRUE(((q.array() >= lo.array() - 1e-12) && (q.array() <= hi.array() + 1e-12)).all())
        << "reply " << k;
    if (k == 0) continue;
    const VecX step = (q - replies[k - 1].q).cwiseAbs();
    ASSERT_TRUE((step.array() <= v.array() * kPeriod * (1.0 + 1e-9) + 1e-12).all())
        << "reply " << k << " jumps by " << step.transpose();
  }
}

TEST(CellLoop, RunsTheTaskOnAVirtualClockAndEveryMessageIsAnsweredOnce) {
  cell::CellConfig config = loopback();
  config.task.cycles = 2;
  const LoopRun run = run_loop(config, [](long) { return kGood; });
  // Done, then stopped (stop_when_done): braked from rest.
  bool done = false;
  for (const Transition& t : run.transitions) done = done || t.to == SupervisorState::kDone;
  EXPECT_TRUE(done);
  EXPECT_EQ(run.transitions.back().reason, TransitionReason::kStopRequested);
  EXPECT_EQ(run.stats.cycles_completed, 2);
  // Every message answered, in order, once: a reference or a hold.
  ASSERT_EQ(static_cast<long>(run.replies.size()), run.messages);
  for (std::size_t k = 0; k < run.replies.size(); ++k)
    ASSERT_EQ(run.replies[k].message, static_cast<long>(k));
  EXPECT_EQ(run.stats.cycles + run.stats.hold_replies, run.messages);
  EXPECT_EQ(run.stats.missed_cycles, 0);
  EXPECT_EQ(run.stats.late, 0);
  // The run's time is the virtual clock's: a period per message.
  EXPECT_NEAR(run.stats.duration_s, run.clock_s, kPeriod);
  EXPECT_NEAR(run.clock_s, static_cast<double>(run.messages) * kPeriod, 1e-9);
  expect_smooth(*config.model, run.replies);
  // It starts where the robot is, and ends on the last waypoint.
  EXPECT_LT((run.replies.front().q - start_q()).cwiseAbs().maxCoeff(), 1e-9);
  VecX last(6);
  last << 30.0, 20.0, -10.0, 0.0, 70.0, 0.0;
  EXPECT_LT((run.replies.back().q - last * kDeg).cwiseAbs().maxCoeff(), 0.5 * kDeg);
}

TEST(CellLoop, SigintBrakesToStandstillWhileStillAnswering) {
  const cell::CellConfig config = loopback();
  const long stop_at = 500;  // 2 s in: moving between the waypoints
  const LoopRun run = run_loop(
      config, [](long) { return kGood; }, stop_at);
  ASSERT_FALSE(run.transitions.empty());
  EXPECT_EQ(run.transitions.back().reason, TransitionReason::kStopRequested);
  EXPECT_EQ(run.stats.final_state, SupervisorState::kProtectiveStop);
  ASSERT_GT(run.messages, stop_at);
  EXPECT_GT(run.stats.cycles, stop_at - 10);
  expect_smooth(*config.model, run.replies);
  // At rest at the end: the last two references equal.
  const std::size_t n = run.replies.size();
  ASSERT_GE(n, 2u);
  EXPECT_LT((run.replies[n - 1].q - run.replies[n - 2].q).cwiseAbs().maxCoeff(), 1e-9);
  // Braking takes at most what the limits need from full speed (under 1 s here).
  EXPECT_LT(run.messages - stop_at, static_cast<long>(1.0 / kPeriod));
}

TEST(CellLoop, BadJointsAreHeldCountedAndAStopWhenTheyPersist) {
  cell::CellConfig config = loopback();
  VecX far = start_q();
  far[1] = 3.0;  // 172 deg: beyond joint 2's limit
  VecX nan = start_q();
  nan[0] = std::numeric_limits<double>::quiet_NaN();
  // Two singles (answered with the last reference held), then a row of 5.
  const auto script = [&](long n) {
    Message m;
    if (n == 100) m.q = far;
    if (n == 200) m.q = nan;
    if (n >= 300 && n < 305) m.q = far;
    return m;
  };
  const LoopRun run = run_loop(config, script, 600);
  EXPECT_EQ(run.stats.robot_rejected, 7);
  for (long bad : {100L, 200L}) {
    // The reply to a bad message is the reference before it, held.
    const auto& r = run.replies[static_cast<std::size_t>(bad)];
    ASSERT_EQ(r.message, bad);
    EXPECT_EQ(r.q, run.replies[static_cast<std::size_t>(bad - 1)].q);
  }
  EXPECT_EQ(run.count(TransitionReason::kInvalidInput), 1);
  EXPECT_GE(run.stats.faults.invalid_input, 1);
  expect_smooth(*config.model, run.replies);
}

TEST(CellLoop, LateMessagesAndSilenceAreNotAnswered) {
  cell::CellConfig config = loopback();
  const auto script = [&](long n) {
    Message m;
    if (n >= 100 && n < 110) m.age_s = 0.01;  // past reply_deadline_s = 3 ms
    if (n >= 200 && n < 203) m.send = false;  // lost
    return m;
  };
  const LoopRun run = run_loop(config, script, 400);
  EXPECT_EQ(run.stats.late, 10);
  for (const MockLink::Reply& r : run.replies) ASSERT_FALSE(r.message >= 100 && r.message < 110);
  EXPECT_EQ(static_cast<long>(run.replies.size()), run.messages - 10 - 3);
  expect_smooth(*config.model, run.replies);
}

TEST(CellLoop, ARobotNotReadyIsHeldAndRestartsFromItsJoints) {
  cell::CellConfig config = loopback();
  // Motors off from message 300 to 500; meanwhile the arm is moved (by hand,
  // or a program of its own) 0.05 degrees a period on joint 1, 10 in all;
  // then a new session.
  VecX drift = VecX::Zero(6);
  drift[0] = 0.05 * kDeg;
  const auto script = [&](long n) {
    Message m;
    if (n >= 300 && n < 500) {
      m.may_move = false;
      m.drift = drift;
    }
    if (n == 500) m.new_session = true;
    return m;
  };
  const LoopRun run = run_loop(config, script, 900);
  EXPECT_EQ(run.stats.not_ready, 200);
  EXPECT_EQ(run.stats.robot_rejected, 0);
  // Held: each reply while not ready is the measured joints, which moved.
  const VecX at_300 = run.replies[299].q + drift;
  for (long n = 300; n < 500; ++n)
    ASSERT_LT((run.replies[static_cast<std::size_t>(n)].q -
               (at_300 + static_cast<double>(n - 300) * drift))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-9)
        << n;
  // After it: the references start from where the arm is (10 degrees on),
  // no jump.
  std::vector<MockLink::Reply> after(run.replies.begin() + 499, run.replies.end());
  EXPECT_NEAR(after.front().q[0] - run.replies[299].q[0], 10.0 * kDeg, 1e-9);
  expect_smooth(*config.model, after);
  EXPECT_EQ(run.count(TransitionReason::kSessionMismatch), 0);
}

TEST(CellLoop, RefusesNoLinkAndAConfigWithoutItsModel) {
  const cell::CellConfig config = loopback();
  EXPECT_THROW(cell::CellRunner(config, std::unique_ptr<cell::RobotLink>()), std::invalid_argument);
  cell::CellConfig unread = config;
  unread.model = nullptr;
  double clock = 0.0;
  EXPECT_THROW(cell::CellRunner(unread, std::make_unique<MockLink>(
                                            start_q(), [](long) { return kGood; }, clock)),
               std::invalid_argument);
}

}  // namespace
}  // namespace dangerfield
