// Everyone a tracker reports (docs/skeleton_stream.md, "Several people"):
// each person its own track, with its own primitives and age. A person whose
// frame was unusable (a needed joint below confidence, hidden behind someone)
// is unknown: their last good primitives stay and their age grows, until the
// supervisor stops the arm on stale data. A person a tracker's full list no
// longer names is gone; a tracker id that jumps between two bodies is two
// tracks. Sized once for max_people; every call after the constructor is
// real-time safe.
#pragma once

#include <array>
#include <limits>
#include <span>
#include <vector>

#include "dangerfield/person.hpp"

namespace dangerfield {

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
  /// A tracker id's body (its torso's centre) may move this fast between
  /// frames (m/s: ISO 13855's 2.0 m/s), plus kJumpToleranceM for the
  /// tracker's noise and refits; farther is another body (an identity jump).
  static constexpr double kJumpSpeedMps = 2.0;
  static constexpr double kJumpToleranceM = 0.25;
  /// Setup: throws Error unless 1 <= max_people <= kMaxPeople and
  /// primitives_per_person is a PersonModel's (6 or 10).
  explicit PeopleTracks(int max_people = kDefaultMaxPeople,
                        int primitives_per_person = PersonModel::kMaxPrimitives);

  int max_people() const noexcept { return max_people_; }
  int primitives_per_person() const noexcept { return per_person_; }
  /// The person `id` (the tracker's id, >= 0) in a frame captured at stamp_s
  /// (s, the caller's clock): `primitives` (the first primitives_per_person()
  /// slots) and their C (null: 0) if the frame gave them, null if it named
  /// the person but gave nothing usable (the person is then unknown: their
  /// age grows from their last good frame, or from this one if they are new).
  /// A new id beyond max_people is refused and counted (too_many()); the data
  /// are then unknown (age() is +inf) until a full list fits again.
  /// A part the frame does not see (a C > 0 in `intrusions`: PersonModel's
  /// untracked leg) keeps its primitive from the last frame that saw it, as
  /// old as that frame (age_of(), ObstacleInfo::age_s), while that
  /// part could not have gone further (kJumpSpeedMps x its extra age) than
  /// the frame's own C for it; then it takes the frame's (its reach from
  /// the joint it hangs from).
  /// An id whose body moved farther than kJumpSpeedMps x the time since its
  /// last good frame + kJumpToleranceM is two bodies (identity_jumps()): the
  /// old one stays as a track of its own (a ghost, its data ageing) until
  /// the id's body comes back to it (the two swap) or the ghost could have
  /// walked to where the id's body is (it is then forgotten), or a full list
  /// leaves the id out.
  void see(int id, const PersonPrimitives* primitives, double stamp_s,
           const PersonIntrusions* intrusions = nullptr) noexcept;
  /// A frame that lists everyone the tracker sees, captured at stamp_s: the
  /// tracks not in `ids` are gone. Call it after see() for each of them; an
  /// empty list is a cell with nobody in view.
  void keep_only(std::span<const int> ids, double stamp_s) noexcept;
  /// One tracker frame, each body through `model` (of primitives_per_person()
  /// primitives), captured at stamp_s: see() for each body, then keep_only()
  /// for a full list. The one frames -> tracks path of the cell and the
  /// simulator. Real-time safe for frames of at most 2 max_people bodies (a
  /// longer list is cut there and refused as too many).
  void see_frame(const TrackerFrame& frame, const PersonModel& model, double stamp_s) noexcept;
  /// Forgets everyone and every frame (the state of construction).
  void clear() noexcept;

  /// Every tracked person's last good primitives, track after track
  /// (primitives_per_person() each; unknown people with no good frame yet
  /// have none). Valid until the next call of a non-const member.
  std::span<const Obstacle> obstacles() const noexcept;
  /// One per obstacles() entry at now_s (s): its C, its data's age
  /// (age_of()), whether its person is one of `on_tool_ids` (tracker ids; a
  /// ghost never is), and whether this is its person's first good frame.
  /// Valid as obstacles().
  std::span<const ObstacleInfo> obstacle_info(double now_s,
                                              std::span<const int> on_tool_ids = {}) noexcept;
  /// The age at now_s (s) of the oldest data: the oldest person's last good
  /// frame (an unknown newcomer's first frame), or the newest frame if nobody
  /// is tracked; +inf before any frame, or after a refused person.
  double age(double now_s) const noexcept;
  /// Tracks (people known or unknown, ghosts included) and the tracker id of
  /// the person an obstacles() index belongs to (-1 out of range).
  int count() const noexcept { return count_; }
  int person_of(int obstacle) const noexcept;
  /// The age at now_s (s) of an obstacles() index's data: the last frame that
  /// saw it (its person's last good frame, or earlier for a part kept from
  /// an earlier one); +inf out of range or after a refused person.
  double age_of(int obstacle, double now_s) const noexcept;
  /// The age at now_s (s) of person `id`'s data (their track, not a ghost of
  /// them); +inf if they are not tracked or after a refused person.
  double age_of_person(int id, double now_s) const noexcept;
  /// The tracker id of the person whose tracked hand (a forearm's end) is
  /// nearest `point` and within `within_m` of it, -1 if nobody's is (ghosts
  /// left out): who guides the tool, in a cell. Real-time safe.
  int nearest_hand(const Vec3& point, double within_m) const noexcept;
  /// Frames of a person who was unusable, people refused for max_people,
  /// and identity jumps.
  long unknown_frames() const noexcept { return unknown_frames_; }
  long too_many() const noexcept { return too_many_; }
  long identity_jumps() const noexcept { return identity_jumps_; }

 private:
  struct Track {
    int id = -1;
    double stamp_s = -std::numeric_limits<double>::infinity();  // last good (or first) frame
    bool good = false;                                          // has primitives
    bool ghost = false;  // the id's former body after an identity jump
    long good_frames = 0;  // frames that gave primitives
  };
  void rebuild() noexcept;                             // obstacles_ from the tracks
  const Track* track_of(int obstacle) const noexcept;  // null out of range
  int live_track(int id) const noexcept;               // -1: none
  void remove_track(int k) noexcept;
  // The id's ghosts that its body at `centre` (stamp_s) could have walked from.
  void forget_ghosts(int id, const Vec3& centre, double stamp_s) noexcept;

  int max_people_;
  int per_person_;
  std::vector<Track> tracks_;             // count_ used: people, then ghosts beside them
  std::vector<PersonPrimitives> bodies_;  // beside tracks_
  std::vector<PersonIntrusions> intrusions_;
  std::vector<std::array<double, PersonModel::kMaxPrimitives>> part_stamps_;  // per slot
  std::vector<Obstacle> obstacles_;  // capacity per_person 2 max_people
  std::vector<ObstacleInfo> info_;
  std::vector<int> owner_;      // track of each obstacle
  std::vector<int> frame_ids_;  // see_frame()'s list
  PersonPrimitives scratch_{};
  PersonIntrusions scratch_c_{};
  int count_ = 0;
  double newest_frame_s_ = -std::numeric_limits<double>::infinity();
  bool refused_ = false;  // a person did not fit since the last full list
  long unknown_frames_ = 0, too_many_ = 0, identity_jumps_ = 0;
};

}  // namespace dangerfield
