// The EGM server over real loopback sockets, against a minimal controller.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>

#include "dangerfield/drivers/egm_server.hpp"
#include "egm.pb.h"

namespace dangerfield::drivers {
namespace {

// The server on an ephemeral loopback port. (Built member by member: GCC 12
// at -O3 warns falsely, -Wmaybe-uninitialized, about the nested braced form.)
EgmServerParams loopback_params() {
  EgmServerParams p;
  p.bind = {"127.0.0.1", 0};
  p.allowed = {"127.0.0.1"};
  return p;
}

std::string robot_message(std::uint32_t seqno, double j1_deg) {
  abb::egm::EgmRobot r;
  r.mutable_header()->set_seqno(seqno);
  r.mutable_header()->set_tm(seqno * 4);
  for (int k = 0; k < 6; ++k)
    r.mutable_feedback()->mutable_joints()->add_joints(k == 0 ? j1_deg : 0.0);
  r.mutable_motorstate()->set_state(abb::egm::EgmMotorState::MOTORS_ON);
  r.mutable_mcistate()->set_state(abb::egm::EgmMCIState::MCI_RUNNING);
  r.mutable_rapidexecstate()->set_state(abb::egm::EgmRapidCtrlExecState::RAPID_RUNNING);
  return r.SerializeAsString();
}

void send(UdpSocket& from, std::uint16_t port, const std::string& bytes) {
  ASSERT_TRUE(from.send_to(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(),
                           to_sockaddr({"127.0.0.1", port})));
}

bool read_reply(UdpSocket& s, abb::egm::EgmSensor& out) {
  std::uint8_t buf[1024];
  std::size_t n = 0;
  sockaddr_in from{};
  if (!s.wait_readable(1.0)) return false;
  return s.receive(buf, sizeof buf, &n, &from) == UdpSocket::Receive::kOk &&
         out.ParseFromArray(buf, static_cast<int>(n));
}

TEST(EgmServer, AnswersEachMessageWithOneReplyToItsSender) {
  EgmServer server(loopback_params());
  UdpSocket robot({"127.0.0.1", 0});
  EgmServer::Incoming in;
  VecX q = VecX::Zero(6);
  for (std::uint32_t seq = 0; seq < 50; ++seq) {
    send(robot, server.port(), robot_message(seq, 0.5 * seq));
    ASSERT_TRUE(server.receive(in, 1.0, 0.004 * seq)) << seq;
    EXPECT_EQ(in.event, seq == 0 ? EgmSession::Event::kNewSession : EgmSession::Event::kContinue);
    EXPECT_NEAR(in.state.q_rad[0], 0.5 * seq * M_PI / 180.0, 1e-12);
    q[0] = in.state.q_rad[0] + 0.001;
    ASSERT_TRUE(server.reply(q, in.state.tm_ms));
    abb::egm::EgmSensor reply;
    ASSERT_TRUE(read_reply(robot, reply));
    EXPECT_EQ(reply.header().seqno(), seq);  // our own increasing seqno
    EXPECT_EQ(reply.header().mtype(), abb::egm::EgmHeader::MSGTYPE_CORRECTION);
    EXPECT_NEAR(reply.planned().joints().joints(0), 0.5 * seq + 0.001 * 180.0 / M_PI, 1e-9);
  }
  EXPECT_EQ(server.counters().replies, 50);
  EXPECT_EQ(server.session_counters().sessions, 1);
}

TEST(EgmServer, SkipsForeignMalformedDuplicateAndReorderedDatagrams) {
  EgmServer server(loopback_params());
  UdpSocket robot({"127.0.0.1", 0});
  UdpSocket stranger({"127.0.0.2", 0});  // another loopback address: not on the allowlist
  send(robot, server.port(), robot_message(10, 1.0));
  send(stranger, server.port(), robot_message(11, 2.0));
  send(robot, server.port(), "garbage");
  send(robot, server.port(), robot_message(10, 1.0));  // duplicate
  send(robot, server.port(), robot_message(9, 1.0));   // reordered
  send(robot, server.port(), std::string(5000, 'x'));  // oversized
  send(robot, server.port(), robot_message(12, 3.0));  // 11 lost
  EgmServer::Incoming in;
  // All were waiting: the newest is acted on, as the start of the session.
  ASSERT_TRUE(server.receive(in, 1.0, 0.0));
  EXPECT_EQ(in.state.seqno, 12u);
  EXPECT_EQ(in.event, EgmSession::Event::kNewSession);
  EXPECT_EQ(server.counters().superseded, 1);
  EXPECT_FALSE(server.receive(in, 0.02, 0.01));  // nothing more: returns after the wait
  const auto& c = server.counters();
  EXPECT_EQ(c.datagrams, 7);
  EXPECT_EQ(c.foreign, 1);
  EXPECT_EQ(c.malformed, 1);
  EXPECT_EQ(c.oversized, 1);
  EXPECT_EQ(server.session_counters().duplicates, 1);
  EXPECT_EQ(server.session_counters().reordered, 1);
  EXPECT_EQ(server.session_counters().lost, 1);
  // No reply before any controller has spoken, and none to a stranger.
  EgmServer quiet(loopback_params());
  EXPECT_FALSE(quiet.reply(VecX::Zero(6), 0));
}

TEST(EgmServer, AfterAStallOnlyTheNewestMessageIsAnsweredAndItsAgeIsKnown) {
  EgmServer server(loopback_params());
  UdpSocket robot({"127.0.0.1", 0});
  EgmServer::Incoming in;
  // Linux turns arrival stamps on for the first such socket of a process from
  // a work queue, a moment later; until then a datagram is stamped when read.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  send(robot, server.port(), robot_message(0, 0.0));
  ASSERT_TRUE(server.receive(in, 1.0, 0.0));
  EXPECT_LT(in.age_s, 0.5);
  // The loop stalls while the robot keeps sending.
  for (std::uint32_t seq = 1; seq <= 5; ++seq) send(robot, server.port(), robot_message(seq, 1.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  ASSERT_TRUE(server.receive(in, 1.0, 0.05));
  EXPECT_EQ(in.state.seqno, 5u);
  EXPECT_EQ(in.event, EgmSession::Event::kContinue);
  EXPECT_GE(in.age_s, 0.025);  // it waited through the stall
  EXPECT_LT(in.age_s, 5.0);
  EXPECT_EQ(server.counters().superseded, 4);
  EXPECT_EQ(server.session_counters().lost, 0);
  ASSERT_TRUE(server.reply(VecX::Zero(6), in.state.tm_ms));
  EXPECT_EQ(server.counters().replies, 1);
}

}  // namespace
}  // namespace dangerfield::drivers
