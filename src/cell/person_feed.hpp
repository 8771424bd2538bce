// The tracker's side of the cell loop: a thread that receives the skeleton
// stream, turns its frames into tracks (PeopleTracks) and hands the newest
// to the loop without blocking it.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/drivers/skeleton_receiver.hpp"
#include "dangerfield/person.hpp"

namespace dangerfield::cell {

// Everyone the tracker reports, as tracks (PeopleTracks), handed from the
// tracker thread. Copying one into another of the same max_people does not
// allocate (every vector within the capacity it was made with).
struct PersonSlot {
  PersonSlot(int max_people, int per_person) : people(max_people, per_person) {}
  PeopleTracks people;  // stamps: arrival minus the tracker's latency (loop clock)
  drivers::SkeletonReceiverCounters counters;
  long unknown = 0;  // frames naming a person with nothing usable
};

class PersonFeed {
 public:
  PersonFeed(const TrackerConfig& c, std::chrono::steady_clock::time_point t0)
      : receiver_(c.bind, c.allowed, c.layout, 8192, c.max_people),
        model_(c.layout, c.joints, c.radii, c.min_confidence, c.parts),
        latency_s_(c.latency_s),
        t0_(t0),
        slot_(c.max_people, model_.primitives()),
        thread_([this] { loop(); }) {}
  ~PersonFeed() {
    quit_ = true;
    thread_.join();
  }
  std::uint16_t port() const noexcept { return receiver_.port(); }
  int max_people() const noexcept { return slot_.people.max_people(); }
  int per_person() const noexcept { return slot_.people.primitives_per_person(); }
  // The newest slot, unless the tracker thread holds it right now. Real-time
  // safe for a slot made with max_people().
  bool take(PersonSlot& out) noexcept {
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return false;
    out = slot_;
    return true;
  }

 private:
  void loop() {
    while (!quit_) {
      if (!receiver_.wait(0.02) || receiver_.poll() == 0) {
        const std::lock_guard<std::mutex> lock(mutex_);
        slot_.counters = receiver_.counters();
        continue;
      }
      const double now =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
      const std::lock_guard<std::mutex> lock(mutex_);
      for (const TrackerFrame& frame : receiver_.received())
        slot_.people.see_frame(frame, model_, now - latency_s_);
      slot_.unknown = slot_.people.unknown_frames();
      slot_.counters = receiver_.counters();
    }
  }

  drivers::SkeletonReceiver receiver_;
  PersonModel model_;
  double latency_s_;
  std::chrono::steady_clock::time_point t0_;
  std::mutex mutex_;
  PersonSlot slot_;
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

}  // namespace dangerfield::cell
