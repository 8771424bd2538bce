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
  const drivers::EgmServerCounters& e = server_.counters();
  const drivers::EgmSessionCounters& s = server_.session_counters();
  stats.link.protocol = "egm";
  stats.link.counts = {{"datagrams", e.datagrams},
                       {"foreign", e.foreign},
                       {"oversized", e.oversized},
                       {"malformed", e.malformed},
                       {"superseded", e.superseded},
                       {"replies", e.replies},
                       {"send_errors", e.send_errors},
                       {"other_peer", e.other_peer},
                       {"messages", s.messages},
                       {"sessions", s.sessions},
                       {"duplicates", s.duplicates},
                       {"reordered", s.reordered},
                       {"lost", s.lost},
                       {"not_ready", s.not_ready},
                       {"high_utilization", s.high_utilization}};
  stats.link.missed = s.lost + e.superseded + e.malformed;
  stats.missed_cycles += stats.link.missed;
}

}  // namespace dangerfield::cell
