// libFuzzer: the RTDE codec on arbitrary byte streams (run under ASan + UBSan):
// the package splitter, the state and input parsers, the setup reply and
// text message readers.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "dangerfield/drivers/rtde.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dangerfield::drivers;
  if (size == 0) return 0;
  rtde::Stream stream;
  // The rest fed in chunks of the first byte's size, as TCP may cut them.
  const std::size_t chunk = 1 + data[0] % 64;
  ++data;
  --size;
  std::size_t at = 0;
  while (at < size) {
    const std::size_t n = std::min<std::size_t>({chunk, size - at, stream.room()});
    if (n == 0) std::abort();  // the splitter must always make room
    std::memcpy(stream.space(), data + at, n);
    stream.commit(n);
    at += n;
    rtde::Package p;
    for (;;) {
      const rtde::Stream::Next next = stream.next(p);
      if (next == rtde::Stream::Next::kBroken) return 0;  // the stream is dropped
      if (next == rtde::Stream::Next::kNone) break;
      if (p.size + rtde::kHeaderBytes > rtde::kMaxPackageBytes) std::abort();
      rtde::State s;
      if (rtde::parse_state(p, 1, s) == rtde::Parse::kOk) {
        // What it accepts is sane: finite values.
        if (!std::isfinite(s.timestamp_s) || !std::isfinite(s.speed_scaling)) std::abort();
        for (double q : s.actual_q)
          if (!std::isfinite(q)) std::abort();
      }
      std::int32_t keepalive = 0;
      double q[rtde::kJoints];
      if (rtde::parse_inputs(p, 2, &keepalive, q) == rtde::Parse::kOk)
        for (double v : q)
          if (!std::isfinite(v)) std::abort();
      std::uint8_t id = 0;
      std::string_view types, message, source;
      if (rtde::parse_setup_reply(p, &id, &types) && types.size() + 1 != p.size) std::abort();
      std::uint8_t level = 0;
      if (rtde::parse_text_message(p, &message, &source, &level) &&
          message.size() + source.size() + 3 != p.size)
        std::abort();
    }
  }
  return 0;
}
