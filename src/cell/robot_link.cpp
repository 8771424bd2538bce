#include "dangerfield/cell/robot_link.hpp"

#include "dangerfield/cell/cell.hpp"

namespace dangerfield::cell {

bool EgmLink::receive(RobotState& out, double timeout_s, double now_s) noexcept {
  if (!server_.receive(incoming_, timeout_s, now_s)) return false;
  const drivers::EgmRobotState& s = incoming_.state;
  out.seqno = s.seqno;
  out.age_s = incoming_.age_s;
  out.joints = s.joints;
  out.q_rad = s.q_rad;
  out.may_move = s.may_move();
  out.new_session = incoming_.event == drivers::EgmSession::Event::kNewSession;
  return true;
}

void EgmLink::report(RunStats& stats) const {
  stats.egm = server_.counters();
  stats.session = server_.session_counters();
  stats.missed_cycles += stats.session.lost + stats.egm.superseded + stats.egm.malformed;
}

}  // namespace dangerfield::cell
