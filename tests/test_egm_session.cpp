// EGM session rules: start, continue, loss, duplicates, reordering, timeouts,
// seqno wrap-around, readiness and utilisation counters.
#include <gtest/gtest.h>

#include "dangerfield/drivers/egm_session.hpp"

namespace dangerfield::drivers {
namespace {

using Event = EgmSession::Event;

EgmRobotState msg(std::uint32_t seqno, bool ready = true, double utilization = 50.0) {
  EgmRobotState s;
  s.seqno = seqno;
  s.joints = 6;
  s.motors_on = s.mci_running = s.rapid_running = ready;
  s.has_utilization = true;
  s.utilization = utilization;
  return s;
}

TEST(EgmSession, StartsContinuesAndCountsLoss) {
  EgmSession s;
  EXPECT_FALSE(s.active());
  EXPECT_EQ(s.on_message(msg(5), 0.000), Event::kNewSession);  // the first message starts one
  EXPECT_EQ(s.on_message(msg(6), 0.004), Event::kContinue);
  EXPECT_EQ(s.on_message(msg(9), 0.016), Event::kContinue);  // 7 and 8 lost
  EXPECT_EQ(s.counters().lost, 2);
  EXPECT_EQ(s.on_message(msg(9), 0.017), Event::kDuplicate);
  EXPECT_EQ(s.on_message(msg(8), 0.018), Event::kReordered);
  EXPECT_EQ(s.counters().duplicates, 1);
  EXPECT_EQ(s.counters().reordered, 1);
  EXPECT_EQ(s.counters().sessions, 1);
  EXPECT_EQ(s.counters().messages, 5);
}

TEST(EgmSession, SeqnoZeroOrSilenceStartsANewSession) {
  EgmSession s({0.1, 90.0});
  (void)s.on_message(msg(100), 0.0);
  (void)s.on_message(msg(101), 0.004);
  EXPECT_EQ(s.on_message(msg(0), 0.008), Event::kNewSession);  // the controller restarted EGM
  EXPECT_EQ(s.on_message(msg(1), 0.012), Event::kContinue);
  EXPECT_EQ(s.on_message(msg(2), 0.012 + 0.05),
            Event::kContinue);  // 50 ms of silence: same session
  EXPECT_EQ(s.on_message(msg(3), 0.062 + 0.15), Event::kNewSession);  // 150 ms: a new one
  EXPECT_EQ(s.counters().sessions, 3);
}

TEST(EgmSession, SeqnoWrapsAround) {
  EgmSession s;
  (void)s.on_message(msg(0xfffffffeu), 0.0);
  EXPECT_EQ(s.on_message(msg(0xffffffffu), 0.004), Event::kContinue);
  EXPECT_EQ(s.on_message(msg(1), 0.008), Event::kContinue);  // 0 lost in the wrap
  EXPECT_EQ(s.counters().lost, 1);
  EXPECT_EQ(s.on_message(msg(0xffffffffu), 0.009), Event::kReordered);
}

TEST(EgmSession, CountsNotReadyAndHighUtilisationAndNumbersReplies) {
  EgmSession s({0.1, 90.0});
  (void)s.on_message(msg(1, false), 0.0);
  (void)s.on_message(msg(2, true, 95.0), 0.004);
  EXPECT_EQ(s.counters().not_ready, 1);
  EXPECT_EQ(s.counters().high_utilization, 1);
  EXPECT_EQ(s.next_reply_seqno(), 0u);
  EXPECT_EQ(s.next_reply_seqno(), 1u);
  EXPECT_EQ(s.next_reply_seqno(), 2u);
}

}  // namespace
}  // namespace dangerfield::drivers
