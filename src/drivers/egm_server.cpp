#include "dangerfield/drivers/egm_server.hpp"

namespace dangerfield::drivers {

EgmServer::EgmServer(const EgmServerParams& p)
    : socket_(p.bind), allow_(p.allowed), codec_(p.force), session_(p.session) {}

bool EgmServer::receive(Incoming& out, double timeout_s, double now_s) noexcept {
  bool waited = false;
  for (;;) {
    std::size_t size = 0;
    sockaddr_in from{};
    if (!next_allowed_datagram(socket_, allow_, in_.data(), in_.size(), &size, &from, counters_)) {
      // Wait once for the next datagram, then give up.
      if (waited || timeout_s <= 0.0 || !socket_.wait_readable(timeout_s)) return false;
      waited = true;
      continue;
    }
    if (codec_.parse(in_.data(), size, out.state) != EgmParse::kOk) {
      ++counters_.malformed;
      continue;
    }
    out.event = session_.on_message(out.state, now_s);
    if (out.event == EgmSession::Event::kDuplicate || out.event == EgmSession::Event::kReordered)
      continue;
    out.from = from;
    peer_ = from;
    have_peer_ = true;
    return true;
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
