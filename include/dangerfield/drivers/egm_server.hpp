// The PC side of EGM over UDP: receives EgmRobot from the controller (on the
// allowlist), classifies it by the session rules, and answers each accepted
// message with one EgmSensor to its sender. A session belongs to one peer
// (address and port): while it is alive, datagrams from any other peer are
// counted and never parsed, used or answered; another peer may start a
// session only once the current one has timed out. No allocation per message after
// warm-up; the socket never blocks longer than the wait asked for.
#pragma once

#include <string>
#include <vector>

#include "dangerfield/drivers/egm.hpp"
#include "dangerfield/drivers/egm_session.hpp"
#include "dangerfield/drivers/udp.hpp"

namespace dangerfield::drivers {

struct EgmServerParams {
  UdpEndpoint bind{"127.0.0.1", 6511};  ///< 6511 by convention; loopback for tests.
  /// The controller: "ADDRESS:PORT", or "ADDRESS" for any of its ports (weaker);
  /// others are ignored and counted.
  std::vector<std::string> allowed;
  EgmForceLayout force = EgmForceLayout::kIgnore;
  EgmSessionParams session;
};

struct EgmServerCounters : DatagramCounters {
  /// Allowed, but from another peer than the alive session's: ignored.
  long other_peer = 0;
  long malformed = 0;   ///< Not a valid EgmRobot (see EgmParse).
  long superseded = 0;  ///< A newer message was already waiting: only the newest is acted on.
  long replies = 0;
  long send_errors = 0;
};

class EgmServer {
 public:
  /// Setup: binds the socket (throws naming the address).
  explicit EgmServer(const EgmServerParams& params);

  struct Incoming {
    EgmRobotState state;
    EgmSession::Event event;
    sockaddr_in from;
    double age_s;  ///< Time it waited in the kernel before it was read (s).
  };
  /// Waits up to timeout_s for a message to act on (a new session or the next
  /// of the session): the newest one waiting, so that after a stall of the
  /// loop the backlog is not answered (older ones are counted as superseded;
  /// a new session among them is reported). Duplicates, reordered, foreign,
  /// oversized and malformed datagrams are counted and skipped. `now_s` is
  /// the monotonic time. Real-time safe after warm-up.
  bool receive(Incoming& out, double timeout_s, double now_s) noexcept;

  /// One EgmSensor with the joint references (rad) to the sender of the last
  /// message received. Real-time safe after warm-up.
  bool reply(const Eigen::Ref<const VecX>& q_ref_rad, std::uint32_t tm_ms) noexcept;

  std::uint16_t port() const noexcept { return socket_.port(); }
  /// The peer of the current (or last) session; false before the first.
  bool peer(sockaddr_in& out) const noexcept {
    out = peer_;
    return have_peer_;
  }
  const EgmServerCounters& counters() const noexcept { return counters_; }
  const EgmSessionCounters& session_counters() const noexcept { return session_.counters(); }

 private:
  UdpSocket socket_;
  Allowlist allow_;
  EgmCodec codec_;
  EgmSession session_;
  EgmRobotState scratch_;
  std::array<std::uint8_t, 4096> in_{};
  std::array<std::uint8_t, 1024> out_{};
  sockaddr_in peer_{};
  bool have_peer_ = false;
  EgmServerCounters counters_;
};

}  // namespace dangerfield::drivers
