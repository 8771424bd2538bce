// The rules of an EGM session on the PC side (docs/design.md sec. 7), apart from
// the socket: which EgmRobot messages start a session, continue it, or are
// duplicates or out of order; the reply sequence numbers; the counters.
#pragma once

#include <cstdint>

#include "dangerfield/drivers/egm.hpp"

namespace dangerfield::drivers {

struct EgmSessionParams {
  /// Silence longer than this ends the session: the next message starts a
  /// new one from the measured joints (s), > 0.
  double timeout_s = 0.1;
  /// utilizationRate above this (%) is counted: the PC is too slow for the robot.
  double utilization_warning = 90.0;
};

struct EgmSessionCounters {
  long messages = 0;    ///< Classified messages.
  long sessions = 0;    ///< Sessions started.
  long duplicates = 0;  ///< Same seqno as the last one: not answered again.
  long reordered = 0;   ///< Older than the last one: dropped.
  long lost = 0;        ///< Seqnos skipped (sum of the gaps).
  long not_ready = 0;   ///< Messages with motors off, MCI or RAPID not running.
  long high_utilization = 0;
};

class EgmSession {
 public:
  explicit EgmSession(EgmSessionParams params = {});

  enum class Event {
    kNewSession,  ///< First message, seqno 0, or after a timeout: restart from the measured joints.
    kContinue,    ///< The next message of the session (maybe after lost ones).
    kDuplicate,   ///< Already answered.
    kReordered,   ///< Older than the newest: ignore.
  };
  /// Classifies a parsed message received at now_s (monotonic). Real-time safe.
  Event on_message(const EgmRobotState& state, double now_s) noexcept;
  /// Our next EgmSensor seqno (increasing, never reused). Real-time safe.
  std::uint32_t next_reply_seqno() noexcept { return reply_seqno_++; }

  bool active() const noexcept { return active_; }
  /// A session is running and has not timed out at now_s. Real-time safe.
  bool alive(double now_s) const noexcept {
    return active_ && now_s - last_time_ <= params_.timeout_s;
  }
  const EgmSessionCounters& counters() const noexcept { return counters_; }

 private:
  EgmSessionParams params_;
  bool active_ = false;
  std::uint32_t last_seqno_ = 0;
  double last_time_ = 0.0;
  std::uint32_t reply_seqno_ = 0;
  EgmSessionCounters counters_;
};

const char* to_string(EgmSession::Event e) noexcept;

}  // namespace dangerfield::drivers
