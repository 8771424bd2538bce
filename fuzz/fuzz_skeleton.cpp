// libFuzzer: the skeleton stream parser (one datagram per frame).
#include <cmath>
#include <cstdlib>
#include <string>

#include "dangerfield/io/skeleton_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const dangerfield::SkeletonLayout layout = dangerfield::SkeletonLayout::nite15();
  try {
    const dangerfield::Skeleton s = dangerfield::io::parse_skeleton_json(
        std::string(reinterpret_cast<const char*>(data), size), layout, "fuzz", 0);
    // What it accepts is sane: sized for the layout, finite, confidences in [0, 1].
    if (s.position.size() != layout.joints.size() || !std::isfinite(s.t_s)) std::abort();
    for (std::size_t i = 0; i < s.position.size(); ++i)
      if (!s.position[i].allFinite() || s.confidence[i] < 0.0 || s.confidence[i] > 1.0)
        std::abort();
  } catch (const dangerfield::io::ConfigError&) {
    // Rejected with a message: fine.
  }
  return 0;
}
