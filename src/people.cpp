#include "dangerfield/people.hpp"

#include <algorithm>
#include <cmath>

#include "dangerfield/detail/assert.hpp"
#include "require.hpp"

namespace dangerfield {
namespace {

// The torso's centre (slot 4, a triangle for every PersonModel); false for
// primitives that have no torso there.
bool torso_centre(const PersonPrimitives& body, Vec3& out) noexcept {
  const auto* t = std::get_if<Triangle>(&body[4]);
  if (t == nullptr) return false;
  out = (t->a + t->b + t->c) / 3.0;
  return out.allFinite();
}

// Whether a body could have moved from `from` to `to` in dt seconds.
bool within_reach(const Vec3& from, const Vec3& to, double dt) noexcept {
  return (to - from).norm() <=
         PeopleTracks::kJumpSpeedMps * std::max(dt, 0.0) + PeopleTracks::kJumpToleranceM;
}

}  // namespace

PeopleTracks::PeopleTracks(int max_people, int primitives_per_person)
    : max_people_(max_people), per_person_(primitives_per_person) {
  detail::require(max_people >= 1 && max_people <= kMaxPeople, "max_people",
                  "an integer in [1, " + std::to_string(kMaxPeople) + "]", max_people);
  detail::require(primitives_per_person == PersonModel::kMaxPrimitives ||
                      primitives_per_person == PersonModel::kPaperPrimitives,
                  "primitives_per_person", "a person model's: 10 (full) or 6 (paper)",
                  primitives_per_person);
  // People, and as many ghosts of identity jumps beside them.
  const auto n = 2 * static_cast<std::size_t>(max_people);
  tracks_.resize(n);
  bodies_.resize(n);
  intrusions_.resize(n);
  part_stamps_.resize(n);
  obstacles_.reserve(n * static_cast<std::size_t>(per_person_));
  info_.reserve(obstacles_.capacity());
  owner_.reserve(obstacles_.capacity());
  frame_ids_.reserve(n);
}

int PeopleTracks::live_track(int id) const noexcept {
  for (int k = 0; k < count_; ++k) {
    const Track& t = tracks_[static_cast<std::size_t>(k)];
    if (t.id == id && !t.ghost) return k;
  }
  return -1;
}

void PeopleTracks::remove_track(int k) noexcept {
  for (int j = k; j + 1 < count_; ++j) {
    const auto a = static_cast<std::size_t>(j);
    tracks_[a] = tracks_[a + 1];
    bodies_[a] = bodies_[a + 1];
    intrusions_[a] = intrusions_[a + 1];
    part_stamps_[a] = part_stamps_[a + 1];
  }
  --count_;
}

void PeopleTracks::forget_ghosts(int id, const Vec3& centre, double stamp_s) noexcept {
  for (int k = count_ - 1; k >= 0; --k) {
    const Track& t = tracks_[static_cast<std::size_t>(k)];
    Vec3 c;
    if (t.ghost && t.id == id && torso_centre(bodies_[static_cast<std::size_t>(k)], c) &&
        within_reach(c, centre, stamp_s - t.stamp_s))
      remove_track(k);
  }
}

void PeopleTracks::see(int id, const PersonPrimitives* primitives, double stamp_s,
                       const PersonIntrusions* intrusions) noexcept {
  newest_frame_s_ = std::max(newest_frame_s_, stamp_s);
  int k = live_track(id);
  if (k < 0) {
    int live = 0;
    for (int j = 0; j < count_; ++j) live += tracks_[static_cast<std::size_t>(j)].ghost ? 0 : 1;
    if (live == max_people_ || count_ == static_cast<int>(tracks_.size())) {
      ++too_many_;
      refused_ = true;
      return;
    }
    // Someone new: known from this frame on, or unknown from it (then their
    // age grows from it, as a known person's from their last good frame).
    k = count_++;
    tracks_[static_cast<std::size_t>(k)] = Track{id, stamp_s, false, false};
  }
  if (primitives == nullptr) {
    ++unknown_frames_;  // the last good primitives stay, and age
    return;
  }
  {
    const Track& track = tracks_[static_cast<std::size_t>(k)];
    if (!(stamp_s >= track.stamp_s) && track.good) return;  // older than what the track has
  }
  Vec3 centre, was;
  const bool has_centre = torso_centre(*primitives, centre);
  const Track track = tracks_[static_cast<std::size_t>(k)];
  if (track.good && has_centre && torso_centre(bodies_[static_cast<std::size_t>(k)], was) &&
      !within_reach(was, centre, stamp_s - track.stamp_s)) {
    // Another body under the same id: the one it came back to, or a new
    // track; the body it leaves stays as a ghost, its data ageing.
    ++identity_jumps_;
    int back = -1;
    for (int j = 0; j < count_ && back < 0; ++j) {
      const Track& g = tracks_[static_cast<std::size_t>(j)];
      Vec3 c;
      if (g.ghost && g.id == id && torso_centre(bodies_[static_cast<std::size_t>(j)], c) &&
          within_reach(c, centre, stamp_s - g.stamp_s))
        back = j;
    }
    if (back < 0 && count_ == static_cast<int>(tracks_.size())) {
      ++too_many_;  // no room for both bodies: unknown until a full list fits
      refused_ = true;
      return;
    }
    tracks_[static_cast<std::size_t>(k)].ghost = true;
    if (back >= 0) {
      tracks_[static_cast<std::size_t>(back)].ghost = false;
      k = back;
    } else {
      k = count_++;
      tracks_[static_cast<std::size_t>(k)] = Track{id, stamp_s, false, false};
    }
  }
  const auto a = static_cast<std::size_t>(k);
  const bool had = tracks_[a].good && !tracks_[a].ghost;
  for (std::size_t slot = 0; slot < static_cast<std::size_t>(per_person_); ++slot) {
    const double c = intrusions != nullptr ? (*intrusions)[slot] : 0.0;
    // A part unseen in this frame: as last seen, while that is the tighter bound.
    if (c > 0.0 && had && kJumpSpeedMps * (stamp_s - part_stamps_[a][slot]) < c &&
        intrusions_[a][slot] <= 0.0)
      continue;
    bodies_[a][slot] = (*primitives)[slot];
    intrusions_[a][slot] = c;
    part_stamps_[a][slot] = stamp_s;
  }
  tracks_[a].stamp_s = stamp_s;
  tracks_[a].good = true;
  ++tracks_[a].good_frames;
  if (has_centre) forget_ghosts(id, centre, stamp_s);
  rebuild();
}

void PeopleTracks::keep_only(std::span<const int> ids, double stamp_s) noexcept {
  newest_frame_s_ = std::max(newest_frame_s_, stamp_s);
  for (int k = count_ - 1; k >= 0; --k)
    if (std::find(ids.begin(), ids.end(), tracks_[static_cast<std::size_t>(k)].id) == ids.end())
      remove_track(k);
  // Everyone listed fits: a refused person is no longer in view untracked.
  refused_ = static_cast<int>(ids.size()) > max_people_;
  rebuild();
}

void PeopleTracks::see_frame(const TrackerFrame& frame, const PersonModel& model,
                             double stamp_s) noexcept {
  DANGERFIELD_ASSERT(model.primitives() == per_person_,
                     "PeopleTracks::see_frame: a model of primitives_per_person() primitives");
  frame_ids_.clear();
  for (const Skeleton& body : frame.bodies) {
    if (frame_ids_.size() == frame_ids_.capacity()) {
      ++too_many_;  // more bodies than could ever be tracked
      refused_ = true;
      break;
    }
    const bool ok = model.to_primitives(body, scratch_, &scratch_c_);
    see(body.person, ok ? &scratch_ : nullptr, stamp_s, &scratch_c_);
    frame_ids_.push_back(body.person);
  }
  if (frame.lists_everyone) {
    const bool cut = frame_ids_.size() < frame.bodies.size();
    keep_only(frame_ids_, stamp_s);
    refused_ = refused_ || cut;
  }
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
    const PersonPrimitives& body = bodies_[static_cast<std::size_t>(k)];
    for (int slot = 0; slot < per_person_; ++slot) {
      obstacles_.push_back(body[static_cast<std::size_t>(slot)]);  // within the reserved capacity
      owner_.push_back(k);
    }
  }
}

std::span<const Obstacle> PeopleTracks::obstacles() const noexcept { return obstacles_; }

std::span<const ObstacleInfo> PeopleTracks::obstacle_info(double now_s,
                                                          std::span<const int> on_tool_ids) noexcept {
  info_.clear();
  for (std::size_t j = 0; j < owner_.size(); ++j) {
    const auto k = static_cast<std::size_t>(owner_[j]);
    const Track& t = tracks_[k];
    const bool on_tool =
        !t.ghost && std::find(on_tool_ids.begin(), on_tool_ids.end(), t.id) != on_tool_ids.end();
    const double age = age_of(static_cast<int>(j), now_s);
    info_.push_back({intrusions_[k][j % static_cast<std::size_t>(per_person_)],
                     std::isnan(age) ? std::numeric_limits<double>::infinity() : std::max(age, 0.0),
                     on_tool, t.good_frames == 1});
  }
  return info_;
}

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
  if (refused_ || t == nullptr) return std::numeric_limits<double>::infinity();
  const auto j = static_cast<std::size_t>(obstacle);
  const auto k = static_cast<std::size_t>(owner_[j]);
  return now_s - std::min(t->stamp_s, part_stamps_[k][j % static_cast<std::size_t>(per_person_)]);
}

double PeopleTracks::age_of_person(int id, double now_s) const noexcept {
  const int k = live_track(id);
  return refused_ || k < 0 ? std::numeric_limits<double>::infinity()
                           : now_s - tracks_[static_cast<std::size_t>(k)].stamp_s;
}

int PeopleTracks::person_of(int obstacle) const noexcept {
  const Track* t = track_of(obstacle);
  return t == nullptr ? -1 : t->id;
}

int PeopleTracks::nearest_hand(const Vec3& point, double within_m) const noexcept {
  int best = -1;
  double best_d = within_m;
  for (int k = 0; k < count_; ++k) {
    const Track& t = tracks_[static_cast<std::size_t>(k)];
    if (!t.good || t.ghost) continue;
    // The forearms (slots 1 and 3) end at the hands.
    for (const std::size_t slot : {std::size_t{1}, std::size_t{3}}) {
      const auto* arm = std::get_if<Capsule>(&bodies_[static_cast<std::size_t>(k)][slot]);
      if (arm == nullptr) continue;
      const double d = (arm->axis.b - point).norm();
      if (d <= best_d) {
        best_d = d;
        best = t.id;
      }
    }
  }
  return best;
}

}  // namespace dangerfield
