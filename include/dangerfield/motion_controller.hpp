// What moves the arm while the task runs: one interface, MotionController,
// the four controllers behind it (src/controllers/) and one registry of them
// by name. The Supervisor owns the states, limits, faults and the task; its
// controller says how a RUNNING cycle moves towards the waypoint, how fast
// that was (the speed scale), and how it wants the rest of the supervisor
// set up (the generator's parameters, the field's growth, SSM's monitor).
// docs/architecture.md has the checklist of a fifth controller.
#pragma once

#include <memory>
#include <span>

#include "dangerfield/supervisor.hpp"

namespace dangerfield {

/// One RUNNING (or DONE) cycle's work, made by the Supervisor: the
/// generator's input is filled (target, gamma, people, growth, SSM terms).
struct MotionStep {
  const SupervisorInput& in;
  const Waypoint& waypoint;
  const SupervisorParams& params;
  TrajectoryGenerator& generator;
  GeneratorInput& generator_input;
  /// Each obstacle's info, or empty where SupervisorInput's does not fit.
  std::span<const ObstacleInfo> obstacle_info;
  /// The Supervisor's SSM monitor (uses_ssm_monitor()), else null.
  SsmEvaluator* ssm = nullptr;
  double speed_scale = 1.0;  ///< Out: the step's scale of the nominal speed, in [0, 1].
};

/// A controller. One instance per Supervisor (it may keep state between
/// cycles); setup() before the first step.
class MotionController {
 public:
  virtual ~MotionController() = default;
  /// Its name in the files ("danger_field", "ssm", ...).
  virtual const char* name() const noexcept = 0;
  /// It follows straight lines in joint space: every waypoint a joint goal
  /// (controller_task_problem()).
  virtual bool needs_joint_goals() const noexcept = 0;
  /// The field above df_sup suspends the task (the path controllers scale
  /// their speed instead, and never suspend).
  virtual bool suspends_on_field() const noexcept = 0;
  /// The growth speed (m/s) of SupervisorParams::kAutoGrowth: how fast a
  /// person may have come while their data aged, for the field.
  virtual double auto_growth_speed_mps() const noexcept = 0;
  /// The generator's parameters under this controller (danger_field+ssm
  /// turns the SSM guard on). Setup.
  virtual GeneratorParams generator_params(GeneratorParams p) const = 0;
  /// The Supervisor keeps an SSM monitor for it (MotionStep::ssm, the check
  /// of a person first seen inside S_p).
  virtual bool uses_ssm_monitor() const noexcept = 0;
  /// Guarded by SSM while it runs on the field: resumed on SSM's terms, and
  /// suspended by a push only (SupervisorParams::ssm_resume, ssm_suspend).
  virtual bool guards_with_ssm() const noexcept = 0;
  /// Periods until a velocity planned now is the reference's (SSM's T_r):
  /// 1 for the generator's step, 2 for a path planned before it.
  virtual int reaction_periods() const noexcept = 0;
  /// Sizes its workspace for the model (setup: allocates).
  virtual void setup(const RobotModel& model) = 0;
  /// A move to the waypoint begins from the reference q (rad). Real-time safe.
  virtual void begin_move(const VecX& q) noexcept { (void)q; }
  /// One period towards s.waypoint: the generator's update, the scale in
  /// s.speed_scale. Real-time safe.
  virtual GeneratorStatus step(MotionStep& s, GeneratorOutput& g) noexcept = 0;
  /// The cycle's speed scale after the generator's step of any state, g its
  /// output; stepped: the scale of step() this cycle (1 when it did not run).
  virtual double speed_scale(const GeneratorOutput& g, double stepped) const noexcept {
    (void)g;
    return stepped;
  }
  /// zone_stop's zone (kClear for the others).
  virtual Zone zone() const noexcept { return Zone::kClear; }
};

/// One controller of the registry: its name and its factory.
struct ControllerEntry {
  const char* name;
  std::unique_ptr<MotionController> (*make)();
};
/// The registry, each at its Controller's index. Real-time safe.
std::span<const ControllerEntry> controller_registry() noexcept;
/// A new instance of controller c, set up for model (setup: allocates).
std::unique_ptr<MotionController> make_motion_controller(Controller c, const RobotModel& model);
/// c's shared instance, for its properties: never set up nor stepped.
/// Thread-safe; the first call allocates.
const MotionController& motion_controller(Controller c);

}  // namespace dangerfield
