// The robot as the cell loop sees it, whatever its protocol: a measured
// state with its time, a joint reference in reply, session and readiness
// events (libfranka's RobotControl pattern). EgmLink is ABB's EGM; another
// protocol adds its own link, its fake and its cell file keys, and the loop
// (cell_runner.cpp) does not change.
#pragma once

#include <array>
#include <cstdint>

#include "dangerfield/drivers/egm_server.hpp"
#include "dangerfield/drivers/rtde.hpp"
#include "dangerfield/robot_model.hpp"

namespace dangerfield::cell {

struct RunStats;

/// The most joints a link reports.
constexpr int kMaxLinkJoints = drivers::kEgmMaxJoints;

/// One message of the robot: its measured joints and whether it may move.
struct RobotState {
  std::uint32_t seqno = 0;  ///< The robot's own count, one per period: spacing of messages.
  double age_s = 0.0;       ///< How long it waited before the loop read it (s).
  int joints = 0;           ///< Joints measured (the model's dof when all is well).
  std::array<double, kMaxLinkJoints> q_rad{};
  bool may_move = false;     ///< The robot follows references (motors on, program running).
  bool new_session = false;  ///< A new session: references restart from the measured joints.
  /// The robot's own safety system stopped it (a protective or safeguard
  /// stop, an emergency stop): the loop makes a protective stop of its own
  /// (TransitionReason::kRobotStop) when it begins.
  bool robot_stop = false;
  /// The robot's share of its speed (UR's speed slider), (0, 1]: the
  /// generator's velocity limits are scaled by it.
  double speed_scaling = 1.0;
};

/// The robot's side of the loop. receive() and reply() are real-time safe.
class RobotLink {
 public:
  virtual ~RobotLink() = default;
  /// Waits up to timeout_s for the newest message to act on; `now_s` is the
  /// loop's monotonic clock. False when none came.
  virtual bool receive(RobotState& out, double timeout_s, double now_s) noexcept = 0;
  /// Answers the message last received with joint references (rad).
  virtual bool reply(const Eigen::Ref<const VecX>& q_rad) noexcept = 0;
  /// Datagrams of the robot's address that were not messages (malformed), so
  /// far: in a row with rejected states they make a protective stop.
  virtual long malformed() const noexcept = 0;
  /// Where the link listens (0: nowhere).
  virtual std::uint16_t port() const noexcept = 0;
  /// Adds the protocol's counters to `stats` (its share of missed_cycles too).
  virtual void report(RunStats& stats) const = 0;
};

/// ABB Externally Guided Motion: the controller sends, the PC answers each
/// message (drivers/egm_server.hpp has the session rules).
class EgmLink final : public RobotLink {
 public:
  /// Setup: binds the socket (throws naming the address).
  explicit EgmLink(const drivers::EgmServerParams& params) : server_(params) {}
  bool receive(RobotState& out, double timeout_s, double now_s) noexcept override;
  bool reply(const Eigen::Ref<const VecX>& q_rad) noexcept override {
    return server_.reply(q_rad, incoming_.state.tm_ms);
  }
  long malformed() const noexcept override { return server_.counters().malformed; }
  std::uint16_t port() const noexcept override { return server_.port(); }
  void report(RunStats& stats) const override;

 private:
  drivers::EgmServer server_;
  drivers::EgmServer::Incoming incoming_;
};

struct RtdeConfig;

/// How long a stamped message waited beyond its fastest delivery (s): its
/// clock offset (our time at reading less the sender's stamp) less the least
/// offset of the last one to two windows, so that the clocks' drift and a
/// changed route are followed within two windows. Real-time safe.
class DeliveryAge {
 public:
  explicit DeliveryAge(double window_s = 1.0) noexcept : window_s_(window_s) {}
  double operator()(double now_s, double stamp_s) noexcept;
  void reset() noexcept { started_ = false; }

 private:
  double window_s_;
  bool started_ = false;
  double window_start_s_ = 0.0, window_min_s_ = 0.0, previous_min_s_ = 0.0;
};

/// Universal Robots' RTDE: the PC connects to the controller, sends the
/// servo program to the script port and writes joint targets and a
/// keep-alive into input registers, one per state received (docs/drivers.md).
class RtdeLink final : public RobotLink {
 public:
  /// Setup: connects once; throws naming what the controller refused (a
  /// recipe, registers in use). A controller not yet up is retried in receive().
  RtdeLink(const RtdeConfig& config, double period_s);
  bool receive(RobotState& out, double timeout_s, double now_s) noexcept override;
  bool reply(const Eigen::Ref<const VecX>& q_rad) noexcept override;
  long malformed() const noexcept override { return client_.counters().malformed; }
  std::uint16_t port() const noexcept override { return 0; }  // it connects out
  void report(RunStats& stats) const override;

 private:
  drivers::RtdeClient client_;
  double period_s_, reconnect_s_, script_resend_s_;
  double next_attempt_s_ = 0.0, next_script_s_ = 0.0;
  DeliveryAge age_;
  bool session_pending_ = false, acting_ = false, was_stopped_ = false;
  std::int32_t keepalive_ = 0;
  drivers::rtde::State state_;
  long robot_stops_ = 0, not_ready_ = 0, speed_scaled_ = 0, reconnects_ = 0;
};

}  // namespace dangerfield::cell
