// The path controllers' straight line in joint space (controllers.hpp).
#include "controllers.hpp"

namespace dangerfield::controllers {

void PathController::setup(const RobotModel& model) {
  from_ = dir_ = qdd_ = qd_nominal_ = VecX::Zero(model.dof());
}

GeneratorStatus PathController::step(MotionStep& s, GeneratorOutput& g) noexcept {
  TrajectoryGenerator& generator = s.generator;
  const VecX& q = generator.q();
  const VecX& qd = generator.qd();
  // Off the line from from_ (a new session, a stop's brake): start a new
  // line from the reference, braking the velocity across it.
  dir_ = s.waypoint.q - from_;
  double length = dir_.norm();
  if (length > 0.0) dir_ /= length;
  const double along = (q - from_).dot(dir_);
  if (((q - from_) - along * dir_).norm() > 1e-9) {
    from_ = q;
    dir_ = s.waypoint.q - q;
    length = dir_.norm();
    if (length > 0.0) dir_ /= length;
  }
  const double arc = length > 0.0 ? (q - from_).dot(dir_) : 0.0;
  const double arc_speed = qd.dot(dir_);
  const double h = generator.params().period_s;
  // The line's synchronised speed and deceleration (the supervisor's plan).
  const double speed = s.generator_input.joint_target.speed * generator.velocity_limit_scale();
  const double accel =
      s.generator_input.joint_target.deceleration / generator.params().gains.joint_braking_scale;
  // The scale, at the nominal velocity the step would have unscaled; the
  // kinematics at the reference are the generator's step's too.
  const RobotData& data = generator.kinematics_at_reference();
  const double nominal = nominal_path_speed(arc, length, speed, accel, h);
  qd_nominal_ = dir_ * nominal;
  s.speed_scale = scale(s, data, qd_nominal_);
  const double arc_accel = length > 0.0
                               ? path_acceleration_at(nominal, arc_speed, accel, s.speed_scale, h)
                               : -arc_speed / h;
  // Along the line, and whatever velocity is across it braked off.
  qdd_ = dir_ * arc_accel - (qd - arc_speed * dir_) / h;
  s.generator_input.commanded_qdd = &qdd_;
  const GeneratorStatus status = generator.update(s.generator_input, g);
  s.generator_input.commanded_qdd = nullptr;
  after_update(g);
  return status;
}

}  // namespace dangerfield::controllers
