// `danger_field` (the paper's generator, eqs. 5-7) and `danger_field+ssm`
// (the same under the SSM guard, GeneratorParams::ssm_guard): the
// generator's own step towards the waypoint, suspended by the field.
#include "controllers.hpp"

namespace dangerfield::controllers {
namespace {

class DangerFieldController : public MotionController {
 public:
  const char* name() const noexcept override { return "danger_field"; }
  bool needs_joint_goals() const noexcept override { return false; }
  bool suspends_on_field() const noexcept override { return true; }
  // ISO 13855's 1.6 m/s: the field is its only defence against latency.
  double auto_growth_speed_mps() const noexcept override { return 1.6; }
  GeneratorParams generator_params(GeneratorParams p) const override {
    p.ssm_guard = false;
    return p;
  }
  bool uses_ssm_monitor() const noexcept override { return false; }
  bool guards_with_ssm() const noexcept override { return false; }
  int reaction_periods() const noexcept override { return 1; }
  void setup(const RobotModel&) override {}
  GeneratorStatus step(MotionStep& s, GeneratorOutput& g) noexcept override {
    return s.generator.update(s.generator_input, g);
  }
  // The guard's scale of whichever step ran (suspended or stopped ones too).
  double speed_scale(const GeneratorOutput& g, double stepped) const noexcept override {
    return g.ssm.valid ? g.ssm.speed_scale : stepped;
  }
};

class DangerFieldSsmController : public DangerFieldController {
 public:
  const char* name() const noexcept override { return "danger_field+ssm"; }
  // The guard takes the data's age in T_r.
  double auto_growth_speed_mps() const noexcept override { return 0.0; }
  GeneratorParams generator_params(GeneratorParams p) const override {
    p.ssm_guard = true;
    return p;
  }
  bool uses_ssm_monitor() const noexcept override { return true; }
  bool guards_with_ssm() const noexcept override { return true; }
};

}  // namespace

std::unique_ptr<MotionController> make_danger_field() {
  return std::make_unique<DangerFieldController>();
}
std::unique_ptr<MotionController> make_danger_field_ssm() {
  return std::make_unique<DangerFieldSsmController>();
}

}  // namespace dangerfield::controllers
