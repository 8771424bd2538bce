// libFuzzer: the EGM codec on arbitrary datagrams (run under ASan + UBSan).
#include <cmath>
#include <cstdlib>

#include "dangerfield/drivers/egm.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dangerfield::drivers;
  static EgmCodec current(EgmForceLayout::kCurrent), legacy(EgmForceLayout::kLegacy);
  for (EgmCodec* codec : {&current, &legacy}) {
    EgmRobotState s;
    if (codec->parse(data, size, s) != EgmParse::kOk) continue;
    // What it accepts is sane: a joint count in range, finite values.
    if (s.joints <= 0 || s.joints > kEgmMaxJoints) std::abort();
    for (int k = 0; k < s.joints; ++k)
      if (!std::isfinite(s.q_rad[static_cast<std::size_t>(k)])) std::abort();
    if (s.has_force)
      for (double f : s.force)
        if (!std::isfinite(f)) std::abort();
  }
  return 0;
}
