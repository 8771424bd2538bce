#include "dangerfield/people.hpp"

#include <algorithm>
#include <cmath>

#include "require.hpp"

namespace dangerfield {

PeopleTracks::PeopleTracks(int max_people) : max_people_(max_people) {
  detail::require(max_people >= 1 && max_people <= kMaxPeople, "max_people",
                  "an integer in [1, " + std::to_string(kMaxPeople) + "]", max_people);
  const auto n = static_cast<std::size_t>(max_people);
  tracks_.resize(n);
  bodies_.resize(n);
  obstacles_.reserve(n * PersonModel::kPrimitives);
  owner_.reserve(n * PersonModel::kPrimitives);
}

void PeopleTracks::see(int id, const PersonPrimitives* primitives, double stamp_s) noexcept {
  newest_frame_s_ = std::max(newest_frame_s_, stamp_s);
  int k = 0;
  while (k < count_ && tracks_[static_cast<std::size_t>(k)].id != id) ++k;
  if (k == count_) {
    if (count_ == max_people_) {
      ++too_many_;
      refused_ = true;
      return;
    }
    // Someone new: known from this frame on, or unknown from it (then their
    // age grows from it, as a known person's from their last good frame).
    tracks_[static_cast<std::size_t>(count_++)] = Track{id, stamp_s, false};
  }
  Track& track = tracks_[static_cast<std::size_t>(k)];
  if (primitives == nullptr) {
    ++unknown_frames_;  // the last good primitives stay, and age
    return;
  }
  if (!(stamp_s >= track.stamp_s) && track.good) return;  // older than what the track has
  bodies_[static_cast<std::size_t>(k)] = *primitives;
  track.stamp_s = stamp_s;
  track.good = true;
  rebuild();
}

void PeopleTracks::keep_only(std::span<const int> ids, double stamp_s) noexcept {
  newest_frame_s_ = std::max(newest_frame_s_, stamp_s);
  int kept = 0;
  for (int k = 0; k < count_; ++k) {
    const auto& t = tracks_[static_cast<std::size_t>(k)];
    if (std::find(ids.begin(), ids.end(), t.id) == ids.end()) continue;
    tracks_[static_cast<std::size_t>(kept)] = t;
    bodies_[static_cast<std::size_t>(kept)] = bodies_[static_cast<std::size_t>(k)];
    ++kept;
  }
  count_ = kept;
  // Everyone listed fits: a refused person is no longer in view untracked.
  refused_ = static_cast<int>(ids.size()) > max_people_;
  rebuild();
}

void PeopleTracks::clear() noexcept {
  count_ = 0;
  newest_frame_s_ = -std::numeric_limits<double>::infinity();
  refused_ = false;
  rebuild();
}

void PeopleTracks::rebuild() noexcept {
  obstacles_.clear();
  owner_.clear();
  for (int k = 0; k < count_; ++k) {
    if (!tracks_[static_cast<std::size_t>(k)].good) continue;
    for (const Obstacle& o : bodies_[static_cast<std::size_t>(k)]) {
      obstacles_.push_back(o);  // within the reserved capacity
      owner_.push_back(k);
    }
  }
}

std::span<const Obstacle> PeopleTracks::obstacles() const noexcept { return obstacles_; }

double PeopleTracks::age(double now_s) const noexcept {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (refused_ || !std::isfinite(newest_frame_s_)) return kInf;
  double oldest = newest_frame_s_;
  for (int k = 0; k < count_; ++k)
    oldest = std::min(oldest, tracks_[static_cast<std::size_t>(k)].stamp_s);
  return now_s - oldest;
}

const PeopleTracks::Track* PeopleTracks::track_of(int obstacle) const noexcept {
  if (obstacle < 0 || obstacle >= static_cast<int>(owner_.size())) return nullptr;
  return &tracks_[static_cast<std::size_t>(owner_[static_cast<std::size_t>(obstacle)])];
}

double PeopleTracks::age_of(int obstacle, double now_s) const noexcept {
  const Track* t = track_of(obstacle);
  return refused_ || t == nullptr ? std::numeric_limits<double>::infinity() : now_s - t->stamp_s;
}

int PeopleTracks::person_of(int obstacle) const noexcept {
  const Track* t = track_of(obstacle);
  return t == nullptr ? -1 : t->id;
}

}  // namespace dangerfield
