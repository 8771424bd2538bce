#include "dangerfield/drivers/egm_session.hpp"

namespace dangerfield::drivers {

EgmSession::EgmSession(EgmSessionParams params) : params_(params) {}

const char* to_string(EgmSession::Event e) noexcept {
  switch (e) {
    case EgmSession::Event::kNewSession:
      return "new session";
    case EgmSession::Event::kContinue:
      return "continue";
    case EgmSession::Event::kDuplicate:
      return "duplicate";
    case EgmSession::Event::kReordered:
      return "reordered";
  }
  return "unknown";
}

EgmSession::Event EgmSession::on_message(const EgmRobotState& s, double now_s) noexcept {
  ++counters_.messages;
  if (!s.may_move()) ++counters_.not_ready;
  if (s.has_utilization && s.utilization > params_.utilization_warning)
    ++counters_.high_utilization;
  const bool timed_out = active_ && now_s - last_time_ > params_.timeout_s;
  if (!active_ || s.seqno == 0 || timed_out) {
    active_ = true;
    last_seqno_ = s.seqno;
    last_time_ = now_s;
    ++counters_.sessions;
    return Event::kNewSession;
  }
  // Signed distance: seqnos are uint32 and may wrap.
  const auto ahead = static_cast<std::int32_t>(s.seqno - last_seqno_);
  if (ahead == 0) {
    ++counters_.duplicates;
    return Event::kDuplicate;
  }
  if (ahead < 0) {
    ++counters_.reordered;
    return Event::kReordered;
  }
  counters_.lost += ahead - 1;
  last_seqno_ = s.seqno;
  last_time_ = now_s;
  return Event::kContinue;
}

}  // namespace dangerfield::drivers
