#include "dangerfield/drivers/skeleton_receiver.hpp"

#include "dangerfield/io/skeleton_json.hpp"

namespace dangerfield::drivers {

SkeletonReceiver::SkeletonReceiver(const UdpEndpoint& local,
                                   const std::vector<std::string>& allowed_senders,
                                   SkeletonLayout layout, std::size_t max_datagram)
    : socket_(local), allow_(allowed_senders), layout_(std::move(layout)), buffer_(max_datagram) {}

int SkeletonReceiver::poll() {
  int accepted = 0;
  std::size_t size = 0;
  sockaddr_in from{};
  while (next_allowed_datagram(socket_, allow_, buffer_.data(), buffer_.size(), &size, &from,
                               counters_)) {
    try {
      Skeleton s =
          io::parse_skeleton_json(std::string(reinterpret_cast<const char*>(buffer_.data()), size),
                                  layout_, to_string(from), 0);
      if (newest_ && !(s.t_s > newest_->t_s)) {
        // Older: reordered, unless it is the third increasing one in a row.
        older_in_a_row_ = older_in_a_row_ > 0 && s.t_s > older_t_ ? older_in_a_row_ + 1 : 1;
        older_t_ = s.t_s;
        if (older_in_a_row_ < kRestartFrames) {
          ++counters_.reordered;
          continue;
        }
        ++counters_.restarts;
      }
      older_in_a_row_ = 0;
      newest_ = std::move(s);
      ++counters_.accepted;
      ++accepted;
    } catch (const io::ConfigError& e) {
      ++counters_.malformed;
      last_error_ = e.what();
    }
  }
  return accepted;
}

}  // namespace dangerfield::drivers
