// libFuzzer: the scenario and cell file readers (strict YAML), the first byte
// choosing which. Whatever the bytes, the readers return a validated
// configuration or throw ConfigError: never a crash, a hang or another error.
#include <cstdlib>
#include <string>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/io/config_error.hpp"
#include "dangerfield/sim/simulator.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  // Relative files (static obstacles, replays) resolve next to the shipped scenarios.
  const std::string file = std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/fuzz.yaml";
  try {
    if (data[0] & 1)
      (void)dangerfield::cell::parse_cell_config(text, file);
    else
      (void)dangerfield::sim::parse_scenario(text, file);
  } catch (const dangerfield::io::ConfigError&) {
    // Rejected with file, line and key: fine.
  }
  return 0;
}
