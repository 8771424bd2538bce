// The fake robot against an EGM server driving the trajectory generator, over
// loopback, in real time: references never jump, even with loss, bursts of
// silence, duplicates, reordering and corrupted datagrams.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "dangerfield/drivers/egm_server.hpp"
#include "dangerfield/generator.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/peers/fake_robot.hpp"

namespace dangerfield {
namespace {

struct PcSide {
  long cycles = 0, sessions = 0;
  drivers::EgmServerCounters counters;
  drivers::EgmSessionCounters session;
};

// The PC: on every accepted EgmRobot, one generator step towards a far goal,
// one reply. A new session restarts the references from the measured joints.
PcSide run_pc(const RobotModel& model, drivers::EgmServer& server, std::atomic<bool>& stop) {
  TrajectoryGenerator gen(model, GeneratorParams{});
  GeneratorInput in = gen.make_input();
  GeneratorOutput out = gen.make_output();
  VecX goal_q(6);
  goal_q << 1.2, 0.5, -0.4, 0.8, 1.0, 1.5;
  RobotData data(model);
  forward_kinematics(model, data, goal_q);
  in.target = tool_pose(model, data);
  PcSide pc;
  drivers::EgmServer::Incoming msg;
  const auto t0 = std::chrono::steady_clock::now();
  while (!stop.load()) {
    const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!server.receive(msg, 0.05, now)) continue;
    in.has_measured = true;
    for (int k = 0; k < 6; ++k) in.measured_q[k] = msg.state.q_rad[static_cast<std::size_t>(k)];
    in.measured_qd.setZero();
    if (msg.event == drivers::EgmSession::Event::kNewSession) {
      ++pc.sessions;
      (void)gen.reset(in.measured_q, in.measured_qd);
    }
    in.has_measured = false;  // the lagging robot is compared in the report, not here
    (void)gen.update(in, out);
    (void)server.reply(out.q, msg.state.tm_ms);
    ++pc.cycles;
  }
  pc.counters = server.counters();
  pc.session = server.session_counters();
  return pc;
}

std::pair<peers::FakeRobotReport, PcSide> run_cell(peers::FakeRobotParams p) {
  const RobotModel model = io::load_robot("irb140");
  // A generous session timeout: a shared CI machine may starve the PC thread
  // for a while; timeouts have their own test (test_egm_session.cpp).
  // (Member by member: GCC 12 at -O3 warns falsely about the nested braced form.)
  drivers::EgmServerParams params;
  params.bind = {"127.0.0.1", 0};
  params.allowed = {"127.0.0.1"};
  params.session = {0.5, 90.0};
  drivers::EgmServer server(params);
  p.pc = {"127.0.0.1", server.port()};
  std::atomic<bool> stop{false};
  PcSide pc;
  std::thread t([&] { pc = run_pc(model, server, stop); });
  const peers::FakeRobotReport r = peers::run_fake_robot(model, p);
  stop = true;
  t.join();
  std::printf(
      "%s\nPC: %ld cycles, %ld sessions, %ld malformed, %ld lost, %ld duplicates, %ld "
      "reordered\n",
      r.to_json().c_str(), pc.cycles, pc.sessions, pc.counters.malformed, pc.session.lost,
      pc.session.duplicates, pc.session.reordered);
  return {r, pc};
}

TEST(FakeRobot, CleanLinkReferencesNeverJump) {
  peers::FakeRobotParams p;
  p.duration_s = 2.0;
  const auto [r, pc] = run_cell(p);
  EXPECT_GT(r.replies_received, 0.9 * r.packets_sent);
  EXPECT_GT(r.max_step_rad, 0.0);  // it moved
  EXPECT_LE(r.max_speed_ratio, 1.0 + 1e-9);
  EXPECT_EQ(r.limit_violations, 0);
  EXPECT_EQ(r.malformed_replies, 0);
  EXPECT_EQ(pc.sessions, 1);
}

TEST(FakeRobot, LossSilenceDuplicatesReorderingAndCorruptionStillNoJump) {
  peers::FakeRobotParams p = peers::FakeRobotParams::faulty_link();
  p.duration_s = 3.0;
  const auto [r, pc] = run_cell(p);
  EXPECT_LE(r.max_speed_ratio, 1.0 + 1e-9);
  EXPECT_EQ(r.limit_violations, 0);
  EXPECT_EQ(pc.sessions, 1);  // the session survives 50 ms of silence
  EXPECT_GT(pc.session.lost, 0);
  EXPECT_GT(pc.session.duplicates + pc.session.reordered, 0);
  EXPECT_GT(r.max_step_rad, 0.0);
}

}  // namespace
}  // namespace dangerfield
