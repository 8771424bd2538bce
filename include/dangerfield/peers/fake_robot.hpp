// A simulated IRC5 for testing the EGM side without hardware: every period it
// sends EgmRobot with the joints of a simulated arm (delay and lag, its own
// limits) and integrates the references it gets back. It can lose, corrupt,
// duplicate and reorder its messages and fall silent in bursts, and it reports
// what it saw of the references (jumps, limits, malformed replies).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "dangerfield/drivers/udp.hpp"
#include "dangerfield/sim/simulator.hpp"

namespace dangerfield::peers {

struct FakeRobotParams {
  /// The faulty link of docs/drivers.md's table: 30 % loss, 5 % duplicates, 5 %
  /// reordered, 2 % corrupted, 50 ms of silence every second.
  static FakeRobotParams faulty_link();

  drivers::UdpEndpoint pc{"127.0.0.1", 6511};  ///< Where the EGM server listens.
  drivers::UdpEndpoint bind{"127.0.0.1", 0};
  double period_s = 0.004;
  double duration_s = 10.0;
  sim::ArmParams arm;
  VecX q0;                       ///< Start joints (rad); empty: all zero.
  double loss = 0.0;             ///< Probability that a message is not sent.
  double duplicate = 0.0;        ///< ... sent twice.
  double reorder = 0.0;          ///< ... held back and sent after the next one.
  double corrupt = 0.0;          ///< ... sent with random bytes changed.
  double silence_every_s = 0.0;  ///< A burst of silence every this many seconds (0: never).
  double silence_s = 0.0;        ///< Its length.
  double delay = 0.0;            ///< Probability that a message is delayed by delay_s.
  double delay_s = 0.0;
  /// Motors off (the arm holds, whatever the references) from this time for
  /// not_ready_s; negative: never.
  double not_ready_from_s = -1.0;
  double not_ready_s = 0.0;
  std::uint64_t seed = 1;
};

struct FakeRobotReport {
  long packets_sent = 0;
  long replies_received = 0;
  long malformed_replies = 0;
  long limit_violations = 0;  ///< References outside the joint position limits.
  double max_step_rad = 0.0;  ///< Largest change of a joint reference between consecutive replies.
  /// Largest |dq_ref| / (v_max dt) over the references the arm follows (motors
  /// on; the first after motors off from the arm's joints); <= 1 means no jump.
  double max_speed_ratio = 0.0;
  /// Largest time from sending a message to receiving the reply that echoes
  /// its tm: no stale reference arrives later than this (s).
  double max_reply_latency_s = 0.0;
  long moved_while_not_ready = 0;  ///< Replies, motors off, that differ from the joints sent.
  VecX final_q;                    ///< The arm's joints at the end (rad).
  std::string to_json() const;
};

/// Runs in real time (sleeps to the period) for duration_s, or until *stop.
/// Setup errors (socket, address) throw.
FakeRobotReport run_fake_robot(const RobotModel& model, const FakeRobotParams& params,
                               const std::atomic<bool>* stop = nullptr);

}  // namespace dangerfield::peers
