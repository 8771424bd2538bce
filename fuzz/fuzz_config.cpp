// libFuzzer: the scenario, cell and campaign file readers (strict YAML), the
// first byte choosing which. Whatever the bytes, the readers return a
// validated configuration or throw ConfigError: never a crash, a hang or
// another error. A campaign that loads makes episodes that are valid
// scenarios, their draws inside the distributions' box.
#include <cstdlib>
#include <string>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/io/config_error.hpp"
#include "dangerfield/sim/campaign.hpp"
#include "dangerfield/sim/simulator.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  // Relative files (static obstacles, replays) resolve next to the shipped scenarios.
  const std::string file = std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/fuzz.yaml";
  try {
    if (data[0] % 3 == 1) {
      (void)dangerfield::cell::parse_cell_config(text, file);
    } else if (data[0] % 3 == 0) {
      (void)dangerfield::sim::parse_scenario(text, file);
    } else {
      namespace sim = dangerfield::sim;
      const std::string dir = std::string(DANGERFIELD_SOURCE_DIR) + "/campaigns";
      const sim::Campaign c = sim::parse_campaign(text, dir + "/fuzz.yaml");
      sim::CampaignBaseline b;  // as if every controller's cycle took 20 s
      b.nominal_cycle_s = 20.0;
      b.cycle_time_s.assign(c.controllers.size(), 20.0);
      for (long k = 0; k < 2; ++k) {
        const sim::EpisodeDraw d = sim::draw_episode(c, k);
        if (sim::snap_draw(c, d.x) != d.x) std::abort();  // a draw outside the box
        try {
          (void)sim::parse_scenario(sim::episode_scenario_yaml(c, b, d, c.controllers.front(), dir),
                                    dir + "/ep.yaml");
        } catch (const dangerfield::io::ConfigError&) {
          std::abort();  // a campaign that loads made an invalid episode
        }
      }
    }
  } catch (const dangerfield::io::ConfigError&) {
    // Rejected with file, line and key: fine.
  }
  return 0;
}
