// Goal achievement and the slow-down near a person for chosen gains: how the
// defaults in docs/generator.md were compared.
//   goal_sweep [k_p=..] [k_o=..] [k_d=..] [position_saturation=..]
//              [orientation_saturation=..] [alpha=..] [alpha_gradient=..]
//              [beta=..] [beta_speed=..] [max_brake=..] [pairs=200]
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "dangerfield/io/robot_loader.hpp"
#include "goal_trials.hpp"

int main(int argc, char** argv) {
  using namespace dangerfield;
  GeneratorParams p;
  GeneratorGains& g = p.gains;
  double pairs = 200;
  const std::map<std::string, double*> keys = {
      {"k_p", &g.k_p},
      {"k_o", &g.k_o},
      {"k_d", &g.k_d},
      {"position_saturation", &g.position_saturation},
      {"orientation_saturation", &g.orientation_saturation},
      {"alpha", &g.alpha},
      {"alpha_gradient", &g.alpha_gradient},
      {"beta", &g.beta},
      {"beta_speed", &g.beta_speed},
      {"max_brake", &g.max_brake},
      {"pairs", &pairs}};
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto eq = arg.find('=');
    const auto it = keys.find(arg.substr(0, eq));
    char* end = nullptr;
    const double v = eq == std::string::npos ? 0.0 : std::strtod(arg.c_str() + eq + 1, &end);
    if (it == keys.end() || end == nullptr || *end != '\0') {
      std::fprintf(stderr, "goal_sweep: '%s': expected NAME=NUMBER with NAME one of", argv[i]);
      for (const auto& [name, _] : keys) std::fprintf(stderr, " %s", name.c_str());
      std::fprintf(stderr, "\n");
      return 2;
    }
    *it->second = v;
  }
  try {
    p.validate();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "goal_sweep: %s\n", e.what());
    return 2;
  }
  std::printf(
      "k_p %g  k_o %g  k_d %g  saturation %g m, %g rad  alpha %g/%g  beta %g/%g/%g  "
      "(%d pairs)\n",
      g.k_p, g.k_o, g.k_d, g.position_saturation, g.orientation_saturation, g.alpha,
      g.alpha_gradient, g.beta, g.beta_speed, g.max_brake, static_cast<int>(pairs));
  const RobotModel model = io::load_robot("irb140");
  testing::run_goal_trials(model, p, static_cast<int>(pairs), 5).print();
  testing::pass_by_person(model, p, true).print(testing::pass_by_person(model, p, false));
  return 0;
}
