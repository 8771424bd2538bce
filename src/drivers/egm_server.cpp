#include "dangerfield/drivers/egm_server.hpp"

namespace dangerfield::drivers {

EgmServer::EgmServer(const EgmServerParams& p)
    : socket_(p.bind), allow_(p.allowed), codec_(p.force), session_(p.session) {}

bool EgmServer::receive(Incoming& out, double timeout_s, double now_s) noexcept {
  bool have = false, waited = false;
  for (;;) {
    std::size_t size = 0;
    sockaddr_in from{};
    if (!next_allowed_datagram(socket_, allow_, in_.data(), in_.size(), &size, &from, counters_)) {
      if (have) return true;
      // Wait once for the next datagram, then give up.
      if (waited || timeout_s <= 0.0 || !socket_.wait_readable(timeout_s)) return false;
      waited = true;
      continue;
    }
    // The session's peer only, while the session is alive.
    if (have_peer_ && !same_peer(from, peer_) && session_.alive(now_s)) {
      ++counters_.other_peer;
      continue;
    }
    const double age_s = socket_.last_age_s();
    if (codec_.parse(in_.data(), size, scratch_) != EgmParse::kOk) {
      ++counters_.malformed;
      continue;
    }
    EgmSession::Event event = session_.on_message(scratch_, now_s);
    if (event == EgmSession::Event::kDuplicate || event == EgmSession::Event::kReordered) continue;
    if (have) {
      ++counters_.superseded;
      if (out.event == EgmSession::Event::kNewSession) event = EgmSession::Event::kNewSession;
    }
    out.state = scratch_;
    out.event = event;
    out.from = from;
    out.age_s = age_s;
    peer_ = from;
    have_peer_ = true;
    have = true;
  }
}

bool EgmServer::reply(const Eigen::Ref<const VecX>& q_ref_rad, std::uint32_t tm_ms) noexcept {
  if (!have_peer_) return false;
  const std::size_t n =
      codec_.write_reply(session_.next_reply_seqno(), tm_ms, q_ref_rad, out_.data(), out_.size());
  if (n == 0 || !socket_.send_to(out_.data(), n, peer_)) {
    ++counters_.send_errors;
    return false;
  }
  ++counters_.replies;
  return true;
}

}  // namespace dangerfield::drivers
