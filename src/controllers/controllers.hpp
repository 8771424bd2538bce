// The controllers' factories (controller_registry() lists them) and the
// path controllers' shared motion.
#pragma once

#include "dangerfield/motion_controller.hpp"

namespace dangerfield::controllers {

std::unique_ptr<MotionController> make_danger_field();
std::unique_ptr<MotionController> make_danger_field_ssm();
std::unique_ptr<MotionController> make_ssm();
std::unique_ptr<MotionController> make_zone_stop();

// The path controllers' motion (docs/ssm.md): a straight line in joint
// space from where the move began to the waypoint, followed at the nominal
// speed scaled by scale() each cycle, whatever velocity is across it braked off.
class PathController : public MotionController {
 public:
  bool needs_joint_goals() const noexcept override { return true; }
  bool suspends_on_field() const noexcept override { return false; }
  // SSM takes the data's age in T_r (ssm); zones do not use the field.
  double auto_growth_speed_mps() const noexcept override { return 0.0; }
  GeneratorParams generator_params(GeneratorParams p) const override {
    p.ssm_guard = false;
    return p;
  }
  bool guards_with_ssm() const noexcept override { return false; }
  // The path is planned before the generator's step: one period more.
  int reaction_periods() const noexcept override { return 2; }
  void setup(const RobotModel& model) override;
  void begin_move(const VecX& q) noexcept override { from_ = q; }
  GeneratorStatus step(MotionStep& s, GeneratorOutput& g) noexcept override;

 protected:
  // The scale in [0, 1] of the nominal joint velocity qd (rad/s), data the
  // kinematics at the reference (frames, tool and link Jacobians).
  virtual double scale(MotionStep& s, const RobotData& data, const VecX& qd) noexcept = 0;
  // After the generator's step, before step() returns.
  virtual void after_update(GeneratorOutput& g) noexcept { (void)g; }

 private:
  VecX from_, dir_, qdd_, qd_nominal_;
};

}  // namespace dangerfield::controllers
