// libFuzzer: the Net F/T RDT record parser and the count conversion.
#include <cmath>
#include <cstdlib>

#include "dangerfield/drivers/netft.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dangerfield::drivers;
  RdtRecord r;
  const bool ok = parse_rdt_record(data, size, r);
  if (ok != (size == kRdtRecordSize)) std::abort();
  if (ok && !rdt_wrench(r, FtCalibration{}).allFinite()) std::abort();
  return 0;
}
