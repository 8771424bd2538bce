// The simulator from an install: a shipped scenario stepped for a second.
#include <cstdio>

#include "dangerfield/sim/simulator.hpp"

int main() {
  using namespace dangerfield;
  const sim::Scenario sc = sim::load_scenario(std::string(DATA_DIR) + "/scenarios/two_people.yaml");
  sim::Simulation run(sc);
  while (run.t_s() < 1.0 && run.step()) {
  }
  std::printf("with_sim: %s stepped %ld periods, %s at %.3f s\n", sc.name.c_str(), run.steps(),
              to_string(run.last().state), run.last().t);
  return run.steps() == 250 ? 0 : 1;
}
