// Everyone a tracker reports (docs/skeleton_stream.md, "Several people"):
// each person its own track, with its own primitives and age. A person whose
// frame was unusable (a needed joint below confidence, hidden behind someone)
// is unknown: their last good primitives stay and their age grows, until the
// supervisor stops the arm on stale data. A person a tracker's full list no
// longer names is gone. Sized once for max_people; every call after the
// constructor is real-time safe.
#pragma once

#include <array>
#include <limits>
#include <span>
#include <vector>

#include "dangerfield/person.hpp"

namespace dangerfield {

/// The six primitives of one person (PersonModel::to_primitives()).
using PersonPrimitives = std::array<Obstacle, PersonModel::kPrimitives>;

/// The stale-data bound a tracker allows (s): its latency, the frame
/// period, `lost_frames` more periods to ride through lost frames, and one
/// control period (data arrive between cycles). Preconditions: latency_s >=
/// 0, rate_hz > 0, period_s > 0. Real-time safe.
inline double stale_bound_s(double latency_s, double rate_hz, double period_s,
                            int lost_frames = 2) noexcept {
  return latency_s + (1.0 + lost_frames) / rate_hz + period_s;
}

class PeopleTracks {
 public:
  static constexpr int kDefaultMaxPeople = 6;  ///< An Azure Kinect's body tracker: up to 6.
  static constexpr int kMaxPeople = 64;
  /// Setup: throws Error unless 1 <= max_people <= kMaxPeople.
  explicit PeopleTracks(int max_people = kDefaultMaxPeople);

  int max_people() const noexcept { return max_people_; }
  /// The person `id` (the tracker's id, >= 0) in a frame captured at stamp_s
  /// (s, the caller's clock): `primitives` if the frame gave them, null if it
  /// named the person but gave nothing usable (the person is then unknown:
  /// their age grows from their last good frame, or from this one if they
  /// are new).
  /// A new id beyond max_people is refused and counted (too_many()); the data
  /// are then unknown (age() is +inf) until a full list fits again.
  void see(int id, const PersonPrimitives* primitives, double stamp_s) noexcept;
  /// A frame that lists everyone the tracker sees, captured at stamp_s: the
  /// tracks not in `ids` are gone. Call it after see() for each of them; an
  /// empty list is a cell with nobody in view.
  void keep_only(std::span<const int> ids, double stamp_s) noexcept;
  /// Forgets everyone and every frame (the state of construction).
  void clear() noexcept;

  /// Every tracked person's last good primitives, track after track (six
  /// each; unknown people with no good frame yet have none). Valid until the
  /// next call of a non-const member.
  std::span<const Obstacle> obstacles() const noexcept;
  /// The age at now_s (s) of the oldest data: the oldest person's last good
  /// frame (an unknown newcomer's first frame), or the newest frame if nobody
  /// is tracked; +inf before any frame, or after a refused person.
  double age(double now_s) const noexcept;
  /// Tracks (people known or unknown) and the tracker id of the person an
  /// obstacles() index belongs to (-1 out of range).
  int count() const noexcept { return count_; }
  int person_of(int obstacle) const noexcept;
  /// The age at now_s (s) of an obstacles() index's data: its person's last
  /// good frame; +inf out of range or after a refused person.
  double age_of(int obstacle, double now_s) const noexcept;
  /// Frames of a person who was unusable, and people refused for max_people.
  long unknown_frames() const noexcept { return unknown_frames_; }
  long too_many() const noexcept { return too_many_; }

 private:
  struct Track {
    int id = -1;
    double stamp_s = -std::numeric_limits<double>::infinity();  // last good (or first) frame
    bool good = false;                                          // has primitives
  };
  void rebuild() noexcept;                             // obstacles_ from the tracks
  const Track* track_of(int obstacle) const noexcept;  // null out of range

  int max_people_;
  std::vector<Track> tracks_;             // count_ used
  std::vector<PersonPrimitives> bodies_;  // beside tracks_
  std::vector<Obstacle> obstacles_;       // capacity 6 max_people
  std::vector<int> owner_;                // track of each obstacle
  int count_ = 0;
  double newest_frame_s_ = -std::numeric_limits<double>::infinity();
  bool refused_ = false;  // a person did not fit since the last full list
  long unknown_frames_ = 0, too_many_ = 0;
};

}  // namespace dangerfield
