#include "dangerfield/drivers/skeleton_receiver.hpp"

#include <algorithm>

#include "dangerfield/io/skeleton_json.hpp"

namespace dangerfield::drivers {

SkeletonReceiver::SkeletonReceiver(const UdpEndpoint& local,
                                   const std::vector<std::string>& allowed_senders,
                                   SkeletonLayout layout, std::size_t max_datagram, int max_people)
    : socket_(local),
      allow_(allowed_senders),
      layout_(std::move(layout)),
      buffer_(max_datagram),
      max_people_(max_people) {}

int SkeletonReceiver::poll() {
  int accepted = 0;
  received_.clear();
  std::size_t size = 0;
  sockaddr_in from{};
  while (next_allowed_datagram(socket_, allow_, buffer_.data(), buffer_.size(), &size, &from,
                               counters_)) {
    try {
      TrackerFrame f =
          io::parse_tracker_frame(std::string(reinterpret_cast<const char*>(buffer_.data()), size),
                                  layout_, to_string(from), 0, max_people_);
      // One capture may come as a frame per person: the same time, another person.
      const bool same_capture_other_person =
          newest_ && f.t_s == newest_->t_s && !f.lists_everyone && !newest_->lists_everyone &&
          std::find(at_newest_.begin(), at_newest_.end(), f.bodies.front().person) ==
              at_newest_.end();
      if (newest_ && !(f.t_s > newest_->t_s) &&
          !(same_capture_other_person && at_newest_.size() < kMaxPeopleAtOneTime)) {
        // Older: reordered, unless it is the third increasing one in a row.
        older_in_a_row_ = older_in_a_row_ > 0 && f.t_s > older_t_ ? older_in_a_row_ + 1 : 1;
        older_t_ = f.t_s;
        if (older_in_a_row_ < kRestartFrames) {
          ++counters_.reordered;
          continue;
        }
        ++counters_.restarts;
      }
      older_in_a_row_ = 0;
      if (!same_capture_other_person) at_newest_.clear();
      if (!f.lists_everyone) at_newest_.push_back(f.bodies.front().person);
      received_.push_back(f);
      newest_ = std::move(f);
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
