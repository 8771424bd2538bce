// The skeleton stream over UDP (docs/skeleton_stream.md): one JSON frame per
// datagram, of one person or a full list of bodies. Frames from senders not
// on the allowlist, malformed, oversized, of another layout or older than the
// newest are dropped and counted (a one-person frame may share the newest's
// time if it names another person: one capture, a frame per person); every
// frame accepted by a poll is kept in order; a tracker that restarts its clock is followed once
// it sends kRestartFrames increasing frames older than the newest. JSON parsing allocates: poll()
// belongs in a thread beside the 4 ms loop, or in the loop's slack, not in its hard part.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "dangerfield/drivers/udp.hpp"
#include "dangerfield/people.hpp"
#include "dangerfield/person.hpp"

namespace dangerfield::drivers {

struct SkeletonReceiverCounters : DatagramCounters {
  long accepted = 0;   ///< Became the newest frame.
  long malformed = 0;  ///< Not a valid frame of the layout (JSON, keys, values).
  long reordered = 0;  ///< Not newer than the newest frame.
  long restarts = 0;   ///< The tracker's clock started again (see SkeletonReceiver).
};

class SkeletonReceiver {
 public:
  static constexpr int kRestartFrames = 3;
  static constexpr std::size_t kMaxPeopleAtOneTime = 1024;  ///< One-person frames of one capture.
  /// Setup: binds the socket (throws std::system_error / dangerfield::Error).
  SkeletonReceiver(const UdpEndpoint& local, const std::vector<std::string>& allowed_senders,
                   SkeletonLayout layout, std::size_t max_datagram = 8192,
                   int max_people = PeopleTracks::kDefaultMaxPeople);

  /// Reads every datagram waiting; returns how many became the newest frame
  /// (received() holds them, in order).
  int poll();
  /// The frames the last poll() accepted, in arrival order.
  const std::vector<TrackerFrame>& received() const noexcept { return received_; }
  /// Waits until a datagram is waiting or timeout_s passes.
  bool wait(double timeout_s) noexcept { return socket_.wait_readable(timeout_s); }
  const std::optional<TrackerFrame>& newest() const noexcept { return newest_; }
  const SkeletonReceiverCounters& counters() const noexcept { return counters_; }
  const std::string& last_error() const noexcept { return last_error_; }
  std::uint16_t port() const noexcept { return socket_.port(); }

 private:
  UdpSocket socket_;
  Allowlist allow_;
  SkeletonLayout layout_;
  std::vector<std::uint8_t> buffer_;
  int max_people_;
  std::optional<TrackerFrame> newest_;
  std::vector<TrackerFrame> received_;
  std::vector<int> at_newest_;  // people of one-person frames at the newest time
  SkeletonReceiverCounters counters_;
  std::string last_error_;
  int older_in_a_row_ = 0;  // increasing frames older than the newest: a restart?
  double older_t_ = 0.0;
};

}  // namespace dangerfield::drivers
