// `dangerfield run`'s loop end to end over real loopback sockets, against the
// fake robot, the fake F/T sensor and the fake tracker: references never
// jump, faults of every device are counted and stop the arm when they
// persist, a stalled loop answers no stale message, SIGINT brakes.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "cell_util.hpp"
#include "config_edits.hpp"
#include "dangerfield/cell/cell.hpp"
#include "dangerfield/cell/robot_link.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "dangerfield/peers/fake_robot.hpp"
#include "dangerfield/peers/fake_sensors.hpp"
#include "egm.pb.h"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using namespace std::chrono_literals;
constexpr double kDeg = M_PI / 180.0;

const RobotModel& irb140() {
  static const RobotModel model = io::load_robot("irb140");
  return model;
}

cell::CellConfig loopback() { return testing::loopback_cell(); }
VecX start_q() { return testing::loopback_start_q(); }

struct CellRun {
  cell::RunStats stats;
  peers::FakeRobotReport robot;
  std::vector<Transition> transitions;
  double returned_after_s = 0.0;  ///< When run() returned, from its start.
  int count(TransitionReason reason) const {
    int n = 0;
    for (const Transition& t : transitions) n += t.reason == reason;
    return n;
  }
};

// Runs the cell against the fake robot; SIGINT (the stop flag) at stop_at_s.
CellRun run_cell(const cell::CellConfig& config, peers::FakeRobotParams robot, double stop_at_s,
                 const std::function<void(cell::CellRunner&)>& peers = nullptr,
                 std::function<void(long)> after_cycle = nullptr,
                 const std::string& log_path = "") {
  cell::CellRunner runner(config, log_path);
  if (peers) peers(runner);
  robot.pc = {"127.0.0.1", runner.egm_port()};
  if (robot.q0.size() == 0) robot.q0 = start_q();
  CellRun run;
  std::atomic<bool> stop{false};
  std::thread robot_thread([&] { run.robot = peers::run_fake_robot(irb140(), robot); });
  std::thread timer([&] {
    std::this_thread::sleep_for(std::chrono::duration<double>(stop_at_s));
    stop = true;
  });
  std::mutex m;
  cell::CellHooks hooks;
  hooks.on_transition = [&](const Transition& t) {
    const std::lock_guard<std::mutex> lock(m);
    run.transitions.push_back(t);
  };
  hooks.after_cycle = std::move(after_cycle);
  const auto t0 = std::chrono::steady_clock::now();
  run.stats = runner.run(stop, hooks);
  run.returned_after_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  timer.join();
  robot_thread.join();
  std::printf("%s%s\n", run.stats.to_text().c_str(), run.robot.to_json().c_str());
  return run;
}

void expect_no_jump(const CellRun& r) {
  EXPECT_LE(r.robot.max_speed_ratio, 1.0 + 1e-9);
  EXPECT_EQ(r.robot.limit_violations, 0);
  EXPECT_EQ(r.robot.malformed_replies, 0);
}

TEST(Cell, RunsTheTaskAndBrakesToStandstillOnSigint) {
  peers::FakeRobotParams robot;
  robot.duration_s = 4.0;
  const CellRun r = run_cell(loopback(), robot, 2.5);
  expect_no_jump(r);
  EXPECT_GT(r.stats.cycles, 300);
  EXPECT_GT(r.robot.max_step_rad, 0.0);  // it moved
  EXPECT_EQ(r.stats.link.at("sessions"), 1);
  // SIGINT: braked while answering, then returned well before the robot left.
  ASSERT_FALSE(r.transitions.empty());
  EXPECT_EQ(r.transitions.back().reason, TransitionReason::kStopRequested);
  EXPECT_EQ(r.stats.final_state, SupervisorState::kProtectiveStop);
  EXPECT_LT(r.returned_after_s, 3.5);
  EXPECT_EQ(r.stats.faults.invalid_input + r.stats.faults.tracking_error + r.stats.faults.limit, 0);
  EXPECT_GT(r.stats.compute.count, 0);
  EXPECT_GT(r.stats.compute.p50_us, 0.0);
  EXPECT_LE(r.stats.compute.p50_us, r.stats.compute.p99_us);
  EXPECT_LE(r.stats.compute.p99_us, r.stats.compute.max_us);
}

TEST(Cell, EgmLossSilenceDuplicatesReorderingDelayAndCorruptionNeverJump) {
  peers::FakeRobotParams robot = peers::FakeRobotParams::faulty_link();
  robot.duration_s = 4.0;
  robot.delay = 0.02;  // and 2 % delayed by 12 ms
  robot.delay_s = 0.012;
  const CellRun r = run_cell(loopback(), robot, 3.5);
  expect_no_jump(r);
  EXPECT_EQ(r.stats.link.at("sessions"), 1);  // the session survives 50 ms of silence
  EXPECT_GT(r.stats.link.at("lost"), 0);
  EXPECT_GT(r.stats.link.at("duplicates"), 0);
  EXPECT_GT(r.stats.link.at("reordered"), 0);
  EXPECT_GT(r.stats.link.at("malformed"), 0);
  EXPECT_GT(r.stats.missed_cycles, 0.2 * robot.duration_s / 0.004);
  EXPECT_GT(r.robot.max_step_rad, 0.0);
}

TEST(Cell, StalledLoopAnswersNoStaleMessageAndRestartsFromTheMeasuredJoints) {
  cell::CellConfig config = loopback();
  config.egm.server.session.timeout_s = 0.1;
  peers::FakeRobotParams robot;
  robot.duration_s = 3.0;
  // The loop stalls for 300 ms once, moving.
  const CellRun r = run_cell(config, robot, 2.5, nullptr, [](long cycle) {
    if (cycle == 250) std::this_thread::sleep_for(300ms);
  });
  expect_no_jump(r);
  // Replies arrived within a few periods of their message, never 300 ms late.
  EXPECT_LT(r.robot.max_reply_latency_s, 0.1);
  EXPECT_GT(r.stats.link.at("superseded"), 0);  // the backlog was not answered
  EXPECT_EQ(r.stats.link.at("sessions"), 2);
  EXPECT_EQ(r.count(TransitionReason::kNewSession), 1);
}

TEST(Cell, RobotNotReadyHoldsTheArmAndRestartsFromItsJoints) {
  peers::FakeRobotParams robot;
  robot.duration_s = 3.5;
  robot.not_ready_from_s = 1.0;
  robot.not_ready_s = 0.5;
  const CellRun r = run_cell(loopback(), robot, 3.0);
  expect_no_jump(r);
  EXPECT_GT(r.stats.not_ready, 100);
  EXPECT_EQ(r.robot.moved_while_not_ready, 0);
  EXPECT_GE(r.count(TransitionReason::kNewSession), 1);
}

// Datagrams a tracker should never send, and one the receiver cannot use.
std::vector<std::string> bad_skeleton_datagrams() {
  Skeleton dim = Skeleton::for_layout(SkeletonLayout::nite15());
  dim.t_s = 1e6;  // newest of all, but no joint confident enough: an unknown person
  for (std::size_t i = 0; i < dim.position.size(); ++i) {
    dim.position[i] = Vec3(2.0, 0.1 * static_cast<double>(i), 1.0);
    dim.confidence[i] = 0.1;
  }
  return {R"({"t":1,"layout":"nite15","joints":{"head":[NaN,0,1,1]}})",  // not JSON
          R"({"t":1,"layout":"nite15","joints":{"head":[1e999,0,1,1]}})",
          R"({"t":1,"layout":"nite15","joints":{"head":[1,0,1,2.0]}})",  // confidence > 1
          R"({"t":1,"layout":"nite15","joints":{"head":[1,0]}})",        // truncated joint
          "{\"t\":1,\"layout\":",                                        // truncated
          std::string(9000, '['),                                        // oversized
          io::skeleton_json(dim, SkeletonLayout::nite15())};
}

// The loopback cell with a nite15 tracker on any free loopback port.
cell::CellConfig loopback_with_tracker() {
  cell::CellConfig config = loopback();
  config.tracker.emplace();
  config.tracker->bind = {"127.0.0.1", 0};
  config.tracker->allowed = {"127.0.0.1"};
  config.tracker->layout = SkeletonLayout::nite15();
  config.tracker->joints = PrimitiveJoints::nite15();
  return config;
}

// A standing person of the nite15 layout at (x, y), the nine joints the
// primitives need at `confidence`.
Skeleton standing(int id, double x, double y, double confidence) {
  const SkeletonLayout layout = SkeletonLayout::nite15();
  Skeleton s = Skeleton::for_layout(layout);
  s.person = id;
  const auto put = [&](const char* joint, double dy, double z) {
    const auto i = static_cast<std::size_t>(layout.index(joint));
    s.position[i] = Vec3(x, y + dy, z);
    s.confidence[i] = confidence;
  };
  put("head", 0.0, 1.7);
  put("left_shoulder", 0.2, 1.45);
  put("right_shoulder", -0.2, 1.45);
  put("left_elbow", 0.25, 1.15);
  put("right_elbow", -0.25, 1.15);
  put("left_hand", 0.25, 0.9);
  put("right_hand", -0.25, 0.9);
  put("left_hip", 0.1, 0.95);
  put("right_hip", -0.1, 0.95);
  return s;
}

// Two people in full lists of bodies: both tracked, the arm works; then one
// stays listed with nothing usable (hidden behind the other): unknown, and
// the arm stops once their data are stale, the other's fresh data
// notwithstanding.
TEST(Cell, EveryPersonOfAFullListIsTrackedAndAHiddenOneStopsTheArm) {
  cell::CellConfig config = loopback_with_tracker();
  // Blind as soon as stale: the stop of a cell that allows no reachable set.
  config.supervisor.max_blind_s = config.supervisor.max_obstacle_age_s;
  peers::FakeRobotParams robot;
  robot.duration_s = 4.5;
  std::thread tracker;
  const CellRun r = run_cell(config, robot, 4.0, [&](cell::CellRunner& runner) {
    const std::uint16_t port = runner.tracker_port();
    tracker = std::thread([port] {
      drivers::UdpSocket tx({"127.0.0.1", 0});
      const sockaddr_in to = drivers::to_sockaddr({"127.0.0.1", port});
      for (int k = 0; k < 120; ++k) {  // 4 s at 30 Hz
        TrackerFrame f;
        f.t_s = k / 30.0;
        f.frame = k;
        f.lists_everyone = true;
        f.bodies = {standing(0, 3.0, 2.0, 0.9), standing(1, -3.0, -2.0, k < 60 ? 0.9 : 0.1)};
        const std::string d = io::tracker_frame_json(f, SkeletonLayout::nite15());
        tx.send_to(reinterpret_cast<const std::uint8_t*>(d.data()), d.size(), to);
        std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / 30.0));
      }
    });
    std::this_thread::sleep_for(100ms);  // the first frames arrive before the robot
  });
  tracker.join();
  expect_no_jump(r);
  double stale_t = -1.0;
  for (const Transition& t : r.transitions)
    if (t.reason == TransitionReason::kStaleObstacles && stale_t < 0.0) stale_t = t.t_s;
  // Person 1 hidden from the 60th frame (2 s after the first, the robot
  // starting 0.1 s after it): stale max_obstacle_age_s later, not before.
  EXPECT_GT(stale_t, 1.9 + config.supervisor.max_obstacle_age_s - 0.1);
  EXPECT_LT(stale_t, 2.0 + config.supervisor.max_obstacle_age_s + 0.5);
  ASSERT_TRUE(r.stats.tracker.has_value());
  EXPECT_GT(r.stats.tracker->accepted, 90);
  EXPECT_EQ(r.stats.tracker->malformed, 0);
  EXPECT_GT(r.stats.person_unknown, 30);
}

// `dangerfield run` with the ssm controller: a person standing by the arm
// over the wire slows it on its path (speed_scale < 1 in cycles.csv) and
// the cell runs on without a protective stop.
TEST(Cell, TheSsmControllerSlowsForAPersonOverTheWire) {
  cell::CellConfig config = loopback_with_tracker();
  config.supervisor.controller = Controller::kSsm;
  peers::FakeRobotParams robot;
  robot.duration_s = 4.5;
  std::thread tracker;
  const std::string log = (std::filesystem::temp_directory_path() / "df_ssm_cycles.csv").string();
  const CellRun r = run_cell(
      config, robot, 4.0,
      [&](cell::CellRunner& runner) {
        const std::uint16_t port = runner.tracker_port();
        tracker = std::thread([port] {
          drivers::UdpSocket tx({"127.0.0.1", 0});
          const sockaddr_in to = drivers::to_sockaddr({"127.0.0.1", port});
          for (int k = 0; k < 120; ++k) {  // 4 s at 30 Hz, 0.9 m in front of the base
            Skeleton s = standing(0, 0.9, 0.0, 0.9);
            s.t_s = k / 30.0;
            const std::string d = io::skeleton_json(s, SkeletonLayout::nite15());
            tx.send_to(reinterpret_cast<const std::uint8_t*>(d.data()), d.size(), to);
            std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / 30.0));
          }
        });
        std::this_thread::sleep_for(100ms);
      },
      nullptr, log);
  tracker.join();
  expect_no_jump(r);
  EXPECT_EQ(r.count(TransitionReason::kStaleObstacles), 0);
  std::ifstream in(log);
  std::string line;
  std::getline(in, line);
  ASSERT_EQ(line.substr(line.rfind(',') + 1), "speed_scale");
  double least = 1.0;
  long rows = 0;
  while (std::getline(in, line)) {
    least = std::min(least, std::stod(line.substr(line.rfind(',') + 1)));
    ++rows;
  }
  std::filesystem::remove(log);
  std::printf("ssm over the wire: least speed scale %.3f over %ld cycles\n", least, rows);
  EXPECT_GT(rows, 500);
  EXPECT_LT(least, 0.9) << "the person slowed the arm";
}

// The tracker's section sizes the people and, with its rate, the stale
// bound a file leaves out.
TEST(CellConfig, TheTrackerSizesThePeopleAndTheStaleBound) {
  const std::string text = testing::read_file(DANGERFIELD_TEST_DATA "/cells/loopback.yaml");
  const cell::CellConfig c = cell::parse_cell_config(
      text + "tracker: {allowed: [127.0.0.1], latency_s: 0.2, rate_hz: 15, max_people: 3}\n",
      "cell.yaml");
  ASSERT_TRUE(c.tracker);
  EXPECT_EQ(c.tracker->max_people, 3);
  EXPECT_NEAR(c.supervisor.max_obstacle_age_s, 0.2 + 3.0 / 15.0 + c.generator.period_s, 1e-12);
  EXPECT_GE(c.generator.max_obstacles, 3 * PersonModel::kMaxPrimitives);
  try {
    (void)cell::parse_cell_config(text + "tracker: {allowed: [127.0.0.1], max_people: 0}\n",
                                  "cell.yaml");
    FAIL() << "max_people 0 loaded";
  } catch (const Error& e) {
    EXPECT_EQ(e.key(), "tracker.max_people") << e.what();
  }
}

// The tracker: nobody in view with now and then a bad datagram; then only
// bad datagrams for 0.6 s; then good frames again from a restarted clock.
TEST(Cell, SkeletonStreamFaultsAreCountedAndItsLossIsAProtectiveStopUntilItReturns) {
  cell::CellConfig config = loopback_with_tracker();
  config.supervisor.max_blind_s = config.supervisor.max_obstacle_age_s;  // blind when stale
  peers::FakeRobotParams robot;
  robot.duration_s = 5.5;
  std::thread person, junk;
  const CellRun r = run_cell(config, robot, 5.0, [&](cell::CellRunner& runner) {
    const std::uint16_t port = runner.tracker_port();
    person = std::thread([port] {
      peers::FakePersonParams p;
      p.to = {"127.0.0.1", port};
      p.duration_s = 2.0;
      (void)peers::run_fake_person(p);  // 2 s of "nobody in view"
      std::this_thread::sleep_for(600ms);
      p.duration_s = 2.5;
      (void)peers::run_fake_person(p);
    });
    junk = std::thread([port] {
      drivers::UdpSocket tx({"127.0.0.1", 0}), stranger({"127.0.0.2", 0});
      const sockaddr_in to = drivers::to_sockaddr({"127.0.0.1", port});
      const auto bad = bad_skeleton_datagrams();
      const auto send = [&](drivers::UdpSocket& s, const std::string& d) {
        s.send_to(reinterpret_cast<const std::uint8_t*>(d.data()), d.size(), to);
      };
      for (int i = 0; i < 19; ++i) {  // 1.9 s: one now and then
        std::this_thread::sleep_for(100ms);
        send(i % 8 == 7 ? stranger : tx, bad[static_cast<std::size_t>(i) % bad.size()]);
      }
      for (int i = 0; i < 30; ++i) {  // 0.6 s: nothing else
        std::this_thread::sleep_for(20ms);
        send(tx, bad[static_cast<std::size_t>(i) % bad.size()]);
      }
    });
    std::this_thread::sleep_for(100ms);  // the first frames arrive before the robot
  });
  person.join();
  junk.join();
  expect_no_jump(r);
  // The stop came with the loss of good frames, the recovery after they returned.
  double stale_t = -1.0, recovered_t = -1.0;
  for (const Transition& t : r.transitions) {
    if (t.reason == TransitionReason::kStaleObstacles && stale_t < 0.0) stale_t = t.t_s;
    if (t.reason == TransitionReason::kRecovered && stale_t > 0.0 && recovered_t < 0.0)
      recovered_t = t.t_s;
  }
  EXPECT_GT(stale_t, 1.9);  // not before: single bad datagrams are skipped
  EXPECT_GT(recovered_t, stale_t);
  EXPECT_GE(recovered_t - stale_t, 0.6 + 0.5 - 0.2 - 0.1);  // loss + hold - max age - slack
  ASSERT_TRUE(r.stats.tracker.has_value());
  const drivers::SkeletonReceiverCounters& c = *r.stats.tracker;
  EXPECT_GT(c.accepted, 100);
  EXPECT_GE(c.malformed, 20);
  EXPECT_GE(c.oversized, 4);
  EXPECT_GE(c.foreign, 2);
  EXPECT_GE(c.restarts, 1);  // the second stream; and each far-future dim frame
  EXPECT_GE(r.stats.person_unknown, 1);
  EXPECT_GT(r.stats.faults.stale_obstacles, 0);
}

// A hand-made controller, to send what the fake robot never would.
struct ScriptedRobot {
  drivers::UdpSocket socket;
  sockaddr_in pc;
  std::uint32_t seqno = 0;
  explicit ScriptedRobot(std::uint16_t port, const std::string& address = "127.0.0.1")
      : socket({address, 0}), pc(drivers::to_sockaddr({"127.0.0.1", port})) {}
  void send_bytes(const std::string& bytes) {
    socket.send_to(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), pc);
  }
  void send(const VecX& q_rad) {
    abb::egm::EgmRobot msg;
    msg.mutable_header()->set_seqno(seqno);
    msg.mutable_header()->set_tm(seqno * 4);
    ++seqno;
    for (int k = 0; k < q_rad.size(); ++k)
      msg.mutable_feedback()->mutable_joints()->add_joints(q_rad[k] / kDeg);
    msg.mutable_motorstate()->set_state(abb::egm::EgmMotorState::MOTORS_ON);
    msg.mutable_mcistate()->set_state(abb::egm::EgmMCIState::MCI_RUNNING);
    msg.mutable_rapidexecstate()->set_state(abb::egm::EgmRapidCtrlExecState::RAPID_RUNNING);
    send_bytes(msg.SerializeAsString());
  }
  // Lock-step: waits for the reply (up to 0.2 s); false if none came. The
  // reply's joint references (rad) into *reference if given.
  bool exchange(const VecX& q_rad, VecX* reference = nullptr) {
    send(q_rad);
    if (!socket.wait_readable(1.0)) return false;  // generous: the machine may be loaded
    return drain(reference) > 0;
  }
  // Reads every reply waiting; returns how many, the last one's joints in *reference.
  int drain(VecX* reference = nullptr) {
    std::uint8_t buf[2048];
    std::size_t size = 0;
    sockaddr_in from{};
    int n = 0;
    while (socket.receive(buf, sizeof buf, &size, &from) == drivers::UdpSocket::Receive::kOk) {
      ++n;
      abb::egm::EgmSensor reply;
      if (reference != nullptr && reply.ParseFromArray(buf, static_cast<int>(size))) {
        const auto& j = reply.planned().joints().joints();
        reference->resize(j.size());
        for (int k = 0; k < j.size(); ++k) (*reference)[k] = j[k] * kDeg;
      }
    }
    return n;
  }
};

// Attack 1: while the robot streams from 127.0.0.1:P, another process on the
// same host (127.0.0.1:Q) sends EgmRobot messages that would start a new
// session at another pose. None is parsed, used or answered; the robot's
// session is unbroken and its references never jump.
TEST(CellSecurity, AStrangerOnTheRobotsAddressCannotTakeOverTheEgmSession) {
  peers::FakeRobotParams robot;
  robot.duration_s = 3.0;
  std::thread attacker;
  std::atomic<int> answered{0}, sent{0};
  VecX spoof(6);
  spoof << 0.0, 0.0, 0.0, 0.0, 30.0 * kDeg, 0.0;
  const CellRun r = run_cell(loopback(), robot, 2.5, [&](cell::CellRunner& runner) {
    attacker = std::thread([&, port = runner.egm_port()] {
      ScriptedRobot stranger(port);  // 127.0.0.1, another port
      std::this_thread::sleep_for(1s);
      for (int i = 0; i < 200; ++i) {
        stranger.seqno = 0;  // "a new session"
        stranger.send(spoof);
        ++sent;
        std::this_thread::sleep_for(4ms);
        answered += stranger.drain();
      }
    });
  });
  attacker.join();
  expect_no_jump(r);
  EXPECT_EQ(r.stats.link.at("sessions"), 1);
  EXPECT_EQ(r.count(TransitionReason::kNewSession), 0);
  EXPECT_EQ(r.stats.link.at("other_peer"), sent.load());
  EXPECT_EQ(answered.load(), 0);
  EXPECT_EQ(r.stats.faults.tracking_error + r.stats.faults.invalid_input, 0);
}

// The cell's loop in a thread, for hand-made controllers in lock-step: the
// transitions it logs, and a stop that keeps the robot talking until run() returns.
struct LockStepCell {
  cell::CellRunner runner;
  std::atomic<bool> stop{false}, done{false};
  std::mutex m;
  std::vector<Transition> transitions;
  cell::RunStats stats;
  std::thread loop;
  explicit LockStepCell(const cell::CellConfig& config) : runner(config) {
    loop = std::thread([this] {
      cell::CellHooks hooks;
      hooks.on_transition = [this](const Transition& t) {
        const std::lock_guard<std::mutex> lock(m);
        transitions.push_back(t);
      };
      stats = runner.run(stop, hooks);
      done = true;
    });
  }
  // A test that ends early (a failed ASSERT) still stops and joins the loop:
  // it leaves once the robot is silent for robot_silence_s.
  ~LockStepCell() {
    stop = true;
    if (loop.joinable()) loop.join();
  }
  int count(TransitionReason reason) {
    const std::lock_guard<std::mutex> lock(m);
    int n = 0;
    for (const Transition& t : transitions) n += t.reason == reason;
    return n;
  }
  // SIGINT; `keep_talking` answers the loop until it has braked and returned.
  void finish(const std::function<void()>& keep_talking) {
    stop = true;
    for (int i = 0; i < 1000 && !done; ++i) keep_talking();
    loop.join();
    std::printf("%s\n", stats.to_text().c_str());
  }
};

// Once the robot's session has timed out another peer may start one: its
// first reference is its own measured joints, and since they are far from
// the last reference sent, the arm makes a protective stop (kSessionMismatch).
// The old peer is then the stranger.
TEST(CellSecurity, ANewPeerAfterTheTimeoutStartsFromItsJointsInAProtectiveStop) {
  cell::CellConfig config = loopback();
  config.egm.reply_deadline_s = 0.1;  // lock-step on a shared machine
  LockStepCell cell(config);
  cell::CellRunner& runner = cell.runner;
  ScriptedRobot first(runner.egm_port()), second(runner.egm_port());
  VecX q = start_q();
  q[0] = -170.0 * kDeg;
  VecX far = q;
  far[0] = 170.0 * kDeg;  // 340 deg away: joint 1 (200 deg/s) needs 1.7 s for that
  VecX ref;
  // 50 answered messages (a loaded machine may leave the first ones late).
  int answered = 0;
  for (int i = 0; i < 200 && answered < 50; ++i) answered += first.exchange(q) ? 1 : 0;
  ASSERT_EQ(answered, 50);
  std::this_thread::sleep_for(550ms);  // longer than session_timeout_s (0.5 s)
  second.seqno = 0;
  ASSERT_TRUE(second.exchange(far, &ref));
  ASSERT_EQ(ref.size(), 6);
  EXPECT_LT((ref - far).lpNorm<Eigen::Infinity>(), 1e-9);  // its own joints
  first.send(q);  // the old peer is now a stranger: not answered
  std::this_thread::sleep_for(20ms);
  EXPECT_EQ(first.drain(), 0);
  const VecX v_max = irb140().velocity_limits();
  VecX last = ref;
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(second.exchange(far, &ref));
    for (int k = 0; k < 6; ++k) EXPECT_LE(std::abs(ref[k] - last[k]), v_max[k] * 0.004 + 1e-9);
    last = ref;
  }
  cell.finish([&] { (void)second.exchange(far); });
  const cell::RunStats& stats = cell.stats;
  // Two sessions; a loaded machine that stalls this thread past the timeout
  // may add a third from the same peer at the same joints (no mismatch).
  EXPECT_GE(stats.link.at("sessions"), 2);
  EXPECT_EQ(stats.session_mismatch, 1);
  EXPECT_EQ(stats.faults.session_mismatch, 1);
  EXPECT_GE(stats.link.at("other_peer"), 1);
  EXPECT_EQ(cell.count(TransitionReason::kSessionMismatch), 1);
}

TEST(Cell, BadRobotInputIsRejectedCountedAndStopsTheArmWhenItPersists) {
  cell::CellConfig config = loopback();
  config.egm.reply_deadline_s = 0.1;  // lock-step: a slow machine must not make messages late
  LockStepCell cell(config);
  cell::CellRunner& runner = cell.runner;
  const auto invalid_stops = [&] { return cell.count(TransitionReason::kInvalidInput); };
  ScriptedRobot robot(runner.egm_port());
  ScriptedRobot stranger(runner.egm_port(), "127.0.0.2");
  const VecX q = start_q();
  VecX far = q;
  far[1] = 3.0;  // 172 deg: beyond joint 2's limit
  VecX nan = q;
  nan[0] = std::numeric_limits<double>::quiet_NaN();
  const auto good = [&](int count) {
    for (int i = 0; i < count; ++i) {
      (void)robot.exchange(q);
      std::this_thread::sleep_for(1ms);
    }
  };
  good(50);
  // Single bad inputs, each followed by good ones: skipped and counted, no stop.
  const std::function<void()> singles[] = {
      [&] { EXPECT_TRUE(robot.exchange(far)); },  // answered: the last reference, held
      [&] { robot.send(nan); },
      [&] { robot.send_bytes("\x0a\x05garbage"); },          // truncated protobuf
      [&] { robot.send_bytes(std::string(5000, '\x01')); },  // oversized
      [&] { stranger.send(q); },                             // not on the allowlist
  };
  for (const auto& bad : singles) {
    bad();
    good(10);
  }
  std::this_thread::sleep_for(100ms);  // the log writer hands the transitions over
  EXPECT_EQ(invalid_stops(), 0);
  // Persistent: out of range in a row.
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(robot.exchange(far));
  good(50);
  cell.finish([&] { good(1); });
  const cell::RunStats& stats = cell.stats;
  EXPECT_EQ(stats.robot_rejected, 6);
  EXPECT_EQ(stats.link.at("malformed"), 2);  // the NaN message and the truncated one
  EXPECT_EQ(stats.link.at("oversized"), 1);
  EXPECT_EQ(stats.link.at("foreign"), 1);
  EXPECT_GE(stats.faults.invalid_input, 1);
  EXPECT_EQ(invalid_stops(), 1);
}

// The fake F/T sensor on loopback, and the cell configured for it.
peers::FakeFtParams quiet_sensor(double duration_s) {
  peers::FakeFtParams ft;
  ft.bind = {"127.0.0.1", 0};
  ft.duration_s = duration_s;
  ft.offset << 3.0, -2.0, 5.0, 0.1, 0.2, -0.1;
  return ft;
}
void use_sensor(cell::CellConfig& config, std::uint16_t port) {
  config.force.emplace();
  config.force->netft.sensor = {"127.0.0.1", port};
  config.force->netft.bind = {"127.0.0.1", 0};
  config.force->max_force_n = 580.0;
  config.force->max_torque_nm = 50.0;
}

// Who guides, in a cell: when a push appears, the person whose tracked hand
// is at the tool. A push with the hand there guides for that person; the
// same push after they stepped away finds no hand near the tool, and is
// counted as a push by someone unknown.
TEST(CellForce, APushGuidesForThePersonWhoseHandIsAtTheTool) {
  cell::CellConfig config = loopback_with_tracker();
  config.task.waypoints.resize(1);  // the arm stays where it starts
  config.task.waypoints[0].q = start_q();
  config.task.waypoints[0].dwell_s = 1e6;
  config.supervisor.max_obstacle_age_s = 0.5;
  peers::FakeFtParams ft = quiet_sensor(4.0);
  // Two pushes (sensor frame, 40 N): with the hand at the tool, then without.
  ft.pushes = {{1.2, 1.6, drivers::Wrench::Zero()}, {2.8, 3.2, drivers::Wrench::Zero()}};
  for (peers::FtPush& p : ft.pushes) p.wrench[0] = 40.0;
  peers::FakeFtSensor sensor_peer(ft);
  use_sensor(config, sensor_peer.port());
  RobotData data(irb140());
  forward_kinematics(irb140(), data, start_q());
  const Vec3 tool = tool_pose(irb140(), data).translation();
  std::thread sensor([&] { (void)sensor_peer.run(); });
  peers::FakeRobotParams robot;
  robot.duration_s = 4.0;
  std::thread tracker;
  const auto t0 = std::chrono::steady_clock::now();
  const CellRun r = run_cell(config, robot, 3.7, [&](cell::CellRunner& runner) {
    const std::uint16_t port = runner.tracker_port();
    tracker = std::thread([port, tool, t0] {
      drivers::UdpSocket tx({"127.0.0.1", 0});
      const sockaddr_in to = drivers::to_sockaddr({"127.0.0.1", port});
      const SkeletonLayout nite = SkeletonLayout::nite15();
      for (int k = 0; k < 115; ++k) {  // 3.8 s at 30 Hz
        const double t =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        // The person's right hand at the tool until 2.2 s, then 2 m away.
        Skeleton s = standing(3, t < 2.2 ? tool.x() + 0.3 : 2.5, tool.y() + 0.25, 0.9);
        if (t < 2.2) s.position[static_cast<std::size_t>(nite.index("right_hand"))] = tool;
        const TrackerFrame f{t, k, true, {s}};
        const std::string d = io::tracker_frame_json(f, nite);
        tx.send_to(reinterpret_cast<const std::uint8_t*>(d.data()), d.size(), to);
        std::this_thread::sleep_for(std::chrono::duration<double>(1.0 / 30.0));
      }
    });
  });
  tracker.join();
  sensor.join();
  expect_no_jump(r);
  ASSERT_TRUE(r.stats.tracker.has_value());
  EXPECT_GT(r.stats.max_external_force_n, 30.0);  // both pushes reached the supervisor
  EXPECT_EQ(r.stats.unknown_pushes, 1);           // the second: nobody's hand at the tool
}

TEST(Cell, ForceSensorFaultsAreCountedAndItsSilenceStopsTheArm) {
  cell::CellConfig config = loopback();
  peers::FakeFtParams ft = quiet_sensor(2.5);  // then the sensor falls silent
  ft.out_of_range = 0.05;
  ft.status_error = 0.05;
  ft.truncate = 0.05;
  peers::FakeFtSensor sensor_peer(ft);  // binds first: the cell needs its port
  use_sensor(config, sensor_peer.port());
  config.force->max_force_n = 500.0;
  peers::FakeFtReport sent;
  std::thread sensor([&] { sent = sensor_peer.run(); });
  std::this_thread::sleep_for(50ms);
  peers::FakeRobotParams robot;
  robot.duration_s = 4.0;
  const CellRun r = run_cell(config, robot, 3.5);
  sensor.join();
  expect_no_jump(r);
  ASSERT_TRUE(r.stats.force.has_value());
  // What was done with the records the sensor sent (all before the stop),
  // however many a loaded machine let it send.
  EXPECT_GT(r.stats.force->records, 0);
  EXPECT_LE(r.stats.force->records + r.stats.force->status_errors, sent.records_sent);
  EXPECT_GT(r.stats.force->status_errors, 0);
  EXPECT_GT(r.stats.force->malformed, 0);
  EXPECT_GT(r.stats.force_out_of_range, 0);
  // The silence after 2.5 s is a stale force, told apart from invalid input.
  EXPECT_GT(r.stats.faults.stale_force, 0);
  double first_stale = -1.0;
  for (const Transition& t : r.transitions) {
    EXPECT_NE(t.reason, TransitionReason::kInvalidInput);
    if (t.reason == TransitionReason::kStaleForce && first_stale < 0.0) first_stale = t.t_s;
  }
  EXPECT_GT(first_stale, 2.0);  // not before the sensor fell silent: single faults are skipped
}

// Attack 2: another process on the sensor's host sends 1000 records of
// Fz = 500 N (inside the rated range) with higher counters. They are foreign:
// no force reaches the supervisor, the sensor's own records stay in order.
TEST(CellSecurity, AStrangerOnTheSensorsAddressCannotPushTheArm) {
  cell::CellConfig config = loopback();
  peers::FakeFtSensor sensor_peer(quiet_sensor(4.0));
  use_sensor(config, sensor_peer.port());
  peers::FakeFtReport sent;
  std::thread sensor([&] { sent = sensor_peer.run(); }), attacker;
  peers::FakeRobotParams robot;
  robot.duration_s = 3.5;
  const CellRun r = run_cell(config, robot, 3.0, [&](cell::CellRunner& runner) {
    attacker = std::thread([port = runner.force_port()] {
      drivers::UdpSocket stranger({"127.0.0.1", 0});
      const sockaddr_in to = drivers::to_sockaddr({"127.0.0.1", port});
      std::this_thread::sleep_for(1s);
      for (std::uint32_t k = 0; k < 1000; ++k) {
        std::uint8_t rec[drivers::kRdtRecordSize] = {};
        const std::uint32_t seq = 1000000 + k;
        const std::int32_t fz = 500 * 1000000;  // 500 N at 1e6 counts/N
        for (int b = 0; b < 4; ++b) {
          rec[b] = static_cast<std::uint8_t>(seq >> (24 - 8 * b));
          rec[20 + b] = static_cast<std::uint8_t>(static_cast<std::uint32_t>(fz) >> (24 - 8 * b));
        }
        stranger.send_to(rec, sizeof rec, to);
        std::this_thread::sleep_for(1ms);
      }
    });
  });
  attacker.join();
  sensor.join();
  expect_no_jump(r);
  ASSERT_TRUE(r.stats.force.has_value());
  EXPECT_EQ(r.stats.force->foreign, 1000);
  EXPECT_EQ(r.stats.force->reordered, 0);
  EXPECT_GT(r.stats.force->records, 0);
  EXPECT_LE(r.stats.force->records, sent.records_sent);  // none of the stranger's
  EXPECT_LT(r.stats.max_external_force_n, 1.0);          // the quiet sensor's noise-free zero
  EXPECT_EQ(r.stats.faults.invalid_input + r.stats.faults.stale_force, 0);
}

// A sensor that is not yet listening when the run starts, then reboots:
// the start request is repeated, the arm is held until the first readings,
// the reboot is a protective stop for a stale force (not "invalid input"),
// and the arm recovers once the sensor streams again from a new counter.
TEST(CellForce, ASensorLateAtStartAndRebootedIsAskedAgainAndRecovered) {
  cell::CellConfig config = loopback();
  peers::FakeFtParams ft = quiet_sensor(5.0);
  ft.listen_after_s = 0.6;
  ft.reboot_at_s = 2.0;
  ft.reboot_s = 0.5;
  peers::FakeFtSensor sensor_peer(ft);
  use_sensor(config, sensor_peer.port());
  std::thread sensor([&] { (void)sensor_peer.run(); });
  peers::FakeRobotParams robot;
  robot.duration_s = 5.0;
  const CellRun r = run_cell(config, robot, 4.5);
  sensor.join();
  expect_no_jump(r);
  ASSERT_TRUE(r.stats.force.has_value());
  EXPECT_GE(r.stats.force->start_requests,
            3);  // the first, and repeats at start and after the reboot
  EXPECT_EQ(r.stats.force->restarts, 1);
  EXPECT_GT(r.stats.hold_replies, 0);  // held while the sensor was not listening
  EXPECT_GT(r.stats.faults.stale_force, 0);
  EXPECT_EQ(r.stats.faults.invalid_input, 0);
  double stale_t = -1.0, recovered_t = -1.0;
  for (const Transition& t : r.transitions) {
    if (t.reason == TransitionReason::kStaleForce && stale_t < 0.0) stale_t = t.t_s;
    if (t.reason == TransitionReason::kRecovered && stale_t > 0.0) recovered_t = t.t_s;
  }
  EXPECT_GT(stale_t, 0.0);
  EXPECT_GT(recovered_t, stale_t);
  EXPECT_EQ(r.stats.final_state, SupervisorState::kProtectiveStop);  // the final SIGINT
  EXPECT_GT(r.stats.cycles_completed + r.stats.cycles, 0);
}

// While the robot is not ready the sensor is still read: its kernel queue
// never fills, and the first reading afterwards is fresh (no stale force).
TEST(CellForce, TheSensorIsReadWhileTheRobotIsNotReady) {
  cell::CellConfig config = loopback();
  peers::FakeFtSensor sensor_peer(quiet_sensor(3.5));
  use_sensor(config, sensor_peer.port());
  std::thread sensor([&] { (void)sensor_peer.run(); });
  peers::FakeRobotParams robot;
  robot.duration_s = 3.5;
  robot.not_ready_from_s = 1.0;
  robot.not_ready_s = 1.0;
  const CellRun r = run_cell(config, robot, 3.0);
  sensor.join();
  expect_no_jump(r);
  EXPECT_GT(r.stats.not_ready, 0);
  ASSERT_TRUE(r.stats.force.has_value());
  // Read all along: a full kernel queue would drop records, gaps in their
  // counter (skipping the not-ready second would lose about a third), however
  // many a loaded machine let the sensor send.
  const auto& f = *r.stats.force;
  EXPECT_GT(f.records, 0);
  EXPECT_LT(static_cast<double>(f.lost), 0.15 * static_cast<double>(f.records + f.lost));
  EXPECT_EQ(r.stats.faults.stale_force + r.stats.faults.invalid_input, 0);
}

// A standing person whose right hand is at p (m): the nite15 skeleton.
Skeleton person_at(const Vec3& p) {
  const SkeletonLayout layout = SkeletonLayout::nite15();
  Skeleton s = Skeleton::for_layout(layout);
  const Vec3 base(p.x() + 0.4, p.y() + 0.2, 0.0);
  const auto put = [&](const char* joint, const Vec3& at) {
    const auto i = static_cast<std::size_t>(layout.index(joint));
    s.position[i] = at;
    s.confidence[i] = 1.0;
  };
  put("head", base + Vec3(0, 0, 1.7));
  put("neck", base + Vec3(0, 0, 1.5));
  put("torso", base + Vec3(0, 0, 1.2));
  put("left_shoulder", base + Vec3(0, 0.2, 1.45));
  put("right_shoulder", base + Vec3(0, -0.2, 1.45));
  put("left_elbow", base + Vec3(0, 0.25, 1.15));
  put("right_elbow", Vec3(0.5 * (base + Vec3(0, -0.2, 1.45)) + 0.5 * p));
  put("left_hand", base + Vec3(0, 0.25, 0.9));
  put("right_hand", p);
  put("left_hip", base + Vec3(0, 0.15, 0.95));
  put("right_hip", base + Vec3(0, -0.15, 0.95));
  put("left_knee", base + Vec3(0, 0.15, 0.5));
  put("right_knee", base + Vec3(0, -0.15, 0.5));
  put("left_foot", base + Vec3(0, 0.15, 0.05));
  put("right_foot", base + Vec3(0, -0.15, 0.05));
  return s;
}

// Runs the cell with a tracker allowed from one peer only (the fake person's
// port), the real person's frames from it, and a stranger on 127.0.0.1 that
// sends `stranger_frame` (newest of all) from 1 s on for 1.5 s.
CellRun run_with_stranger_tracker(const Skeleton* real_person, const Skeleton& stranger_frame,
                                  long* stranger_sent, long* person_sent = nullptr) {
  std::uint16_t person_port = 0;
  {
    const drivers::UdpSocket probe({"127.0.0.1", 0});
    person_port = probe.port();
  }
  cell::CellConfig config = loopback();
  config.tracker.emplace();
  config.tracker->bind = {"127.0.0.1", 0};
  config.tracker->allowed = {"127.0.0.1:" + std::to_string(person_port)};
  config.tracker->layout = SkeletonLayout::nite15();
  config.tracker->joints = PrimitiveJoints::nite15();
  peers::FakeRobotParams robot;
  robot.duration_s = 4.0;
  std::thread person, stranger;
  std::atomic<long> sent{0}, frames{0};
  const CellRun r = run_cell(config, robot, 3.5, [&](cell::CellRunner& runner) {
    const std::uint16_t port = runner.tracker_port();
    person = std::thread([port, person_port, real_person, &frames] {
      peers::FakePersonParams p;
      p.to = {"127.0.0.1", port};
      p.bind = {"127.0.0.1", person_port};
      p.duration_s = 3.8;
      if (real_person != nullptr) {
        for (int k = 0; k < 30; ++k) {
          TrackerFrame f{k / 30.0, k, false, {*real_person}};
          f.bodies.front().t_s = f.t_s;
          f.bodies.front().frame = k;
          p.frames.push_back(f);
        }
        p.loop = true;
      }
      frames = peers::run_fake_person(p).frames_sent;
    });
    stranger = std::thread([port, &stranger_frame, &sent] {
      drivers::UdpSocket tx({"127.0.0.1", 0});
      const sockaddr_in to = drivers::to_sockaddr({"127.0.0.1", port});
      std::this_thread::sleep_for(1s);
      for (int k = 0; k < 150; ++k) {
        Skeleton f = stranger_frame;
        f.t_s = 1e6 + k;  // newer than anything the tracker sent
        f.frame = 1000000 + k;
        const std::string text = io::skeleton_json(f, SkeletonLayout::nite15());
        if (tx.send_to(reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), to)) ++sent;
        std::this_thread::sleep_for(10ms);
      }
    });
    std::this_thread::sleep_for(100ms);  // the first frames arrive before the robot
  });
  person.join();
  stranger.join();
  *stranger_sent = sent.load();
  if (person_sent != nullptr) *person_sent = frames.load();
  return r;
}

// Attack 3a: the tracker sees a person at the arm (the task suspends); a
// stranger's "nobody in view" frames would make DF 0. They change nothing.
TEST(CellSecurity, AStrangerOnTheTrackersAddressCannotHideAPerson) {
  const Skeleton near = person_at(Vec3(0.55, 0.0, 0.75));
  Skeleton nobody = Skeleton::for_layout(SkeletonLayout::nite15());
  nobody.person = -1;
  long sent = 0;
  const CellRun r = run_with_stranger_tracker(&near, nobody, &sent);
  expect_no_jump(r);
  EXPECT_GE(r.count(TransitionReason::kFieldAboveSup), 1);  // the real person suspends the task
  EXPECT_EQ(r.count(TransitionReason::kFieldBelowInf), 0);  // and nobody hides them
  ASSERT_TRUE(r.stats.tracker.has_value());
  EXPECT_EQ(r.stats.tracker->foreign, sent);
  EXPECT_EQ(r.stats.tracker->restarts, 0);
}

// Attack 3b: nobody is in the cell; a stranger's frames of a person at the
// arm would suspend it. They change nothing.
TEST(CellSecurity, AStrangerOnTheTrackersAddressCannotStopTheArm) {
  const Skeleton near = person_at(Vec3(0.55, 0.0, 0.75));
  long sent = 0, person_sent = 0;
  const CellRun r = run_with_stranger_tracker(nullptr, near, &sent, &person_sent);
  expect_no_jump(r);
  EXPECT_EQ(r.count(TransitionReason::kFieldAboveSup), 0);
  EXPECT_EQ(r.stats.faults.stale_obstacles, 0);
  ASSERT_TRUE(r.stats.tracker.has_value());
  EXPECT_EQ(r.stats.tracker->foreign, sent);
  // The real tracker's frames (3.8 s of them, the cell stops at 3.5 s) go on
  // being accepted, however many a loaded machine let it send.
  EXPECT_GT(r.stats.tracker->accepted, person_sent / 2);
}

// Edits of the shipped cells/fake_cell.yaml, loaded as a cell.
const testing::ConfigEdits kCellEdits{
    DANGERFIELD_SOURCE_DIR "/cells/fake_cell.yaml", "dangerfield_bad_cell.yaml",
    [](const std::string& path) { (void)cell::load_cell_config(path); }};

TEST(CellConfig, TheShippedCellLoads) {
  const cell::CellConfig c = cell::load_cell_config(DANGERFIELD_SOURCE_DIR "/cells/fake_cell.yaml");
  EXPECT_EQ(c.egm.server.bind.port, 6511);
  ASSERT_TRUE(c.force && c.tracker);
  EXPECT_EQ(c.force->max_force_n, 580.0);
  EXPECT_EQ(c.tracker->layout.name, "nite15");
  EXPECT_EQ(c.task.waypoints.size(), 6u);
  EXPECT_EQ(c.realtime.fifo_priority, 80);
  EXPECT_EQ(c.statics.names,
            (std::vector<std::string>{"storage_station", "loading_table", "machine"}));
  EXPECT_EQ(c.generator.max_static_obstacles, 3);
}

// Without bind keys every device listens on loopback only.
TEST(CellConfig, DefaultBindsAreLoopback) {
  EXPECT_EQ(cell::TrackerConfig{}.bind.address, "127.0.0.1");
  EXPECT_EQ(drivers::NetFtParams{}.bind.address, "127.0.0.1");
  EXPECT_EQ(drivers::EgmServerParams{}.bind.address, "127.0.0.1");
  const std::string text = testing::read_file(DANGERFIELD_TEST_DATA "/cells/loopback.yaml") +
                           "netft: {sensor: 127.0.0.1:49152, max_force_n: 580, max_torque_nm: 20}\n"
                           "tracker: {allowed: [127.0.0.1:5006]}\n";
  const cell::CellConfig c =
      cell::parse_cell_config(text, DANGERFIELD_TEST_DATA "/cells/loopback_defaults.yaml");
  ASSERT_TRUE(c.force && c.tracker);
  EXPECT_EQ(c.force->netft.bind.address, "127.0.0.1");
  EXPECT_EQ(c.tracker->bind.address, "127.0.0.1");
  EXPECT_EQ(c.tracker->bind.port, 5005);
}

TEST(CellConfig, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(kCellEdits.error_of("period_s: 0.004", "period_s: 0.004"), "no error");
  // A pose first, with nothing before it to take the branch from.
  kCellEdits.expect(
      "{name: lift_at_place, q_deg: [70, 20, -10, 0, 70, 0]",
      "{name: lift_at_place, position: [0.5, 0.2, 0.6], rpy_deg: [0, 180, 0]",
      "task.waypoints[0]: a pose with no joint configuration before it (no earlier "
      "waypoint, no start_q_deg): expected its branch named in full (branch: {shoulder: "
      "back|front, elbow: up|down, wrist: noflip|flip}), or q_deg");
  const auto expect = [](const std::string& from, const std::string& to, const std::string& what) {
    kCellEdits.expect(from, to, what);
  };
  expect("  bind: 127.0.0.1:6511", "  bind: 127.0.0.1",
         ":11: egm.bind: '127.0.0.1': expected ADDRESS:PORT");
  expect("  allowed: [127.0.0.1:6510]", "  allowed: [10.0.0.300]",
         "egm.allowed: '10.0.0.300': expected ADDRESS or ADDRESS:PORT");
  expect("  allowed: [127.0.0.1:6510]", "  allowed: [127.0.0.1:0]",
         "egm.allowed: '127.0.0.1:0': expected ADDRESS or ADDRESS:PORT with a port 1-65535");
  expect(
      "  allowed: [127.0.0.1:6510]   # fake-robot's default --bind; a real controller: its "
      "ADDRESS:PORT\n",
      "", "egm.allowed: required key is missing");
  expect("force_layout: ignore", "force_layout: newest",
         "egm.force_layout: expected ignore, current or legacy, got 'newest'");
  expect("  max_force_n: 580", "", "netft.max_force_n: required key is missing");
  expect("  max_torque_nm: 20", "  max_torque_nm: -20",
         "netft.max_torque_nm: expected a finite value > 0");
  expect("  layout: nite15", "  layout: coco17", "layout");
  expect("  latency_s: 0.05", "  latency_s: 0.05\n  colour: red", "tracker.colour: unknown key");
  expect("fifo_priority: 80", "fifo_priority: 120",
         "realtime.fifo_priority: expected 0 (normal scheduling) or a SCHED_FIFO priority 1-99");
  expect("  df_inf: 30.0", "  df_inf: 42.0", "supervisor.df_sup: expected a finite value > df_inf");
  expect("egm:", "egmm:", "egm: required: the robot's protocol section, one of egm");
  expect("  reply_deadline_s: 0.002", "  reply_deadline_s: 0",
         "egm.reply_deadline_s: expected a finite value > 0");
}

}  // namespace
// The robot's protocol comes from its section: EGM's opens an EgmLink and
// its checks are the loop's; a cell without one says which it expected.
TEST(CellConfig, TheProtocolsSectionChoosesTheLinkAndItsChecks) {
  const std::string text = testing::read_file(DANGERFIELD_TEST_DATA "/cells/loopback.yaml");
  const cell::CellConfig c = cell::parse_cell_config(text, DANGERFIELD_TEST_DATA "/cells/x.yaml");
  EXPECT_EQ(c.protocol, cell::RobotProtocol::kEgm);
  EXPECT_STREQ(cell::to_string(c.protocol), "egm");
  EXPECT_EQ(&cell::robot_checks(c), static_cast<const cell::RobotChecks*>(&c.egm));
  EXPECT_EQ(cell::robot_checks(c).reply_deadline_s, 0.003);
  const std::unique_ptr<cell::RobotLink> link = cell::open_robot_link(c);
  ASSERT_NE(dynamic_cast<cell::EgmLink*>(link.get()), nullptr);
  EXPECT_NE(link->port(), 0);  // bound on loopback, port 0: the kernel's choice

  std::string no_egm = text;
  no_egm.replace(no_egm.find("egm:"), 4, "xgm:");
  try {
    (void)cell::parse_cell_config(no_egm, "cell.yaml");
    FAIL() << "a cell without a robot protocol loaded";
  } catch (const Error& e) {
    EXPECT_EQ(e.key(), "egm") << e.what();
  }
}

// RunStats keeps the link's counters as it reports them: run_stats.json's
// object of its protocol, the text table's row, and a clear error for a
// counter the link does not have.
TEST(CellStats, TheLinksCountersAreItsObjectAndRow) {
  cell::RunStats stats;
  stats.link = {"egm", {{"datagrams", 12}, {"lost", 2}}, 2, ""};
  stats.robot_rejected = 1;
  const nlohmann::json j = nlohmann::json::parse(stats.to_json());
  EXPECT_EQ(j.at("egm").at("datagrams"), 12);
  EXPECT_EQ(j.at("egm").at("lost"), 2);
  EXPECT_EQ(j.at("egm").at("rejected"), 1);
  EXPECT_NE(stats.to_text().find("  egm: datagrams 12, lost 2\n"), std::string::npos)
      << stats.to_text();
  EXPECT_NE(stats.to_text().find("by the egm link 2"), std::string::npos);
  EXPECT_EQ(stats.link.at("lost"), 2);
  try {
    (void)stats.link.at("superseded");
    FAIL() << "a counter the link does not have";
  } catch (const std::out_of_range& e) {
    EXPECT_STREQ(e.what(), "the egm link reports no counter 'superseded'");
  }
}

// A cell runs any controller of docs/ssm.md: `controller:` and its sections
// are read as in scenarios.
TEST(CellConfig, ReadsTheControllerAndItsSsmTerms) {
  const std::string text = testing::read_file(DANGERFIELD_TEST_DATA "/cells/loopback.yaml") +
                           "controller: danger_field+ssm\nssm: {stop_delay_s: 0.02}\n";
  const cell::CellConfig c = cell::parse_cell_config(text, DANGERFIELD_TEST_DATA "/cells/x.yaml");
  EXPECT_EQ(c.supervisor.controller, Controller::kDangerFieldSsm);
  EXPECT_EQ(c.generator.ssm.stop_delay_s, 0.02);
  try {
    (void)cell::parse_cell_config(
        testing::read_file(DANGERFIELD_TEST_DATA "/cells/loopback.yaml") + "controller: fast\n",
        "cell.yaml");
    FAIL() << "an unknown controller loaded";
  } catch (const Error& e) {
    EXPECT_EQ(e.key(), "controller") << e.what();
  }
}

}  // namespace dangerfield
