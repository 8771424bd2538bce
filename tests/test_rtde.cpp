// Universal Robots RTDE: the codec (bytes as the guide lays them out, any TCP
// split), the client against a scripted server (every bad package counted
// and dropped) and against fake-ur, the cell's link (keep-alive stop, TCP
// drop and reconnect, the robot's protective stop, the speed slider, a
// stranger holding the registers) and the rtde: section's errors.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <random>
#include <thread>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/cell/robot_link.hpp"
#include "dangerfield/drivers/rtde.hpp"
#include "dangerfield/io/config_error.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/peers/fake_ur.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

namespace rtde = drivers::rtde;

rtde::State some_state(double t) {
  rtde::State s;
  s.timestamp_s = t;
  for (int k = 0; k < 6; ++k) {
    s.actual_q[static_cast<std::size_t>(k)] = 0.1 * k - 0.2;
    s.actual_qd[static_cast<std::size_t>(k)] = -0.01 * k;
    s.target_q[static_cast<std::size_t>(k)] = 0.1 * k - 0.19;
    s.tcp_force[static_cast<std::size_t>(k)] = 2.0 * k;
  }
  s.robot_mode = rtde::kRobotModeRunning;
  s.safety_mode = rtde::kSafetyNormal;
  s.runtime_state = rtde::kRuntimePlaying;
  s.speed_scaling = 0.75;
  s.keepalive_echo = 1234567;
  return s;
}

TEST(Rtde, FieldsAreBigEndianAsTheGuideSays) {
  std::uint8_t b[8];
  ASSERT_EQ(rtde::write_u16(b, 0x1234), 2u);
  EXPECT_EQ(b[0], 0x12);
  EXPECT_EQ(b[1], 0x34);
  rtde::write_u32(b, 0xA1B2C3D4u);
  EXPECT_EQ(b[0], 0xA1);
  EXPECT_EQ(b[3], 0xD4);
  rtde::write_double(b, 1.0);  // IEEE 754: 3F F0 00 ... 00
  EXPECT_EQ(b[0], 0x3F);
  EXPECT_EQ(b[1], 0xF0);
  for (int k = 2; k < 8; ++k) EXPECT_EQ(b[k], 0);
  EXPECT_EQ(rtde::read_double(b), 1.0);
  // A package: uint16 size (header included), uint8 type, payload.
  std::uint8_t p[16];
  const std::uint8_t payload[2] = {0x00, 0x02};
  ASSERT_EQ(rtde::write_package(rtde::Type::kRequestProtocolVersion, payload, 2, p, sizeof p), 5u);
  EXPECT_EQ(p[0], 0);
  EXPECT_EQ(p[1], 5);
  EXPECT_EQ(p[2], 'V');
  EXPECT_EQ(p[4], 2);
  // Too large for the buffer or the protocol's bound: nothing written.
  EXPECT_EQ(rtde::write_package(rtde::Type::kTextMessage, payload, 2, p, 4), 0u);
}

TEST(Rtde, StatesAndInputsRoundTripThroughAnySplitOfTheStream) {
  std::mt19937_64 rng(37);
  const int trials = testing::test_count(200);
  for (int trial = 0; trial < trials; ++trial) {
    // A few packages back to back: states, inputs and a text message.
    std::vector<std::uint8_t> bytes;
    std::uint8_t buf[rtde::kMaxPackageBytes];
    const rtde::State s = some_state(0.002 * trial);
    std::size_t n = rtde::write_state(3, s, buf, sizeof buf);
    bytes.insert(bytes.end(), buf, buf + n);
    const double q[6] = {0.1, -0.2, 0.3, -0.4, 0.5, -0.6};
    n = rtde::write_inputs(4, 99, q, buf, sizeof buf);
    bytes.insert(bytes.end(), buf, buf + n);
    n = rtde::write_text_message("servo program started", "fake-ur", 1, buf, sizeof buf);
    bytes.insert(bytes.end(), buf, buf + n);
    rtde::Stream stream;
    int seen = 0;
    for (std::size_t at = 0; at < bytes.size();) {
      const std::size_t chunk = std::min<std::size_t>(1 + rng() % 40, bytes.size() - at);
      std::memcpy(stream.space(), bytes.data() + at, chunk);
      stream.commit(chunk);
      at += chunk;
      rtde::Package p;
      while (stream.next(p) == rtde::Stream::Next::kPackage) {
        if (seen == 0) {
          rtde::State back;
          ASSERT_EQ(rtde::parse_state(p, 3, back), rtde::Parse::kOk);
          EXPECT_EQ(back.timestamp_s, s.timestamp_s);
          EXPECT_EQ(back.actual_q, s.actual_q);
          EXPECT_EQ(back.target_q, s.target_q);
          EXPECT_EQ(back.tcp_force, s.tcp_force);
          EXPECT_EQ(back.safety_mode, s.safety_mode);
          EXPECT_EQ(back.runtime_state, s.runtime_state);
          EXPECT_EQ(back.speed_scaling, s.speed_scaling);
          EXPECT_EQ(back.keepalive_echo, s.keepalive_echo);
          EXPECT_EQ(rtde::parse_state(p, 4, back), rtde::Parse::kWrongRecipe);
        } else if (seen == 1) {
          std::int32_t k = 0;
          double back[6];
          ASSERT_EQ(rtde::parse_inputs(p, 4, &k, back), rtde::Parse::kOk);
          EXPECT_EQ(k, 99);
          for (int j = 0; j < 6; ++j) EXPECT_EQ(back[j], q[j]);
        } else {
          std::string_view message, source;
          std::uint8_t level = 0;
          ASSERT_TRUE(rtde::parse_text_message(p, &message, &source, &level));
          EXPECT_EQ(message, "servo program started");
          EXPECT_EQ(source, "fake-ur");
          EXPECT_EQ(level, 1);
        }
        ++seen;
      }
    }
    ASSERT_EQ(seen, 3) << "trial " << trial;
  }
}

TEST(Rtde, BadPackagesAreRefusedByTheParsers) {
  std::uint8_t buf[rtde::kMaxPackageBytes];
  rtde::State s = some_state(1.0);
  s.actual_q[2] = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = rtde::write_state(1, s, buf, sizeof buf);
  rtde::Package p{buf[2], buf + 3, n - 3};
  rtde::State out;
  EXPECT_EQ(rtde::parse_state(p, 1, out), rtde::Parse::kNotFinite);
  p.size -= 1;
  EXPECT_EQ(rtde::parse_state(p, 1, out), rtde::Parse::kWrongSize);
  // A header of size 2 (below its own 3 bytes) or beyond the bound loses the framing.
  for (const std::uint16_t size : {std::uint16_t{2}, std::uint16_t{60000}}) {
    rtde::Stream stream;
    std::uint8_t header[3] = {static_cast<std::uint8_t>(size >> 8), static_cast<std::uint8_t>(size),
                              'U'};
    std::memcpy(stream.space(), header, 3);
    stream.commit(3);
    EXPECT_EQ(stream.next(p), rtde::Stream::Next::kBroken) << size;
  }
  // A text message whose lengths overrun its payload.
  const std::uint8_t bad[] = {200, 'a', 'b'};
  std::string_view m, src;
  std::uint8_t level = 0;
  EXPECT_FALSE(rtde::parse_text_message({'M', bad, sizeof bad}, &m, &src, &level));
}

// The age of a state from its stamp: the wait beyond the fastest delivery,
// following drift and a changed route within two windows.
TEST(RtdeLink, TheAgeIsTheWaitBeyondTheFastestDelivery) {
  cell::DeliveryAge age(1.0);
  const double offset = 123.456;  // the clocks' difference
  for (int i = 0; i < 500; ++i) EXPECT_NEAR(age(offset + 0.002 * i, 0.002 * i), 0.0, 1e-12);
  // A state read 3 ms late is 3 ms old.
  EXPECT_NEAR(age(offset + 1.003, 1.0), 0.003, 1e-12);
  // One delivered 2 ms faster than all before: the new least offset, for at most two windows.
  EXPECT_NEAR(age(offset + 1.002 - 0.002, 1.002), 0.0, 1e-12);
  EXPECT_NEAR(age(offset + 1.5, 1.5), 0.002, 1e-12);
  double last = 1.0;
  for (int i = 0; i < 1500; ++i) last = age(offset + 1.6 + 0.002 * i, 1.6 + 0.002 * i);
  EXPECT_NEAR(last, 0.0, 1e-12);  // forgotten after two windows
  // The PC's clock 100 ppm fast: the age stays within the drift over two windows.
  cell::DeliveryAge drifting(1.0);
  double worst = 0.0;
  for (int i = 0; i < 50000; ++i) {
    const double t = 0.002 * i;
    worst = std::max(worst, drifting(offset + t * (1.0 + 1e-4), t));
  }
  EXPECT_LT(worst, 2.1e-4);
}

// A controller that negotiates as the guide says, then sends what the test
// scripts: a package of an unknown type, states out of order, a state of
// the wrong size, a good one, and last a header beyond the bound.
TEST(RtdeClient, CountsAndDropsEveryBadPackage) {
  drivers::TcpListener listener({"127.0.0.1", 0});
  drivers::TcpListener script({"127.0.0.1", 0});
  std::thread server([&] {
    drivers::TcpStream s = listener.accept(5.0);
    ASSERT_TRUE(s.open());
    rtde::Stream in;
    const auto send = [&](rtde::Type t, const void* payload, std::size_t size) {
      std::uint8_t buf[rtde::kMaxPackageBytes];
      const std::size_t n =
          rtde::write_package(t, static_cast<const std::uint8_t*>(payload), size, buf, sizeof buf);
      ASSERT_TRUE(s.write_all(buf, n, 1.0));
    };
    for (int replies = 0; replies < 5;) {
      std::size_t n = 0;
      if (s.read(in.space(), in.room(), &n, 1.0) == drivers::TcpStream::Read::kData) in.commit(n);
      rtde::Package p;
      while (in.next(p) == rtde::Stream::Next::kPackage) {
        const std::uint8_t yes = 1;
        switch (static_cast<rtde::Type>(p.type)) {
          case rtde::Type::kRequestProtocolVersion:
          case rtde::Type::kStart:
            send(static_cast<rtde::Type>(p.type), &yes, 1);
            break;
          case rtde::Type::kGetUrcontrolVersion: {
            std::uint8_t v[16] = {};
            rtde::write_u32(v, 5);
            rtde::write_u32(v + 4, 15);
            send(rtde::Type::kGetUrcontrolVersion, v, 16);
            break;
          }
          case rtde::Type::kSetupOutputs: {
            std::string r = "\x01" + std::string(rtde::kOutputTypes);
            send(rtde::Type::kSetupOutputs, r.data(), r.size());
            break;
          }
          case rtde::Type::kSetupInputs: {
            std::string r = "\x02" + std::string(rtde::kInputTypes);
            send(rtde::Type::kSetupInputs, r.data(), r.size());
            break;
          }
          default:
            break;
        }
        ++replies;
      }
    }
    std::uint8_t buf[rtde::kMaxPackageBytes];
    const auto state = [&](double t) {
      const std::size_t n = rtde::write_state(1, some_state(t), buf, sizeof buf);
      ASSERT_TRUE(s.write_all(buf, n, 1.0));
    };
    const std::uint8_t junk[4] = {1, 2, 3, 4};
    send(static_cast<rtde::Type>('Z'), junk, 4);  // unknown type
    state(2.0);
    state(1.0);  // older: out of order
    const std::size_t n = rtde::write_state(1, some_state(3.0), buf, sizeof buf);
    buf[1] = static_cast<std::uint8_t>(buf[1] - 1);  // one byte short: wrong size
    ASSERT_TRUE(s.write_all(buf, n - 1, 1.0));
    state(4.0);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const std::uint8_t huge[3] = {0xff, 0xff, 'U'};
    ASSERT_TRUE(s.write_all(huge, 3, 1.0));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  });
  drivers::RtdeClientParams params;
  params.controller = {"127.0.0.1", listener.port()};
  params.script_port = script.port();
  params.frequency_hz = 250.0;
  drivers::RtdeClient client(params);
  ASSERT_EQ(client.connect(), drivers::RtdeConnect::kOk) << client.detail();
  EXPECT_EQ(client.controller_version()[0], 5u);
  EXPECT_EQ(client.controller_version()[1], 15u);
  rtde::State s;
  double newest = 0.0;
  for (int i = 0; i < 100 && client.connected(); ++i)
    if (client.poll(s, 0.01)) newest = s.timestamp_s;
  server.join();
  const drivers::RtdeCounters& c = client.counters();
  EXPECT_EQ(newest, 4.0);
  EXPECT_EQ(c.states, 2);
  EXPECT_EQ(c.unknown_type, 1);
  EXPECT_EQ(c.out_of_order, 1);
  EXPECT_EQ(c.malformed, 1);
  EXPECT_EQ(c.oversized, 1);
  EXPECT_EQ(c.disconnects, 1);
  EXPECT_FALSE(client.connected());
}

// The UR5e cell of the demo, pointed at a fake controller's ports, without
// the sensors.
cell::CellConfig ur_cell(std::uint16_t rtde_port, std::uint16_t script_port) {
  cell::CellConfig c =
      cell::load_cell_config(DANGERFIELD_SOURCE_DIR "/cells/ur5e_rtde_fake_cell.yaml");
  c.rtde.client.controller.port = rtde_port;
  c.rtde.client.script_port = script_port;
  c.force.reset();
  c.tracker.reset();
  c.realtime = {};
  return c;
}

VecX ur_start_q() {
  VecX q(6);
  q << 70.0, -90.0, 90.0, -90.0, -90.0, 0.0;
  return q * (M_PI / 180.0);
}

struct UrRun {
  cell::RunStats stats;
  peers::FakeUrReport report;
  std::vector<Transition> transitions;
  bool has(TransitionReason r) const {
    for (const Transition& t : transitions)
      if (t.reason == r) return true;
    return false;
  }
};

// `dangerfield run` of the UR cell against fake-ur with `p`'s faults for `seconds`.
UrRun run_ur_cell(peers::FakeUrParams p, double seconds) {
  const RobotModel model = io::load_robot("ur5e");
  p.rtde = {"127.0.0.1", 0};
  p.script = {"127.0.0.1", 0};
  p.duration_s = seconds + 2.0;
  p.q0 = ur_start_q();
  peers::FakeUrController fake(model, p);
  std::atomic<bool> stop_fake{false}, stop_run{false};
  UrRun out;
  std::thread controller([&] { out.report = fake.run(&stop_fake); });
  cell::CellConfig c = ur_cell(fake.rtde_port(), fake.script_port());
  c.duration_s = seconds;
  cell::CellHooks hooks;
  hooks.on_transition = [&](const Transition& t) { out.transitions.push_back(t); };
  {
    cell::CellRunner runner(c, ::testing::TempDir() + "/rtde_cycles.csv");
    out.stats = runner.run(stop_run, hooks);
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the keep-alive stop
  stop_fake = true;
  controller.join();
  std::printf("%s%s\n", out.stats.to_text().c_str(), out.report.to_json().c_str());
  return out;
}

TEST(RtdeCell, DrivesTheArmAndAStoppedPcStopsIt) {
  const UrRun r = run_ur_cell({}, 3.0);
  EXPECT_EQ(r.stats.link.protocol, "rtde");
  EXPECT_EQ(r.stats.link.at("connections"), 1);
  EXPECT_GT(r.stats.cycles, 200);  // of 1500 at 500 Hz (fewer on a loaded machine)
  EXPECT_GT(r.report.inputs_received, 200);
  EXPECT_EQ(r.report.limit_violations, 0);
  EXPECT_LE(r.report.max_speed_ratio, 0.5 + 1e-6);  // velocity_scale 0.5: no jump
  EXPECT_GT(r.report.max_speed_ratio, 0.2);         // it moved
  EXPECT_EQ(r.report.malformed_inputs, 0);
  EXPECT_EQ(r.report.scripts_received, 1);  // sent once, at the connection
  // The PC gone, the program stopped the arm by itself.
  EXPECT_GE(r.report.keepalive_stops, 1);
  // The controller's messages: the last one kept for run_stats.json.
  EXPECT_EQ(r.stats.link.last_message, "fake-ur: dangerfield: servo program started");
  EXPECT_NE(r.stats.to_json().find("\"last_message\""), std::string::npos);
  EXPECT_EQ(r.report.moved_while_stopped, 0);
}

TEST(RtdeCell, ADroppedLinkReconnectsAsANewSession) {
  peers::FakeUrParams p;
  p.drop_at_s = 1.0;
  const UrRun r = run_ur_cell(p, 4.0);
  EXPECT_EQ(r.stats.link.at("reconnections"), 1);
  EXPECT_EQ(r.stats.link.at("disconnects"), 1);
  EXPECT_GE(r.report.connections, 2);
  EXPECT_GE(r.report.scripts_received, 2);  // the program sent again
  EXPECT_TRUE(r.has(TransitionReason::kNewSession));
  EXPECT_EQ(r.report.limit_violations, 0);
  EXPECT_LE(r.report.max_speed_ratio, 0.5 + 1e-6);
}

TEST(RtdeCell, TheRobotsProtectiveStopIsAStopReasonOfItsOwn) {
  peers::FakeUrParams p;
  p.protective_stop_at_s = 1.0;
  p.protective_stop_s = 0.5;
  const UrRun r = run_ur_cell(p, 5.0);
  EXPECT_TRUE(r.has(TransitionReason::kRobotStop));
  EXPECT_EQ(r.stats.faults.robot_stop, 1);
  EXPECT_EQ(r.stats.link.at("robot_stops"), 1);
  EXPECT_GE(r.stats.link.at("scripts_sent"), 2);     // the ended program sent again
  EXPECT_TRUE(r.has(TransitionReason::kRecovered));  // and the task went on
  EXPECT_EQ(r.report.moved_while_stopped, 0);
  EXPECT_LE(r.report.max_speed_ratio, 0.5 + 1e-6);
}

TEST(RtdeCell, TheSpeedSliderScalesTheReferences) {
  peers::FakeUrParams p;
  p.speed_scaling = 0.4;
  const UrRun r = run_ur_cell(p, 3.0);
  EXPECT_GT(r.stats.link.at("speed_scaled"), 200);
  // velocity_scale 0.5 times the slider's 0.4.
  EXPECT_LE(r.report.max_speed_ratio, 0.2 + 1e-6);
  EXPECT_GT(r.report.max_speed_ratio, 0.1);
  EXPECT_EQ(r.stats.faults.tracking_error, 0);
}

TEST(RtdeCell, AStalledControllerIsANewSessionWhenItSpeaksAgain) {
  peers::FakeUrParams p;
  p.stall_at_s = 1.0;
  p.stall_s = 0.3;  // no states: no replies, so its program's keep-alive stop
  const UrRun r = run_ur_cell(p, 4.0);
  EXPECT_GE(r.report.keepalive_stops, 2);  // the stall's, and the one after the run
  EXPECT_TRUE(r.has(TransitionReason::kNewSession));
  EXPECT_EQ(r.stats.link.at("disconnects"), 0);
  EXPECT_EQ(r.report.limit_violations, 0);
  EXPECT_LE(r.report.max_speed_ratio, 0.5 + 1e-6);
  EXPECT_EQ(r.stats.faults.tracking_error, 0);
}

TEST(RtdeCell, GarbageOnTheStreamReconnects) {
  peers::FakeUrParams p;
  p.garbage_at_s = 1.0;
  const UrRun r = run_ur_cell(p, 3.5);
  EXPECT_EQ(r.stats.link.at("oversized"), 1);
  EXPECT_EQ(r.stats.link.at("reconnections"), 1);
  EXPECT_EQ(r.report.limit_violations, 0);
}

TEST(RtdeCell, AStrangerHoldingTheRegistersIsAClearSetupError) {
  const RobotModel model = io::load_robot("ur5e");
  peers::FakeUrParams p;
  p.rtde = {"127.0.0.1", 0};
  p.script = {"127.0.0.1", 0};
  p.registers_in_use_below = 30;  // input_int_register_24 is someone else's
  p.duration_s = 3.0;
  peers::FakeUrController fake(model, p);
  std::atomic<bool> stop{false};
  std::thread controller([&] { (void)fake.run(&stop); });
  const cell::CellConfig c = ur_cell(fake.rtde_port(), fake.script_port());
  try {
    cell::RtdeLink link(c.rtde, c.generator.period_s);
    ADD_FAILURE() << "connected to registers in use";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("in use by another RTDE client"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("IN_USE"), std::string::npos) << e.what();
  }
  stop = true;
  controller.join();
}

TEST(RtdeCell, NoControllerIsRetriedNotFatal) {
  std::uint16_t port = 0;
  {
    drivers::TcpListener taken({"127.0.0.1", 0});  // a free port, then nobody on it
    port = taken.port();
  }
  cell::CellConfig c = ur_cell(1, 1);
  c.rtde.client.controller.port = port;
  c.rtde.reconnect_s = 0.05;
  cell::RtdeLink link(c.rtde, c.generator.period_s);  // refused: no throw
  cell::RobotState s;
  EXPECT_FALSE(link.receive(s, 0.01, 0.0));
  EXPECT_FALSE(link.receive(s, 0.01, 1.0));
  cell::RunStats stats;
  link.report(stats);
  EXPECT_EQ(stats.link.at("connections"), 0);
  EXPECT_GE(stats.link.at("connect_failures"), 2);
}

TEST(RtdeConfig, SectionErrorsNameTheKey) {
  const std::string base =
      testing::read_file(DANGERFIELD_SOURCE_DIR "/cells/ur5e_rtde_fake_cell.yaml");
  const std::string file = DANGERFIELD_SOURCE_DIR "/cells/edited.yaml";
  const auto error_of = [&](const std::string& from, const std::string& to,
                            std::string text = "") -> std::string {
    if (text.empty()) text = base;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    try {
      (void)cell::parse_cell_config(text, file);
    } catch (const io::ConfigError& e) {
      return e.what();
    }
    return "no error";
  };
  EXPECT_NE(error_of("keepalive_register: 24", "keepalive_register: 48").find("keepalive_register"),
            std::string::npos);
  EXPECT_NE(error_of("first_double_register: 24", "first_double_register: 43")
                .find("first_double_register"),
            std::string::npos);
  EXPECT_NE(error_of("gain: 300", "gain: 5000").find("gain"), std::string::npos);
  EXPECT_NE(error_of("period_s: 0.002", "period_s: 0.003").find("2 ms"), std::string::npos);
  // A 7-joint arm (its waypoints of 7 joints).
  std::string seven = base;
  for (auto at = seven.find("q_deg: ["); at != std::string::npos;
       at = seven.find("q_deg: [", at + 1))
    seven.insert(at + 8, "0, ");
  EXPECT_NE(error_of("robot: ur5e", "robot: iiwa14", seven).find("6-joint"), std::string::npos)
      << error_of("robot: ur5e", "robot: iiwa14", seven);
  EXPECT_NE(error_of("script: urscript/dangerfield_servo.script", "script: nowhere.script")
                .find("cannot read the servo program"),
            std::string::npos);
  EXPECT_NE(error_of("controller: 127.0.0.1:30004", "controller: 127.0.0.1").find("controller"),
            std::string::npos);
  EXPECT_NE(error_of("keepalive_timeout_s: 0.1", "keepalive_timeout_s: 0.001")
                .find("keepalive_timeout_s"),
            std::string::npos);
  EXPECT_NE(error_of("rtde:\n", "egm:\n  bind: 127.0.0.1:6511\n  allowed: [127.0.0.1]\nrtde:\n")
                .find("one robot protocol section"),
            std::string::npos);
}

TEST(RtdeConfig, TheServoProgramHasEveryValueFilledIn) {
  const cell::CellConfig c =
      cell::load_cell_config(DANGERFIELD_SOURCE_DIR "/cells/ur5e_rtde_fake_cell.yaml");
  const std::string& s = c.rtde.client.script;
  EXPECT_EQ(s.find("{{"), std::string::npos);
  EXPECT_NE(s.find("global df_keepalive_register = 24"), std::string::npos);
  EXPECT_NE(s.find("global df_servo_t = 0.002"), std::string::npos);
  EXPECT_NE(s.find("global df_gain = 300"), std::string::npos);
  EXPECT_NE(s.find("global df_keepalive_timeout_s = 0.1"), std::string::npos);
  EXPECT_NE(s.find("stopj(df_stop_deceleration)"), std::string::npos);
  // An unknown placeholder is an error naming the file and line.
  cell::RtdeConfig r;
  try {
    (void)cell::servo_program("a\nb {{SPEED}}\n", r, 0.002, "prog.script");
    ADD_FAILURE() << "no error";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("prog.script:2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("{{SPEED}}"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dangerfield
