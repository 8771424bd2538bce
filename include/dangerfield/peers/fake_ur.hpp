// A simulated Universal Robots e-Series controller for testing the RTDE side
// without hardware (`dangerfield fake-ur`): an RTDE server (negotiation,
// recipes, data at the requested rate on the 500 Hz controller clock) and a
// script-port listener that runs dangerfield's servo program as the real
// controller would (cells/urscript/dangerfield_servo.script: servoj on the
// registers while the keep-alive changes, stopj when it does not), with a
// servo lag model and its faults: a dropped TCP link, stalls, garbage, a
// protective stop, the speed slider, registers held by another client.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "dangerfield/drivers/tcp.hpp"
#include "dangerfield/sim/simulator.hpp"

namespace dangerfield::peers {

struct FakeUrParams {
  drivers::UdpEndpoint rtde{"127.0.0.1", 30004};
  drivers::UdpEndpoint script{"127.0.0.1", 30002};
  double duration_s = 10.0;
  sim::ArmParams arm{0.004, 12.0, 0.9};  ///< servoj's lag: ~4 ms and a fast follower.
  VecX q0;                               ///< Start joints (rad); empty: all zero.
  /// A protective stop at this time (s; negative: never) for protective_stop_s:
  /// safety_mode 3, the arm stopped, the program ended (sent again to resume).
  double protective_stop_at_s = -1.0;
  double protective_stop_s = 1.0;
  double speed_scaling = 1.0;  ///< The slider after speed_scaling_at_s.
  double speed_scaling_at_s = 0.0;
  double drop_at_s = -1.0;   ///< Close the RTDE connection at this time.
  double stall_at_s = -1.0;  ///< Send nothing for stall_s from this time.
  double stall_s = 0.0;
  double garbage_at_s = -1.0;       ///< Send a broken header at this time.
  int registers_in_use_below = 24;  ///< Input registers below this are a fieldbus's (IN_USE).
};

struct FakeUrReport {
  long connections = 0;
  long states_sent = 0;
  long inputs_received = 0;
  long malformed_inputs = 0;
  long scripts_received = 0;
  long keepalive_stops = 0;  ///< The program stopped the arm: the keep-alive stalled.
  long protective_stops = 0;
  long limit_violations = 0;     ///< Targets outside the joint limits.
  double max_speed_ratio = 0.0;  ///< Largest |dq_target| / (v_max dt) the servo followed.
  long moved_while_stopped = 0;  ///< Ticks the arm moved while stopped (protective, no program).
  /// Ticks that ended more than a tick behind the controller clock (a loaded
  /// machine: its states then arrive late at the PC), and the most behind (s).
  long ticks_behind = 0;
  double max_behind_s = 0.0;
  VecX final_q;
  std::string to_json() const;
};

/// The controller: listens at construction (setup errors throw naming the
/// port; port 0 takes a free one), runs on run().
class FakeUrController {
 public:
  FakeUrController(const RobotModel& model, const FakeUrParams& params);
  ~FakeUrController();
  std::uint16_t rtde_port() const noexcept;
  std::uint16_t script_port() const noexcept;
  /// Runs in real time on the 2 ms controller clock for duration_s, or until *stop.
  FakeUrReport run(const std::atomic<bool>* stop = nullptr);

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

/// FakeUrController(model, params).run(stop).
FakeUrReport run_fake_ur(const RobotModel& model, const FakeUrParams& params,
                         const std::atomic<bool>* stop = nullptr);

}  // namespace dangerfield::peers
