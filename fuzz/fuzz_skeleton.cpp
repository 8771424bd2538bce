// libFuzzer: the skeleton stream parser (one datagram per frame), both forms:
// a one-person frame and a full list of bodies (the receiver's parser).
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "dangerfield/io/skeleton_json.hpp"

namespace {

// What it accepts is sane: sized for the layout, finite, confidences in [0, 1].
void check(const dangerfield::Skeleton& s, const dangerfield::SkeletonLayout& layout) {
  if (s.position.size() != layout.joints.size() || !std::isfinite(s.t_s)) std::abort();
  for (std::size_t i = 0; i < s.position.size(); ++i)
    if (!s.position[i].allFinite() || s.confidence[i] < 0.0 || s.confidence[i] > 1.0) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const dangerfield::SkeletonLayout layout = dangerfield::SkeletonLayout::nite15();
  constexpr int kMaxBodies = 6;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    check(dangerfield::io::parse_skeleton_json(text, layout, "fuzz", 0), layout);
  } catch (const dangerfield::io::ConfigError&) {
    // Rejected with a message: fine.
  }
  try {
    const dangerfield::TrackerFrame f =
        dangerfield::io::parse_tracker_frame(text, layout, "fuzz", 0, kMaxBodies);
    // At most kMaxBodies bodies, distinct ids >= 0, each sane; one body unless a list.
    if (f.bodies.size() > kMaxBodies || (!f.lists_everyone && f.bodies.size() != 1)) std::abort();
    for (std::size_t i = 0; i < f.bodies.size(); ++i) {
      check(f.bodies[i], layout);
      if (f.bodies[i].person < 0) std::abort();
      for (std::size_t j = 0; j < i; ++j)
        if (f.bodies[j].person == f.bodies[i].person) std::abort();
    }
  } catch (const dangerfield::io::ConfigError&) {
  }
  return 0;
}
