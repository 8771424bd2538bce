#include "dangerfield/supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

#include "dangerfield/motion_controller.hpp"
#include "require.hpp"

namespace dangerfield {
namespace {

using detail::require;
using detail::require_in;

TransitionReason reason_of(GeneratorStatus s) noexcept {
  switch (s) {
    case GeneratorStatus::kTooManyObstacles:
      return TransitionReason::kTooManyObstacles;
    case GeneratorStatus::kTrackingError:
      return TransitionReason::kTrackingError;
    case GeneratorStatus::kLimitInfeasible:
      return TransitionReason::kLimit;
    default:
      return TransitionReason::kInvalidInput;
  }
}

}  // namespace

const char* to_string(SupervisorState state) noexcept {
  switch (state) {
    case SupervisorState::kStarting:
      return "STARTING";
    case SupervisorState::kRunning:
      return "RUNNING";
    case SupervisorState::kSuspended:
      return "SUSPENDED";
    case SupervisorState::kProtectiveStop:
      return "PROTECTIVE_STOP";
    case SupervisorState::kDone:
      return "DONE";
  }
  return "UNKNOWN";
}

const char* to_string(Controller controller) noexcept {
  const auto registry = controller_registry();
  const auto i = static_cast<std::size_t>(controller.index());
  return i < registry.size() ? registry[i].name : "?";
}

bool controller_from_string(std::string_view name, Controller& out) noexcept {
  const auto registry = controller_registry();
  for (std::size_t i = 0; i < registry.size(); ++i)
    if (name == registry[i].name) {
      out = Controller::at(static_cast<int>(i));
      return true;
    }
  return false;
}

const char* to_string(SsmSuspend s) noexcept { return s == SsmSuspend::kField ? "field" : "push"; }

bool ssm_suspend_from_string(std::string_view name, SsmSuspend& out) noexcept {
  for (const SsmSuspend s : {SsmSuspend::kField, SsmSuspend::kPush})
    if (name == to_string(s)) {
      out = s;
      return true;
    }
  return false;
}

std::vector<std::string> controller_names() {
  std::vector<std::string> names;
  for (const ControllerEntry& entry : controller_registry()) names.emplace_back(entry.name);
  return names;
}

std::string controller_task_problem(Controller c, const Task& task) {
  if (!motion_controller(c).needs_joint_goals()) return "";
  for (std::size_t i = 0; i < task.waypoints.size(); ++i)
    if (!task.waypoints[i].by_joints())
      return std::string("controller ") + to_string(c) +
             " follows straight lines in joint space: expected joint goals, but waypoint " +
             std::to_string(i) + " (" + task.waypoints[i].name +
             ") is kept Cartesian (attraction: cartesian)";
  return "";
}

std::string controller_name_list() {
  const std::vector<std::string> names = controller_names();
  std::string list;
  for (std::size_t i = 0; i < names.size(); ++i)
    list += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + names[i];
  return list;
}

const char* to_string(TransitionReason reason) noexcept {
  switch (reason) {
    case TransitionReason::kStarted:
      return "started from the measured state";
    case TransitionReason::kFieldAboveSup:
      return "danger field above DF_sup";
    case TransitionReason::kFieldBelowInf:
      return "danger field below DF_inf";
    case TransitionReason::kStaleObstacles:
      return "obstacle data older than max_blind_s (unknown person)";
    case TransitionReason::kInvalidInput:
      return "invalid input (NaN, Inf or malformed)";
    case TransitionReason::kTooManyObstacles:
      return "too many obstacle primitives";
    case TransitionReason::kTrackingError:
      return "measured joints far from the reference";
    case TransitionReason::kLimit:
      return "joint limits could not be kept";
    case TransitionReason::kRecovered:
      return "recovered: inputs valid, standstill, field low";
    case TransitionReason::kTaskComplete:
      return "task complete";
    case TransitionReason::kNewSession:
      return "new robot session: restarted from the measured state";
    case TransitionReason::kStopRequested:
      return "stop requested";
    case TransitionReason::kStaleForce:
      return "force reading stale (silent sensor)";
    case TransitionReason::kSessionMismatch:
      return "new robot session: measured joints far from the last reference";
    case TransitionReason::kStaticContact:
      return "a link touches a static obstacle";
    case TransitionReason::kClearOfStatic:
      return "guided clear of the static obstacles";
    case TransitionReason::kStalled:
      return "goal not reached: stalled";
    case TransitionReason::kFirstSeenInside:
      return "a person first seen inside S_p of the moving arm";
    case TransitionReason::kSsmClear:
      return "S >= S_p again, the field falling: resumed under the SSM guard";
    case TransitionReason::kPushEnded:
      return "the guiding hand let go: resumed under the SSM guard";
    case TransitionReason::kRobotStop:
      return "the robot's own safety system stopped it (protective or safeguard stop)";
  }
  return "unknown";
}

void Task::validate() const {
  require(!waypoints.empty(), "task", "at least one waypoint");
  require_in(cycles >= 1, "task", "cycles", "an integer >= 1", cycles);
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    const std::string where = "waypoint " + std::to_string(i) + " (" + w.name + ")";
    require_in(w.pose.translation().allFinite() && is_rotation(w.pose.linear()), where, "pose",
               "a finite position and a rotation matrix");
    require_in(std::isfinite(w.dwell_s) && w.dwell_s >= 0.0, where, "dwell_s",
               "a finite value >= 0 (s)", w.dwell_s);
    require_in(std::isfinite(w.tolerance_m) && w.tolerance_m > 0.0, where, "tolerance_m",
               "a finite value > 0 (m)", w.tolerance_m);
    require_in(std::isfinite(w.tolerance_rad) && w.tolerance_rad > 0.0, where, "tolerance_rad",
               "a finite value > 0 (rad)", w.tolerance_rad);
    require_in(std::isfinite(w.tolerance_joint_rad) && w.tolerance_joint_rad > 0.0, where,
               "tolerance_joint_rad", "a finite value > 0 (rad)", w.tolerance_joint_rad);
    require_in(w.q.allFinite(), where, "q", "finite joint values");
  }
}

void SupervisorParams::validate() const {
  require(std::isfinite(df_inf) && df_inf > 0.0, "df_inf", "a finite value > 0", df_inf);
  require(std::isfinite(df_sup) && df_sup > df_inf, "df_sup",
          "a finite value > df_inf = " + std::to_string(df_inf), df_sup);
  require(std::isfinite(min_suspension_s) && min_suspension_s >= 0.0, "min_suspension_s",
          "a finite value >= 0 (s)", min_suspension_s);
  require(std::isfinite(gamma_ramp_s) && gamma_ramp_s > 0.0, "gamma_ramp_s",
          "a finite value > 0 (s)", gamma_ramp_s);
  require(std::isfinite(max_obstacle_age_s) && max_obstacle_age_s > 0.0, "max_obstacle_age_s",
          "a finite value > 0 (s)", max_obstacle_age_s);
  require(std::isfinite(max_blind_s) && max_blind_s >= max_obstacle_age_s && max_blind_s <= 60.0,
          "max_blind_s",
          "a value in [max_obstacle_age_s = " + std::to_string(max_obstacle_age_s) + ", 60] (s)",
          max_blind_s);
  require(age_growth_mps == kAutoGrowth ||
              (std::isfinite(age_growth_mps) && age_growth_mps >= 0.0 && age_growth_mps <= 10.0),
          "age_growth_mps", "a value in [0, 10] (m/s), or left out (automatic)", age_growth_mps);
  require(std::isfinite(recovery_hold_s) && recovery_hold_s >= 0.0, "recovery_hold_s",
          "a finite value >= 0 (s)", recovery_hold_s);
  require(std::isfinite(standstill_speed) && standstill_speed > 0.0, "standstill_speed",
          "a finite value > 0", standstill_speed);
  require(log_capacity >= 1, "log_capacity", "an integer >= 1", log_capacity);
  zone.validate();
  require(stall_time_s > 0.0, "stall_time_s", "a value > 0 (s; inf for never)", stall_time_s);
  require(std::isfinite(stall_speed) && stall_speed > 0.0, "stall_speed", "a finite value > 0",
          stall_speed);
  require(std::isfinite(stall_clearance_m) && stall_clearance_m >= 0.0, "stall_clearance_m",
          "a finite value >= 0 (m)", stall_clearance_m);
  require(std::isfinite(stall_force_n) && stall_force_n > 0.0, "stall_force_n",
          "a finite value > 0 (N)", stall_force_n);
}

double SupervisorParams::growth_speed() const {
  return age_growth_mps >= 0.0 ? age_growth_mps
                               : motion_controller(controller).auto_growth_speed_mps();
}

Supervisor::Supervisor(const RobotModel& model, GeneratorParams generator, SupervisorParams params,
                       Task task)
    : params_((params.validate(), params)),
      task_((task.validate(), std::move(task))),
      controller_(make_motion_controller(params_.controller, model)),
      growth_speed_mps_(params_.growth_speed()),
      generator_(model, controller_->generator_params(generator)),
      gin_(generator_.make_input()),
      log_(static_cast<std::size_t>(params.log_capacity)),
      path_data_(model) {
  const int n = model.dof();
  person_df_.assign(static_cast<std::size_t>(std::max(generator_.params().max_obstacles, 1)), 0.0);
  ssm_terms_.resize(static_cast<std::size_t>(std::max(generator_.params().max_obstacles, 0)));
  growth_each_.resize(ssm_terms_.size());
  // The ssm controller's own monitor; danger_field+ssm's for its newcomers.
  if (controller_->uses_ssm_monitor())
    path_ssm_.emplace(model, generator_.params().ssm, generator_.acceleration_bounds(),
                      generator_.params().max_obstacles);
  first_terms_.resize(ssm_terms_.size());
  rest_qd_ = VecX::Zero(n);
  // The path controllers follow lines in joint space: joint goals only.
  if (const std::string problem = controller_task_problem(params_.controller, task_);
      !problem.empty())
    throw Error("controller", problem);
  // Joint goals: the right size and inside the bounds the references keep.
  const VecX& lo = generator_.lower_bounds();
  const VecX& hi = generator_.upper_bounds();
  for (std::size_t i = 0; i < task_.waypoints.size(); ++i) {
    const Waypoint& w = task_.waypoints[i];
    if (!w.by_joints()) continue;
    const std::string where = "waypoint " + std::to_string(i) + " (" + w.name + ")";
    require_in(w.q.size() == model.dof(), where, "q", std::to_string(model.dof()) + " joint values",
               static_cast<double>(w.q.size()));
    for (int k = 0; k < model.dof(); ++k)
      require_in(w.q[k] >= lo[k] && w.q[k] <= hi[k], where, "q",
                 "joint " + model.joints()[static_cast<std::size_t>(k)].name + " in [" +
                     std::to_string(lo[k]) + ", " + std::to_string(hi[k]) +
                     "] (the limits less position_margin)",
                 w.q[k]);
  }
}

Supervisor::~Supervisor() = default;
Supervisor::Supervisor(Supervisor&&) noexcept = default;
Supervisor& Supervisor::operator=(Supervisor&&) noexcept = default;

bool Supervisor::push_suspends() const noexcept {
  return controller_->guards_with_ssm() && params_.ssm_suspend == SsmSuspend::kPush;
}

SupervisorInput Supervisor::make_input() const {
  SupervisorInput in;
  in.measured_q = VecX::Zero(generator_.model().dof());
  in.measured_qd = VecX::Zero(generator_.model().dof());
  return in;
}

SupervisorOutput Supervisor::make_output() const {
  SupervisorOutput out;
  out.generator = generator_.make_output();
  return out;
}

SupervisorOutput Supervisor::make_output(std::span<const Obstacle> static_obstacles) const {
  SupervisorOutput out;
  out.generator = generator_.make_output(static_obstacles);
  return out;
}

bool Supervisor::stopped() const noexcept {
  return stop_requested_ && state_ == SupervisorState::kProtectiveStop &&
         (!generator_.initialised() ||
          generator_.qd().cwiseAbs().maxCoeff() <= params_.standstill_speed);
}

bool Supervisor::pop_transition(Transition& out) noexcept {
  if (log_size_ == 0) return false;
  out = log_[log_head_];
  log_head_ = (log_head_ + 1) % log_.size();
  --log_size_;
  return true;
}

void Supervisor::transition(double t, SupervisorState to, TransitionReason reason, double df,
                            const char* detail) noexcept {
  ++total_;
  // A dwell interrupted: it pauses, with the time it has done.
  if (state_ == SupervisorState::kRunning && dwelling_ && !dwell_paused_ &&
      (to == SupervisorState::kSuspended || to == SupervisorState::kProtectiveStop)) {
    dwell_done_s_ += t - dwell_start_;
    dwell_paused_ = true;
    dwell_held_ = true;
  }
  if (log_size_ < log_.size()) {
    Transition& tr = log_[(log_head_ + log_size_++) % log_.size()];
    tr = {t, state_, to, reason, df, cycle_, waypoint_};
    if (detail != nullptr) std::snprintf(tr.detail, sizeof tr.detail, "%s", detail);
  } else {
    ++dropped_;
  }
  state_ = to;
}

void Supervisor::count_fault(TransitionReason reason) noexcept {
  switch (reason) {
    case TransitionReason::kStaleObstacles:
      ++faults_.stale_obstacles;
      break;
    case TransitionReason::kTooManyObstacles:
      ++faults_.too_many_obstacles;
      break;
    case TransitionReason::kTrackingError:
      ++faults_.tracking_error;
      break;
    case TransitionReason::kLimit:
      ++faults_.limit;
      break;
    case TransitionReason::kStaleForce:
      ++faults_.stale_force;
      break;
    case TransitionReason::kSessionMismatch:
      ++faults_.session_mismatch;
      break;
    case TransitionReason::kStaticContact:
      ++faults_.static_contact;
      break;
    case TransitionReason::kStalled:
      ++faults_.stalled;
      break;
    case TransitionReason::kFirstSeenInside:
      ++faults_.first_seen_inside;
      break;
    case TransitionReason::kRobotStop:
      ++faults_.robot_stop;
      break;
    default:
      ++faults_.invalid_input;
      break;
  }
}

void Supervisor::enter_fault(double t, TransitionReason reason, double df,
                             const char* detail) noexcept {
  // Where to return after recovery; a suspension keeps the state it interrupted.
  if (state_ != SupervisorState::kSuspended)
    resume_to_ =
        state_ == SupervisorState::kDone ? SupervisorState::kDone : SupervisorState::kRunning;
  inputs_were_valid_ = false;
  acknowledged_ = false;
  transition(t, SupervisorState::kProtectiveStop, reason, df, detail);
}

void Supervisor::start_ramp(double t) noexcept {
  ramp_start_ = t;
  // Dwell is work: an interrupted dwell goes on where it stopped if the arm
  // stayed within the waypoint's tolerances; else (it was guided or pushed
  // off) the waypoint is approached again.
  if (dwell_paused_ && dwell_held_) {
    dwell_start_ = t;
  } else {
    if (dwell_paused_) dwell_lost_s_ += dwell_done_s_;
    dwelling_ = false;
    dwell_done_s_ = 0.0;
  }
  dwell_paused_ = false;
  plan_move();
}

bool Supervisor::within_waypoint() noexcept {
  const Waypoint& w = task_.waypoints[static_cast<std::size_t>(waypoint_)];
  const VecX& q = generator_.q();
  if (w.by_joints()) return (q - w.q).cwiseAbs().maxCoeff() <= w.tolerance_joint_rad;
  forward_kinematics(generator_.model(), path_data_, q);
  const TaskError e =
      task_error(tool_pose(generator_.model(), path_data_), w.pose, generator_.params().gains);
  return e.position_error <= w.tolerance_m && e.orientation_error <= w.tolerance_rad;
}

void Supervisor::plan_move() noexcept {
  stall_timing_ = false;
  controller_->begin_move(generator_.q());
  const Waypoint& w = task_.waypoints[static_cast<std::size_t>(waypoint_)];
  if (w.by_joints()) {
    gin_.joint_target.q = w.q;
    generator_.plan_joint_move(generator_.q(), w.q, gin_.joint_target);
  }
}

namespace {
// Appends printf-style text to a fixed buffer (never past its end).
template <std::size_t N, typename... Args>
void append(char (&buf)[N], const char* format, Args... args) noexcept {
  const std::size_t used = std::strlen(buf);
  if (used + 1 < N) std::snprintf(buf + used, N - used, format, args...);
}
}  // namespace

void Supervisor::check_stall(double t, const GeneratorOutput& g) noexcept {
  const bool still = generator_.qd().cwiseAbs().maxCoeff() <= params_.stall_speed;
  // A person near the arm, or a hand holding it, explains a stop.
  const bool explained = dwelling_ || gin_.gamma < 1.0 || speed_scale_ < 1.0 ||
                         !(g.min_clearance >= params_.stall_clearance_m) ||
                         !(gin_.h_ext.head<3>().norm() <= params_.stall_force_n);
  if (!still || explained) {
    stall_timing_ = false;
    return;
  }
  if (!stall_timing_) {
    stall_timing_ = true;
    still_since_ = t;
  }
  if (t - still_since_ < params_.stall_time_s) return;
  // Say where it stopped and what holds it.
  const Waypoint& w = task_.waypoints[static_cast<std::size_t>(waypoint_)];
  char detail[sizeof(Transition::detail)] = {};
  if (w.by_joints())
    append(detail, "stalled %.3g rad from waypoint %d (%s)", g.joint_error, waypoint_,
           w.name.c_str());
  else
    append(detail, "stalled %.3g m, %.3g rad from waypoint %d (%s)", g.position_error,
           g.orientation_error, waypoint_, w.name.c_str());
  const RobotModel& model = generator_.model();
  const VecX& q = generator_.q();
  int at_limit = 0;
  for (int k = 0; k < model.dof(); ++k) {
    const char* side = q[k] <= generator_.lower_bounds()[k] + 1e-3   ? "lower"
                       : q[k] >= generator_.upper_bounds()[k] - 1e-3 ? "upper"
                                                                     : nullptr;
    if (side == nullptr) continue;
    append(detail, "%s %s at its %s limit", at_limit++ == 0 ? ":" : ",",
           model.joints()[static_cast<std::size_t>(k)].name.c_str(), side);
  }
  if (at_limit == 0) append(detail, ": no joint at a limit (a singularity or an obstacle)");
  count_fault(TransitionReason::kStalled);
  enter_fault(t, TransitionReason::kStalled, g.df, detail);
  stall_stop_ = true;
}

double Supervisor::ramp_gamma(double t) const noexcept {
  // C1 smoothstep: gamma and its rate are continuous, so is qdd.
  const double tau = std::clamp((t - ramp_start_) / params_.gamma_ramp_s, 0.0, 1.0);
  return tau * tau * (3.0 - 2.0 * tau);
}

void Supervisor::advance_waypoint(double t, const GeneratorOutput& g) noexcept {
  const Waypoint& w = task_.waypoints[static_cast<std::size_t>(waypoint_)];
  const bool reached =
      w.by_joints() ? g.joint_error_max <= w.tolerance_joint_rad
                    : g.position_error <= w.tolerance_m && g.orientation_error <= w.tolerance_rad;
  if (!dwelling_ && reached) {
    dwelling_ = true;
    dwell_start_ = t;
    dwell_done_s_ = 0.0;
  }
  if (!dwelling_ || dwell_done_s_ + (t - dwell_start_) < w.dwell_s) return;
  dwelling_ = false;
  dwell_done_s_ = 0.0;
  if (waypoint_ + 1 < static_cast<int>(task_.waypoints.size())) {
    ++waypoint_;
    plan_move();
    return;
  }
  if (++cycles_completed_ < task_.cycles) {
    ++cycle_;
    waypoint_ = 0;
    plan_move();
    return;
  }
  transition(t, SupervisorState::kDone, TransitionReason::kTaskComplete,
             g.df);  // hold the last pose
}

void Supervisor::fill_generator_input(const SupervisorInput& in) noexcept {
  gin_.has_measured = in.has_measured;
  if (in.has_measured && in.measured_q.size() == gin_.measured_q.size() &&
      in.measured_qd.size() == gin_.measured_qd.size()) {
    gin_.measured_q = in.measured_q;
    gin_.measured_qd = in.measured_qd;
  } else if (in.has_measured) {
    gin_.measured_q.setConstant(std::numeric_limits<double>::quiet_NaN());  // reported as invalid
  }
  gin_.obstacles = in.obstacles;
  // SSM plans with each primitive's own age one period ahead, at least
  // max_obstacle_age_s (GeneratorInput::ssm_data_age_s): fresh data keep the
  // margin of the oldest fresh ones, older data (a tracker that lost its
  // frames) are the reachable set of their age. The field sees every person
  // as far as they may have come since the capture, up to max_blind_s.
  gin_.ssm_data_age_s = std::min(planning_age(in.obstacles_age_s), params_.max_blind_s);
  gin_.obstacle_growth_m = growth_of(in.obstacles_age_s);
  // Each primitive's own C and age for SSM (the guard's T_r; a path
  // controller's one period later) and the growth. A list of another size,
  // or a bad value, is invalid input: the generator refuses the mismatched span.
  const std::size_t n = in.obstacles.size();
  info_ok_ = in.obstacle_info.empty() || in.obstacle_info.size() == n;
  for (const ObstacleInfo& o : in.obstacle_info)
    info_ok_ = info_ok_ && std::isfinite(o.intrusion_m) && o.intrusion_m >= 0.0 &&
               o.age_s >= 0.0;  // +inf: unknown age (nothing may move toward it); NaN: invalid
  gin_.ssm_obstacles = {};
  gin_.obstacle_growth_each_m = {};
  // More obstacles than the workspace: the generator says so (kTooManyObstacles).
  if (!in.obstacle_info.empty() && n > 0 && n <= ssm_terms_.size()) {
    if (!info_ok_) {
      // A span of another size: the generator refuses it (kInvalidInput).
      gin_.ssm_obstacles = {ssm_terms_.data(), n == ssm_terms_.size() ? n - 1 : n + 1};
    } else {
      for (std::size_t j = 0; j < n; ++j) {
        const ObstacleInfo& o = in.obstacle_info[j];
        ssm_terms_[j] = SsmObstacleTerms{ssm_reaction_s(o.age_s), o.intrusion_m, false};
      }
      gin_.ssm_obstacles = {ssm_terms_.data(), n};
      exempt_guide(in, false);
    }
  }
  gin_.cloud = in.cloud;
  gin_.static_obstacles = in.static_obstacles;
  gin_.h_ext = in.h_ext_stale ? Vec6::Zero() : in.h_ext;  // a stale reading is not used
  gin_.velocity_limit_scale = in.velocity_limit_scale;
  gin_.field_exact_above = in.field_exact_above;
}

SupervisorState Supervisor::update(const SupervisorInput& in, SupervisorOutput& out) noexcept {
  fill_generator_input(in);
  GeneratorOutput& g = out.generator;
  const double t = in.t_s;
  // Older than max_obstacle_age_s the people are their reachable sets (the
  // field grown, SSM's T_r their age); blind for longer than max_blind_s, or
  // of unknown age, the arm stops. NaN is blind.
  const bool stale = !(in.obstacles_age_s <= params_.max_blind_s);

  // A new session, then the start: from the measured state.
  apply_restart(in, t);
  if (state_ == SupervisorState::kStarting && !start(in, t, out)) return state_;
  out.reference_valid = true;

  // Faults detected on the input itself, and the caller's.
  check_input(in, t, stale);

  // One generator step in the mode of the state.
  speed_scale_ = 1.0;
  const GeneratorStatus status = step_generator(in, t, g);
  speed_scale_ = controller_->speed_scale(g, speed_scale_);
  out.generator_status = status;
  if (status != GeneratorStatus::kOk) count_fault(reason_of(status));
  threshold_df_ = threshold_field(in, g);
  if (g.field_valid) last_df_ = threshold_df_;
  // In a protective stop the generator only brakes: check the input here.
  if (state_ == SupervisorState::kProtectiveStop &&
      (!g.field_valid || !gin_.h_ext.allFinite() || !info_ok_ ||
       (in.has_measured && !(gin_.measured_q.allFinite() && gin_.measured_qd.allFinite()))))
    count_fault(TransitionReason::kInvalidInput);

  // A link touching a static obstacle: a protective stop left by hand.
  const bool static_contact = g.field_valid && g.static_min_clearance <= 0.0;
  if (static_contact) count_fault(TransitionReason::kStaticContact);
  if (static_contact && status == GeneratorStatus::kOk &&
      (state_ == SupervisorState::kRunning || state_ == SupervisorState::kDone ||
       state_ == SupervisorState::kSuspended)) {
    enter_fault(t, TransitionReason::kStaticContact, threshold_df_);
    static_stop_ = true;
  }

  // An SSM controller's moving arm, and a person first seen inside S_p.
  if ((state_ == SupervisorState::kRunning || state_ == SupervisorState::kDone) &&
      status == GeneratorStatus::kOk && first_seen_inside(in)) {
    count_fault(TransitionReason::kFirstSeenInside);
    enter_fault(t, TransitionReason::kFirstSeenInside, threshold_df_);
  }

  // A paused dwell holds only while the arm stays within the waypoint's tolerances.
  if (dwell_paused_ && dwell_held_ && !within_waypoint()) dwell_held_ = false;

  // Transitions on the outcome.
  switch (state_) {
    case SupervisorState::kRunning:
    case SupervisorState::kDone:
      if (status != GeneratorStatus::kOk) {
        enter_fault(t, reason_of(status), threshold_df_);
      } else if (controller_->suspends_on_field() && threshold_df_ > params_.df_sup &&
                 (!push_suspends() || pushed())) {
        resume_to_ = state_;
        suspended_since_ = t;
        transition(t, SupervisorState::kSuspended, TransitionReason::kFieldAboveSup, threshold_df_);
      } else if (state_ == SupervisorState::kRunning) {
        advance_waypoint(t, g);
        if (state_ == SupervisorState::kRunning) check_stall(t, g);
      }
      break;
    case SupervisorState::kSuspended:
      if (status != GeneratorStatus::kOk) {
        enter_fault(t, reason_of(status), threshold_df_);
      } else if (push_suspends()) {
        // Hand guiding only: resumed under the guard once the hand has let go.
        if (pushed()) last_push_t_ = t;
        if (t - suspended_since_ >= params_.min_suspension_s &&
            t - last_push_t_ >= params_.min_suspension_s) {
          transition(t, resume_to_, TransitionReason::kPushEnded, threshold_df_);
          start_ramp(t);
        }
      } else if (t - suspended_since_ >= params_.min_suspension_s &&
                 threshold_df_ < params_.df_inf) {
        transition(t, resume_to_, TransitionReason::kFieldBelowInf, threshold_df_);
        start_ramp(t);
      } else if (t - suspended_since_ >= params_.min_suspension_s && ssm_clear(in)) {
        // Under the SSM guard: as soon as S >= S_p + the guard's reserve holds
        // for everyone at rest, the field falling and no hand on the tool.
        transition(t, resume_to_, TransitionReason::kSsmClear, threshold_df_);
        start_ramp(t);
      }
      break;
    case SupervisorState::kProtectiveStop:
      recover_from_stop(in, t, stale, status, g, static_contact);
      break;
    case SupervisorState::kStarting:
      break;
  }

  // The field's trend: a first-order filter of 0.1 s.
  if (g.field_valid) {
    const double a = std::min(1.0, generator_.params().period_s / 0.1);
    df_smoothed_ = std::isfinite(df_smoothed_) ? df_smoothed_ + a * (threshold_df_ - df_smoothed_)
                                               : threshold_df_;
  }

  out.state = state_;
  out.gamma = gin_.gamma;
  out.cycle = cycle_;
  out.cycles_completed = cycles_completed_;
  out.waypoint = waypoint_;
  out.dwelling = dwelling_;
  out.speed_scale = speed_scale_;
  out.zone = controller_->zone();
  out.threshold_df = threshold_df_;
  return state_;
}

void Supervisor::apply_restart(const SupervisorInput& in, double t) noexcept {
  if (state_ == SupervisorState::kStarting) restart_pending_ = false;  // starting resets anyway
  if (restart_pending_ && in.has_measured && std::isfinite(t)) {
    restart_pending_ = false;
    const GeneratorStatus r = generator_.reset(gin_.measured_q, gin_.measured_qd);
    if (r != GeneratorStatus::kOk) {
      count_fault(reason_of(r));
      if (state_ != SupervisorState::kProtectiveStop) enter_fault(t, reason_of(r), last_df_);
    } else {
      transition(t, state_, TransitionReason::kNewSession, last_df_);
      if (state_ == SupervisorState::kProtectiveStop)
        inputs_were_valid_ = false;  // the recovery hold starts again
      else
        start_ramp(t);
    }
  }
}

bool Supervisor::start(const SupervisorInput& in, double t, SupervisorOutput& out) noexcept {
  out.reference_valid = false;
  out.generator_status = GeneratorStatus::kNotInitialised;
  if (!in.has_measured || !std::isfinite(t)) {
    out.state = state_;
    return false;
  }
  out.generator_status = generator_.reset(gin_.measured_q, gin_.measured_qd);
  if (out.generator_status != GeneratorStatus::kOk) {
    count_fault(reason_of(out.generator_status));
    out.state = state_;
    return false;
  }
  transition(t, SupervisorState::kRunning, TransitionReason::kStarted, 0.0);
  start_ramp(t);
  return true;
}

void Supervisor::check_input(const SupervisorInput& in, double t, bool stale) noexcept {
  if (stop_requested_ && state_ != SupervisorState::kProtectiveStop) {
    resume_to_ = SupervisorState::kDone;
    transition(t, SupervisorState::kProtectiveStop, TransitionReason::kStopRequested, last_df_);
  }

  if (!std::isfinite(t)) count_fault(TransitionReason::kInvalidInput);
  if (stale) count_fault(TransitionReason::kStaleObstacles);
  if (in.h_ext_stale) count_fault(TransitionReason::kStaleForce);
  if (fault_pending_) count_fault(pending_fault_);
  if (state_ != SupervisorState::kProtectiveStop) {
    if (!std::isfinite(t))
      enter_fault(t, TransitionReason::kInvalidInput, last_df_);
    else if (fault_pending_)
      enter_fault(t, pending_fault_, last_df_);
    else if (stale)
      enter_fault(t, TransitionReason::kStaleObstacles, last_df_);
    else if (in.h_ext_stale)
      enter_fault(t, TransitionReason::kStaleForce, last_df_);
  } else if (fault_pending_) {
    inputs_were_valid_ = false;  // the recovery hold starts again
  }
  if (state_ == SupervisorState::kProtectiveStop &&
      (!std::isfinite(t) || fault_pending_ || stale || in.h_ext_stale || stop_requested_))
    static_stop_ = false;  // not guided out: the arm brakes
  fault_pending_ = false;
}

GeneratorStatus Supervisor::step_generator(const SupervisorInput& in, double t,
                                           GeneratorOutput& g) noexcept {
  GeneratorStatus status = GeneratorStatus::kOk;
  const auto& waypoints = task_.waypoints;
  switch (state_) {
    case SupervisorState::kProtectiveStop:
      gin_.gamma = 0.0;
      gin_.has_joint_target = false;
      if (static_stop_) {
        // Guided out by hand, as when suspended, never further in.
        gin_.target.reset();
        gin_.guard_static_contact = true;
        exempt_guide(in, true);
        status = generator_.update(gin_, g);
        exempt_guide(in, false);
        gin_.guard_static_contact = false;
        if (status != GeneratorStatus::kOk) static_stop_ = false;
      } else {
        status = generator_.brake(in.obstacles, in.cloud, g, in.static_obstacles,
                                  gin_.obstacle_growth_m);
      }
      break;
    case SupervisorState::kRunning:
    case SupervisorState::kDone: {
      const Waypoint& w = waypoints[static_cast<std::size_t>(waypoint_)];
      gin_.has_joint_target = w.by_joints();
      if (w.by_joints())
        gin_.target.reset();
      else
        gin_.target = w.pose;
      gin_.gamma = ramp_gamma(t);
      MotionStep step{in,
                      w,
                      params_,
                      generator_,
                      gin_,
                      info_ok_ ? in.obstacle_info : std::span<const ObstacleInfo>{},
                      path_ssm_ ? static_cast<SsmEvaluator*>(this) : nullptr};
      status = controller_->step(step, g);
      speed_scale_ = step.speed_scale;
      break;
    }
    case SupervisorState::kSuspended:
      gin_.has_joint_target = false;
      gin_.target.reset();
      gin_.gamma = 0.0;
      // A hand pushing the tool (above stall_force_n) guides it: its person
      // leaves the SSM guard (ISO/TS 15066 5.5.3) and the growth (the hand
      // is where the tool is, not where the data's age allows); everyone
      // else keeps S >= S_p. Without a push the arm keeps S >= S_p of all.
      exempt_guide(in, gin_.h_ext.head<3>().norm() > params_.stall_force_n);
      status = generator_.update(gin_, g);
      exempt_guide(in, false);
      break;
    case SupervisorState::kStarting:
      break;
  }
  return status;
}

bool Supervisor::ssm_clear(const SupervisorInput& in) noexcept {
  if (!controller_->guards_with_ssm() || !path_ssm_ || !params_.ssm_resume) return false;
  // Between the thresholds and falling: resumed above df_sup it would suspend again.
  const bool falling = threshold_df_ < df_smoothed_ && threshold_df_ < params_.df_sup;
  if (!falling || pushed() || in.cloud != nullptr) return false;
  if (in.obstacles.empty()) return true;
  if (!measure_at_reference(in)) return false;
  rest_qd_.setZero();
  evaluate(in, path_data_, rest_qd_, first_result_);
  return !first_result_.valid ||
         first_result_.worst.margin() >= generator_.params().ssm.guard_margin_m;
}

bool Supervisor::first_seen_inside(const SupervisorInput& in) noexcept {
  const std::size_t n = in.obstacles.size();
  if (!path_ssm_ || gin_.ssm_obstacles.size() != n || in.obstacle_info.size() != n) return false;
  bool any = false;
  for (const ObstacleInfo& o : in.obstacle_info) any = any || o.first_frame;
  const VecX& qd = generator_.qd();
  if (!any || qd.cwiseAbs().maxCoeff() <= params_.standstill_speed) return false;
  // Only the newcomers' pairs, at the reference's velocity.
  for (std::size_t j = 0; j < n; ++j) {
    first_terms_[j] = ssm_terms_[j];
    first_terms_[j].exempt = !in.obstacle_info[j].first_frame;
  }
  if (!measure_at_reference(in)) return false;
  path_ssm_->evaluate(path_data_, qd, std::span<const SsmObstacleTerms>(first_terms_.data(), n),
                      first_result_);
  return first_result_.valid && first_result_.worst.margin() < 0.0;
}

double Supervisor::planning_age(double age_s) const noexcept {
  // NaN and +inf: unknown (+inf); the check of the input stops the arm on them.
  if (!(age_s < std::numeric_limits<double>::infinity()))
    return std::numeric_limits<double>::infinity();
  return std::max(std::max(age_s, 0.0) + generator_.params().period_s, params_.max_obstacle_age_s);
}

double Supervisor::ssm_reaction_s(double age_s) const noexcept {
  const double periods = controller_->reaction_periods();
  return planning_age(age_s) + periods * generator_.params().period_s +
         generator_.params().ssm.reaction_s;
}

bool Supervisor::measure_at_reference(const SupervisorInput& in) noexcept {
  forward_kinematics(generator_.model(), path_data_, generator_.q());
  compute_link_jacobians(generator_.model(), path_data_);
  return path_ssm_->measure(path_data_, in.obstacles);
}

bool Supervisor::measure(const RobotData& data, std::span<const Obstacle> obstacles) noexcept {
  return path_ssm_->measure(data, obstacles);
}

void Supervisor::evaluate(const SupervisorInput& in, const RobotData& data, const VecX& qd,
                          SsmResult& result) noexcept {
  if (gin_.ssm_obstacles.size() == in.obstacles.size())
    path_ssm_->evaluate(data, qd, gin_.ssm_obstacles, result);
  else
    path_ssm_->evaluate(data, qd, ssm_reaction_s(in.obstacles_age_s), result);
}

double Supervisor::growth_of(double age_s) const noexcept {
  const double age = age_s >= 0.0 ? std::min(age_s, params_.max_blind_s) : params_.max_blind_s;
  return growth_speed_mps_ * age;
}

void Supervisor::exempt_guide(const SupervisorInput& in, bool guiding) noexcept {
  const std::size_t n = gin_.ssm_obstacles.size();
  if (!info_ok_ || n == 0 || n != in.obstacle_info.size()) return;  // no one known: no one exempt
  // Each obstacle grown by its own age; the guide not at all.
  bool own = growth_speed_mps_ > 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    const ObstacleInfo& o = in.obstacle_info[j];
    const bool guide = guiding && o.on_tool;
    ssm_terms_[j].exempt = guide;
    growth_each_[j] = guide ? 0.0 : growth_of(o.age_s);
    own = own || guide;
  }
  gin_.obstacle_growth_each_m =
      own ? std::span<const double>(growth_each_.data(), n) : std::span<const double>{};
}

void Supervisor::recover_from_stop(const SupervisorInput& in, double t, bool stale,
                                   GeneratorStatus status, const GeneratorOutput& g,
                                   bool static_contact) noexcept {
  const bool valid =
      std::isfinite(t) && !stale && !in.h_ext_stale && info_ok_ && status == GeneratorStatus::kOk &&
      g.field_valid && gin_.h_ext.allFinite() &&
      (!in.has_measured || (gin_.measured_q.allFinite() && gin_.measured_qd.allFinite()));
  // A static contact's stop also holds while the arm still touches.
  const bool holding = valid && !(static_stop_ && static_contact);
  if (!holding) {
    inputs_were_valid_ = false;
  } else if (!inputs_were_valid_) {
    inputs_were_valid_ = true;
    valid_since_ = t;
  }
  if (static_stop_) {
    // Clear of every static obstacle for recovery_hold_s: suspended again.
    if (holding && t - valid_since_ >= params_.recovery_hold_s &&
        (params_.auto_recover || acknowledged_)) {
      acknowledged_ = false;
      static_stop_ = false;
      suspended_since_ = t;
      transition(t, SupervisorState::kSuspended, TransitionReason::kClearOfStatic, threshold_df_);
    }
    return;
  }
  const bool standstill = generator_.qd().cwiseAbs().maxCoeff() <= params_.standstill_speed;
  // A stall's stop waits for the operator: the task would stall again.
  const bool may_recover = stall_stop_ ? acknowledged_ : params_.auto_recover || acknowledged_;
  // The field controllers wait for a low field; a path controller's own
  // speed scale keeps the restart safe (it starts at 0 while S < S_p or
  // someone is in the zone).
  const bool field_low = !controller_->suspends_on_field() || threshold_df_ < params_.df_inf;
  if (valid && standstill && !stop_requested_ && t - valid_since_ >= params_.recovery_hold_s &&
      field_low && may_recover) {
    // Restart from where the arm is: the measured state if there is one.
    const GeneratorStatus r = in.has_measured ? generator_.reset(gin_.measured_q, gin_.measured_qd)
                                              : GeneratorStatus::kOk;
    if (r == GeneratorStatus::kOk) {
      acknowledged_ = false;
      stall_stop_ = false;
      transition(t, resume_to_, TransitionReason::kRecovered, threshold_df_);
      start_ramp(t);
    }
  }
}

// The largest person's DF: the pairs' sdf + ddf summed per person.
double Supervisor::threshold_field(const SupervisorInput& in, const GeneratorOutput& g) noexcept {
  const int per = in.person_primitives;
  if (!g.field_valid || per <= 0 || in.cloud != nullptr || in.obstacles.empty()) return g.df;
  const std::size_t people =
      std::min(person_df_.size(), (in.obstacles.size() + static_cast<std::size_t>(per) - 1) /
                                      static_cast<std::size_t>(per));
  if (people <= 1) return g.df;  // one person: theirs is the whole field
  std::fill(person_df_.begin(), person_df_.begin() + static_cast<long>(people), 0.0);
  for (const PairField& pair : g.field.pairs) {
    const auto k = static_cast<std::size_t>(pair.obstacle / per);
    if (k < people) person_df_[k] += pair.sdf + pair.ddf;
  }
  return *std::max_element(person_df_.begin(), person_df_.begin() + static_cast<long>(people));
}

}  // namespace dangerfield
