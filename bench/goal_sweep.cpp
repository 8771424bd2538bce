// Goal achievement of the generator for chosen gains: how the defaults in
// docs/generator.md were compared.
//   goal_sweep [k_p k_o k_d position_saturation orientation_saturation [pairs]]
#include <cstdio>
#include <cstdlib>

#include "dangerfield/io/robot_loader.hpp"
#include "goal_trials.hpp"

int main(int argc, char** argv) {
  using namespace dangerfield;
  GeneratorParams p;
  double* gains[] = {&p.gains.k_p, &p.gains.k_o, &p.gains.k_d, &p.gains.position_saturation,
                     &p.gains.orientation_saturation};
  for (int i = 0; i < 5 && i + 1 < argc; ++i) *gains[i] = std::strtod(argv[i + 1], nullptr);
  const int pairs = argc > 6 ? std::atoi(argv[6]) : 200;
  try {
    p.validate();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "goal_sweep: %s\n", e.what());
    return 2;
  }
  std::printf("k_p %g  k_o %g  k_d %g  saturation %g m, %g rad  (%d pairs)\n", p.gains.k_p,
              p.gains.k_o, p.gains.k_d, p.gains.position_saturation, p.gains.orientation_saturation,
              pairs);
  testing::run_goal_trials(io::load_robot("irb140"), p, pairs, 5).print();
  return 0;
}
