// `ssm`: the task's nominal path, its speed scaled each cycle to the largest
// with S >= S_p for every pair (ISO/TS 15066 speed and separation monitoring).
#include "controllers.hpp"

namespace dangerfield::controllers {
namespace {

class SsmController : public PathController {
 public:
  const char* name() const noexcept override { return "ssm"; }
  bool uses_ssm_monitor() const noexcept override { return true; }

 protected:
  double scale(MotionStep& s, const RobotData& data, const VecX& qd) noexcept override {
    result_ = SsmResult{};
    if (s.in.obstacles.empty()) return 1.0;
    if (s.ssm == nullptr || !s.ssm->measure(data, s.in.obstacles)) return 0.0;
    s.ssm->evaluate(s.in, data, qd, result_);
    return result_.speed_scale;
  }
  // The step's SSM is the path's, not the generator's (it has no guard).
  void after_update(GeneratorOutput& g) noexcept override { g.ssm = result_; }

 private:
  SsmResult result_;
};

}  // namespace

std::unique_ptr<MotionController> make_ssm() { return std::make_unique<SsmController>(); }

}  // namespace dangerfield::controllers
