// The skeleton stream over UDP (docs/skeleton_stream.md): one JSON frame per
// datagram. Frames from senders not on the allowlist, malformed, oversized,
// of another layout or older than the newest are dropped and counted; the
// newest valid frame wins; a tracker that restarts its clock is followed once
// it sends kRestartFrames increasing frames older than the newest. JSON parsing allocates: poll()
// belongs in a thread beside the 4 ms loop, or in the loop's slack, not in its hard part.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "dangerfield/drivers/udp.hpp"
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
  /// Setup: binds the socket (throws std::system_error / dangerfield::Error).
  SkeletonReceiver(const UdpEndpoint& local, const std::vector<std::string>& allowed_senders,
                   SkeletonLayout layout, std::size_t max_datagram = 8192);

  /// Reads every datagram waiting; returns how many became the newest frame.
  int poll();
  /// Waits until a datagram is waiting or timeout_s passes.
  bool wait(double timeout_s) noexcept { return socket_.wait_readable(timeout_s); }
  const std::optional<Skeleton>& newest() const noexcept { return newest_; }
  const SkeletonReceiverCounters& counters() const noexcept { return counters_; }
  const std::string& last_error() const noexcept { return last_error_; }
  std::uint16_t port() const noexcept { return socket_.port(); }

 private:
  UdpSocket socket_;
  Allowlist allow_;
  SkeletonLayout layout_;
  std::vector<std::uint8_t> buffer_;
  std::optional<Skeleton> newest_;
  SkeletonReceiverCounters counters_;
  std::string last_error_;
  int older_in_a_row_ = 0;  // increasing frames older than the newest: a restart?
  double older_t_ = 0.0;
};

}  // namespace dangerfield::drivers
