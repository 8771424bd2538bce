// The measured joints the cell loop accepts (docs/drivers.md, fault policy):
// the right count, inside the limits with a tolerance, and within a session
// no joint faster than twice its speed limit since the last plausible state
// (a corrupted value). A rejected state is skipped (the arm holds its last
// reference); max_consecutive_invalid rejected states or malformed datagrams
// in a row are a fault (a protective stop). No sockets: a unit of its own.
#pragma once

#include "dangerfield/cell/robot_link.hpp"

namespace dangerfield::cell {

class MeasuredJointFilter {
 public:
  struct Verdict {
    bool ok = false;  ///< Plausible: q is the measured joints; else hold the last reference.
    /// The row of rejected states and malformed datagrams reached
    /// max_consecutive_invalid with this one (a plausible state after such
    /// a row still reports it): a protective stop.
    bool fault = false;
  };

  /// period_s: the robot's period (seqno spacing); tolerance_rad >= 0.
  MeasuredJointFilter(const RobotModel& model, double period_s, double tolerance_rad,
                      int max_consecutive_invalid);

  /// Malformed datagrams so far (the link's count): those since the last call
  /// join the row of rejected states. Real-time safe.
  void note_malformed(long total) noexcept;
  /// Checks a state, writes its joints into q (size dof); a plausible one
  /// ends the row. Real-time safe.
  Verdict check(const RobotState& state, Eigen::Ref<VecX> q) noexcept;
  /// The fault was acted on: a new row begins. Real-time safe.
  void fault_handled() noexcept { bad_in_a_row_ = 0; }
  long rejected() const noexcept { return rejected_; }  ///< States rejected so far.

 private:
  const RobotModel* model_;
  double period_s_, tolerance_rad_;
  int max_bad_;
  VecX lower_, upper_, v_max_, q_last_ok_;
  std::uint32_t last_ok_seqno_ = 0;
  bool have_ok_ = false;
  long last_malformed_ = 0, rejected_ = 0;
  int bad_in_a_row_ = 0;
};

}  // namespace dangerfield::cell
