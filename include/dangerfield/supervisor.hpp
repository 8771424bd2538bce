// The safety supervisor (paper Fig. 6, docs/design.md sec. 5): runs a task of
// waypoints (joint goals, or Cartesian ones) through the trajectory generator, suspends it while
// the danger field is high (the person may guide the arm by hand), resumes it with a smooth ramp of
// gamma, and brakes to a protective stop on invalid or stale input. Every transition is logged with
// its time and reason.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dangerfield/generator.hpp"
#include "dangerfield/path.hpp"

namespace dangerfield {

/// One waypoint of a task, then held for dwell_s before the next one. A
/// joint goal (q set: a taught configuration) is reached when every joint is
/// within tolerance_joint_rad of it, along the straight line in joint space
/// (JointTarget); a Cartesian goal (q empty) when the tool is within
/// tolerance_m and tolerance_rad of the pose (the tool's shortest way in
/// space, in whatever configuration: for goals that change at run time).
struct Waypoint {
  std::string name;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();  ///< Tool pose, base frame.
  double dwell_s = 0.0;                                    ///< >= 0.
  double tolerance_m = 0.005;                              ///< > 0 (Cartesian goals).
  double tolerance_rad = 0.02;                             ///< > 0 (Cartesian goals).
  double tolerance_joint_rad = 1.745e-3;                   ///< > 0 (joint goals; 0.1 deg).
  VecX q;  ///< Joint goal (rad or m), size dof, inside the limits; empty: go by pose.
  bool by_joints() const noexcept { return q.size() > 0; }
};

/// Waypoints visited in order, the whole list `cycles` times.
struct Task {
  std::vector<Waypoint> waypoints;
  int cycles = 1;
  /// Throws Error naming the waypoint and field.
  void validate() const;
};

enum class SupervisorState { kStarting, kRunning, kSuspended, kProtectiveStop, kDone };
const char* to_string(SupervisorState state) noexcept;

enum class TransitionReason {
  kStarted,           ///< First valid measured state: the session begins.
  kFieldAboveSup,     ///< DF > DF_sup: task suspended.
  kFieldBelowInf,     ///< DF < DF_inf (for min_suspension_s): task resumed.
  kStaleObstacles,    ///< Obstacle data older than max_blind_s: unknown person.
  kInvalidInput,      ///< NaN/Inf or malformed input (generator kInvalidInput).
  kTooManyObstacles,  ///< More primitives than the workspace holds.
  kTrackingError,     ///< Measured joints too far from the reference.
  kLimit,             ///< The state could not be kept inside the limits.
  kRecovered,         ///< Protective stop cleared (see SupervisorParams).
  kTaskComplete,      ///< Last waypoint of the last cycle reached and dwelt.
  kNewSession,        ///< The robot began a new session: restarted from the measured state.
  kStopRequested,     ///< The operator asked to stop (e.g. SIGINT): brake, no recovery.
  kStaleForce,        ///< The force reading is older than its maximum age: a silent sensor.
  kSessionMismatch,   ///< A new robot session's joints are far from the last reference sent.
  kStaticContact,     ///< A link touches a static obstacle (the reference's clearance <= 0).
  kClearOfStatic,     ///< Guided out of a static contact: suspended again (see SupervisorParams).
  kStalled,           ///< At rest away from the goal, nothing explaining it (Transition::detail).
  kFirstSeenInside,   ///< An SSM controller's moving arm: a person first seen inside S_p.
  kSsmClear,   ///< danger_field+ssm: S >= S_p + the reserve at rest, the field falling: resumed.
  kPushEnded,  ///< danger_field+ssm, SsmSuspend::kPush: the guiding hand let go: resumed.
  kRobotStop,  ///< The robot's own safety system stopped it (protective, safeguard, emergency).
};
const char* to_string(TransitionReason reason) noexcept;

struct Transition {
  double t_s;
  SupervisorState from;
  SupervisorState to;
  TransitionReason reason;
  double df;     ///< Field at the transition.
  int cycle;     ///< 0-based task cycle.
  int waypoint;  ///< 0-based waypoint index.
  /// What a kStalled transition found ("stalled 0.52 rad from waypoint 2
  /// (place): joint_1 at its upper limit"); empty for the others.
  char detail[160] = {};
};

class MotionController;

/// What moves the arm (docs/ssm.md compares them), the same supervisor
/// states, limits and fault handling for each: one of the registry's
/// controllers (motion_controller.hpp), by its index there.
class Controller {
 public:
  static const Controller kDangerField;     ///< `danger_field`: the paper's generator (eqs. 5-7).
  static const Controller kDangerFieldSsm;  ///< `danger_field+ssm`: the same, under the SSM guard
                                            ///< (GeneratorParams::ssm_guard).
  static const Controller kSsm;  ///< `ssm`: the task's nominal path, its speed scaled so S >= S_p.
  static const Controller kZoneStop;  ///< `zone_stop`: the same path, slowed or stopped by zones.
  constexpr Controller() noexcept = default;  ///< danger_field.
  /// The controller at index i of controller_registry(), 0 <= i < its size.
  static constexpr Controller at(int i) noexcept { return Controller(i); }
  constexpr int index() const noexcept { return index_; }
  friend constexpr bool operator==(Controller, Controller) noexcept = default;

 private:
  constexpr explicit Controller(int i) noexcept : index_(i) {}
  int index_ = 0;
};
inline constexpr Controller Controller::kDangerField{0};
inline constexpr Controller Controller::kDangerFieldSsm{1};
inline constexpr Controller Controller::kSsm{2};
inline constexpr Controller Controller::kZoneStop{3};
/// danger_field+ssm: what the field's suspension is for.
enum class SsmSuspend {
  kField,  ///< `field`: as danger_field, above df_sup (resumed below df_inf or by ssm_resume).
  kPush,   ///< `push`: above df_sup only with a hand pushing the tool (hand guiding);
           ///< resumed min_suspension_s after the push ends. The guard alone keeps S >= S_p.
};
const char* to_string(SsmSuspend s) noexcept;
/// The SsmSuspend of a name ("field", "push"); false for an unknown one.
bool ssm_suspend_from_string(std::string_view name, SsmSuspend& out) noexcept;

/// The controller's name in the files ("danger_field", "danger_field+ssm", "ssm", "zone_stop").
const char* to_string(Controller controller) noexcept;
/// The controller of a name; false for an unknown one.
bool controller_from_string(std::string_view name, Controller& out) noexcept;
/// Every controller's name, in the enum's order: the one list for the
/// readers, their messages and the command line.
std::vector<std::string> controller_names();
/// The names as a message lists them: "danger_field, danger_field+ssm, ssm or zone_stop".
std::string controller_name_list();
/// What keeps controller c from running a task: a path controller with a
/// waypoint kept Cartesian ("controller ssm follows straight lines in joint
/// space: expected joint goals, but waypoint 2 (pick) is kept Cartesian
/// (attraction: cartesian)"); empty if nothing. The one check behind the
/// Supervisor's, the readers' and the command line's. Setup: allocates.
std::string controller_task_problem(Controller c, const Task& task);

struct SupervisorParams {
  /// Path controllers (ssm, zone_stop) need joint waypoints, never suspend
  /// on the field (they scale their speed instead: SSM restarts by itself
  /// once S >= S_p again) and do not yield to pushes (they simply stop).
  Controller controller = Controller::kDangerField;
  ZoneParams zone;                ///< Controller zone_stop's zones.
  double df_sup = 0.0;            ///< Suspend above this (required, > df_inf).
  double df_inf = 0.0;            ///< Resume below this (required, > 0).
  double min_suspension_s = 1.0;  ///< Shortest suspension before a resume (s), >= 0.
  double gamma_ramp_s = 0.3;      ///< gamma 0 -> 1 by a C1 smoothstep on start/resume (s), > 0.
  /// Obstacle data up to this old are fresh (s, > 0): SSM plans with at least
  /// this age, so that data ageing between frames does not make S_p overtake
  /// S. Older, a person is their reachable set (the field's growth, SSM's
  /// T_r their own age) until max_blind_s.
  double max_obstacle_age_s = 0.2;
  /// Blind for longer than this (s, >= max_obstacle_age_s): the person is
  /// unknown and the arm makes a protective stop (kStaleObstacles). 2 s: the
  /// reachable set of a person at a cell's edge (1.6 m/s x 2 s) then covers
  /// a whole arm's workspace, and would hold the arm anyway.
  double max_blind_s = 2.0;
  /// How fast a person may move while their data age (m/s, in [0, 10]): the
  /// field sees every person's primitives grown by this times the data's age
  /// (GeneratorInput::obstacle_growth_m), so a late tracker makes the arm
  /// keep further off, not freeze. 0: the paper's field. kAutoGrowth (the
  /// default): ISO 13855's 1.6 m/s for danger_field, whose field is its only
  /// defence against latency; 0 for the others, whose SSM takes the age in
  /// T_r (danger_field+ssm's guard, ssm) or which do not use the field to
  /// move (zone_stop). growth_speed() says which applies.
  static constexpr double kAutoGrowth = -1.0;
  double age_growth_mps = kAutoGrowth;
  /// The growth speed that applies (m/s): age_growth_mps, or the
  /// controller's automatic value (MotionController::auto_growth_speed_mps).
  /// Setup: the first call may allocate the registry's shared instances.
  double growth_speed() const;
  /// Recovery from a protective stop: at standstill, every input valid for
  /// recovery_hold_s and DF < df_inf; then, if auto_recover (or after
  /// acknowledge()), the task resumes from the interrupted waypoint.
  /// A stop for contact with a static obstacle (kStaticContact) is left by
  /// hand instead: the arm yields to the hand as when suspended, but never
  /// further into the obstacle (GeneratorInput::guard_static_contact); clear
  /// of every static obstacle for recovery_hold_s with valid inputs (and
  /// auto_recover or acknowledge()), it is SUSPENDED again (kClearOfStatic)
  /// and resumes by the field's rule. Any other fault in it makes it an
  /// ordinary stop (the arm brakes).
  double recovery_hold_s = 1.0;
  bool auto_recover = true;
  double standstill_speed = 1e-3;  ///< |qd_ref| (inf-norm) counted as standstill, > 0.
  /// A stall: RUNNING towards a waypoint, gamma at 1, |qd_ref| (inf-norm)
  /// below stall_speed for stall_time_s, and nothing explaining it (no person
  /// within stall_clearance_m of the arm, no push above stall_force_n). It is
  /// a protective stop (kStalled) left only by acknowledge(), even with
  /// auto_recover: the task cannot go on by itself.
  double stall_time_s = 3.0;       ///< (s), > 0; inf: never.
  double stall_speed = 0.01;       ///< (rad/s or m/s), > 0.
  double stall_clearance_m = 0.5;  ///< (m), >= 0.
  double stall_force_n =
      10.0;  ///< A push (N), > 0; also a hand guiding a suspended arm (no SSM guard).
  int log_capacity = 1024;  ///< Transitions kept until popped (setup allocation).
  /// danger_field+ssm: a suspension also ends (kSsmClear), at least
  /// min_suspension_s after it began, as soon as S >= S_p + guard_margin_m
  /// holds for everyone with the arm at rest, the field is falling (below its
  /// 0.1 s average) and no hand pushes the tool: the guard keeps the
  /// separation, the field need not veto. false: only below df_inf.
  bool ssm_resume = true;
  /// danger_field+ssm: what suspends the task (docs/supervisor.md).
  SsmSuspend ssm_suspend = SsmSuspend::kPush;
  /// Throws Error naming the parameter and what was expected.
  void validate() const;
};

/// One cycle's input.
struct SupervisorInput {
  double t_s = 0.0;  ///< Monotonic time of this cycle (s).
  bool has_measured = false;
  VecX measured_q;   ///< Size dof.
  VecX measured_qd;  ///< Size dof (zeros if not reported).
  std::span<const Obstacle> obstacles;
  const PointCloud* cloud = nullptr;  ///< Obstacle points; none if null (same age as obstacles).
  double obstacles_age_s = 0.0;       ///< Age of the newest obstacle data (s); +inf if none yet.
  /// > 0: `obstacles` are people of this many primitives each, in turn
  /// (PeopleTracks::obstacles(): PersonModel::kPrimitives), and the DF
  /// compared with df_sup and df_inf is the largest person's own (each
  /// person's danger; the sum would grow with the people far from the arm).
  /// 0: the DF of all the obstacles (and of a cloud) together.
  int person_primitives = 0;
  /// Empty, or one per `obstacles` entry (another size, or a C that is not
  /// finite and >= 0, is invalid input): each primitive's own C of ISO 13855
  /// and whether its person has a hand on the tool (PeopleTracks::
  /// obstacle_info()). While the arm is hand guided, only the people marked
  /// on_tool leave the SSM guard and the growth; a push with nobody marked
  /// (or with this empty) is a push by someone unknown, and the guard and
  /// the growth stay on for everyone.
  std::span<const ObstacleInfo> obstacle_info;
  /// The cell's fixed obstacles (GeneratorInput::static_obstacles): never
  /// stale, not in the DF compared with the thresholds.
  std::span<const Obstacle> static_obstacles;
  Vec6 h_ext = Vec6::Zero();  ///< Wrench at the tool, base frame (N, N m).
  /// The robot's share of its speed (GeneratorInput::velocity_limit_scale), (0, 1].
  double velocity_limit_scale = 1.0;
  /// GeneratorInput::field_exact_above: for a caller that needs a path
  /// controller's field only above a value (a simulation's running maximum).
  double field_exact_above = -std::numeric_limits<double>::infinity();
  /// No force reading is fresh (the sensor fell silent): h_ext is not used and
  /// the arm makes a protective stop (kStaleForce) until readings are fresh again.
  bool h_ext_stale = false;
};

/// Cycles in which each fault was seen (every such cycle counts, also while
/// already stopped), so that rejected input is never silent.
struct FaultCounters {
  long invalid_input = 0;    ///< NaN/Inf or malformed input (incl. the time).
  long stale_obstacles = 0;  ///< Obstacle data older than max_blind_s (or of unknown age).
  long too_many_obstacles = 0;
  long tracking_error = 0;
  long limit = 0;
  long stale_force = 0;        ///< No fresh force reading (SupervisorInput::h_ext_stale).
  long session_mismatch = 0;   ///< protective_stop(kSessionMismatch) calls.
  long static_contact = 0;     ///< A link touching a static obstacle.
  long stalled = 0;            ///< Stalls (one per kStalled stop).
  long first_seen_inside = 0;  ///< People first seen inside S_p of the moving arm.
  long robot_stop = 0;         ///< The robot's own safety stops (protective_stop(kRobotStop)).
};

/// Calls f(name, count) for every counter of FaultCounters, in order: the
/// one list the cell's run_stats.json, the simulator and Python write.
template <class F>
void for_each_fault(const FaultCounters& c, F&& f) {
  f("invalid_input", c.invalid_input);
  f("stale_obstacles", c.stale_obstacles);
  f("too_many_obstacles", c.too_many_obstacles);
  f("tracking_error", c.tracking_error);
  f("limit", c.limit);
  f("stale_force", c.stale_force);
  f("session_mismatch", c.session_mismatch);
  f("static_contact", c.static_contact);
  f("stalled", c.stalled);
  f("first_seen_inside", c.first_seen_inside);
  f("robot_stop", c.robot_stop);
}

struct SupervisorOutput {
  SupervisorState state = SupervisorState::kStarting;
  double gamma = 0.0;
  int cycle = 0;  ///< 0-based cycle being run (the last one once done).
  int cycles_completed = 0;
  int waypoint = 0;  ///< 0-based waypoint being approached or dwelt at.
  bool dwelling = false;
  GeneratorStatus generator_status = GeneratorStatus::kNotInitialised;
  bool reference_valid = false;  ///< False until the session starts: send nothing then.
  GeneratorOutput generator;     ///< The reference (generator.q, .qd, .qdd) and every term.
  /// The controller's speed scale this cycle: the path controllers' sigma,
  /// the SSM guard's (generator.ssm), 1 otherwise.
  double speed_scale = 1.0;
  Zone zone = Zone::kClear;  ///< Controller zone_stop's zone.
  /// The DF compared with the thresholds: generator.df, or the largest
  /// person's (SupervisorInput::person_primitives).
  double threshold_df = 0.0;
};

/// SSM on the Supervisor's terms (its planning ages, each primitive's T_r
/// and C), for a controller's step. Real-time safe.
class SsmEvaluator {
 public:
  /// The monitor's pairs at data's pose (kinematics and link Jacobians
  /// computed); false if refused.
  virtual bool measure(const RobotData& data, std::span<const Obstacle> obstacles) noexcept = 0;
  /// SSM of joint velocity qd (rad/s) on the pairs measured last.
  virtual void evaluate(const SupervisorInput& in, const RobotData& data, const VecX& qd,
                        SsmResult& result) noexcept = 0;

 protected:
  ~SsmEvaluator() = default;
};

/// The supervisor owns the generator. update() is noexcept, allocation-free
/// and deterministic (the log is a preallocated queue).
class Supervisor : private SsmEvaluator {
 public:
  /// Throws Error for invalid parameters or task.
  Supervisor(const RobotModel& model, GeneratorParams generator, SupervisorParams params,
             Task task);
  ~Supervisor();
  Supervisor(Supervisor&&) noexcept;
  Supervisor& operator=(Supervisor&&) noexcept;

  SupervisorInput make_input() const;
  SupervisorOutput make_output() const;
  /// An output readied for the cell's static obstacles, as
  /// TrajectoryGenerator::make_output(static_obstacles): the same references,
  /// at less work per cycle. Setup (allocates); throws Error for more than
  /// max_static_obstacles.
  SupervisorOutput make_output(std::span<const Obstacle> static_obstacles) const;

  /// One control period. Returns the state after the cycle. Real-time safe.
  SupervisorState update(const SupervisorInput& input, SupervisorOutput& out) noexcept;

  /// Operator acknowledgement: with auto_recover off, the next cycle that
  /// meets the recovery conditions clears the protective stop. Real-time safe.
  void acknowledge() noexcept { acknowledged_ = true; }

  /// The robot began a new session (e.g. a new EGM session after silence):
  /// the references no longer describe it. The next update() with a measured
  /// state restarts the generator from that state, keeps the state and the
  /// task's progress (a running task ramps gamma up again) and logs
  /// kNewSession; a state outside the limits is a protective stop. Real-time safe.
  void restart() noexcept { restart_pending_ = true; }

  /// A protective stop for a reason the caller found (e.g. kSessionMismatch),
  /// made and counted at the next update(); recovery as for any fault. Real-time safe.
  void protective_stop(TransitionReason reason) noexcept {
    pending_fault_ = reason;
    fault_pending_ = true;
  }

  /// Ends the run: the next update() brakes to standstill inside the limits
  /// (PROTECTIVE_STOP, logged as kStopRequested, not counted as a fault) and
  /// the stop is never recovered from. Real-time safe.
  void request_stop() noexcept { stop_requested_ = true; }
  /// A stop was requested and the reference is at standstill.
  bool stopped() const noexcept;

  /// Pops the oldest logged transition; false when none. Real-time safe.
  bool pop_transition(Transition& out) noexcept;
  /// Transitions that did not fit in the log (never expected; counted).
  long transitions_dropped() const noexcept { return dropped_; }
  long transitions_total() const noexcept { return total_; }
  const FaultCounters& faults() const noexcept { return faults_; }
  /// Dwell time thrown away (s): dwells started anew because the arm left the
  /// waypoint's tolerances while they were interrupted (it was guided off).
  double dwell_lost_s() const noexcept { return dwell_lost_s_; }

  SupervisorState state() const noexcept { return state_; }
  const TrajectoryGenerator& generator() const noexcept { return generator_; }
  const Task& task() const noexcept { return task_; }
  const SupervisorParams& params() const noexcept { return params_; }

 private:
  void transition(double t, SupervisorState to, TransitionReason reason, double df,
                  const char* detail = nullptr) noexcept;
  void enter_fault(double t, TransitionReason reason, double df,
                   const char* detail = nullptr) noexcept;
  void start_ramp(double t) noexcept;
  double ramp_gamma(double t) const noexcept;
  void advance_waypoint(double t, const GeneratorOutput& g) noexcept;
  void fill_generator_input(const SupervisorInput& in) noexcept;
  // The guide's exemption from the SSM guard and the growth while a hand
  // guides the arm (only the people marked on_tool), or nobody's.
  void exempt_guide(const SupervisorInput& in, bool guiding) noexcept;
  // The age SSM plans with for data this old (s), and the field's growth (m).
  double planning_age(double age_s) const noexcept;
  double growth_of(double age_s) const noexcept;
  // SSM's T_r for data this old (s): the planning age, the periods until the
  // velocity planned is the reference's (one; a path controller's two), reaction_s.
  double ssm_reaction_s(double age_s) const noexcept;
  // The monitor's pairs at the reference's pose (path_data_); false if refused.
  bool measure_at_reference(const SupervisorInput& in) noexcept;
  // SSM of velocity qd on the measured pairs: each primitive's own terms, or
  // one T_r for all when the input carries none (SsmEvaluator, for the controller).
  bool measure(const RobotData& data, std::span<const Obstacle> obstacles) noexcept override;
  void evaluate(const SupervisorInput& in, const RobotData& data, const VecX& qd,
                SsmResult& result) noexcept override;
  void count_fault(TransitionReason reason) noexcept;
  // Speed and deceleration of the move to the current waypoint from where the reference is.
  void plan_move() noexcept;
  // A person whose first frame puts them inside S_p of the moving arm (the
  // SSM controllers): no reachable set accounted for them.
  bool first_seen_inside(const SupervisorInput& in) noexcept;
  // danger_field+ssm with SsmSuspend::kPush: the field suspends only a push.
  bool push_suspends() const noexcept;
  // A hand pushing the tool above stall_force_n (NaN counts).
  bool pushed() const noexcept { return !(gin_.h_ext.head<3>().norm() <= params_.stall_force_n); }
  // danger_field+ssm's resume on SSM's terms (SupervisorParams::ssm_resume).
  bool ssm_clear(const SupervisorInput& in) noexcept;
  // The stall detector (SupervisorParams::stall_time_s), on a RUNNING cycle.
  void check_stall(double t, const GeneratorOutput& g) noexcept;
  // The pieces of update(), in its order.
  void apply_restart(const SupervisorInput& in, double t) noexcept;
  bool start(const SupervisorInput& in, double t, SupervisorOutput& out) noexcept;
  void check_input(const SupervisorInput& in, double t, bool stale) noexcept;
  GeneratorStatus step_generator(const SupervisorInput& in, double t, GeneratorOutput& g) noexcept;
  void recover_from_stop(const SupervisorInput& in, double t, bool stale, GeneratorStatus status,
                         const GeneratorOutput& g, bool static_contact) noexcept;

  SupervisorParams params_;
  Task task_;
  std::unique_ptr<MotionController> controller_;  // what moves the arm while RUNNING
  double growth_speed_mps_ = 0.0;                 // params_.growth_speed()
  TrajectoryGenerator generator_;
  GeneratorInput gin_;
  SupervisorState state_ = SupervisorState::kStarting;
  SupervisorState resume_to_ = SupervisorState::kRunning;
  int cycle_ = 0;
  int cycles_completed_ = 0;
  int waypoint_ = 0;
  bool dwelling_ = false;
  double dwell_start_ = 0.0;
  // An interrupted dwell (suspension, protective stop): the time it had
  // done, and whether the arm stayed within the waypoint's tolerances since.
  double dwell_done_s_ = 0.0;
  bool dwell_paused_ = false;
  bool dwell_held_ = false;
  double dwell_lost_s_ = 0.0;
  bool within_waypoint() noexcept;  // the reference within the waypoint's tolerances
  double ramp_start_ = 0.0;
  double suspended_since_ = 0.0;
  double valid_since_ = 0.0;
  bool inputs_were_valid_ = false;
  bool static_stop_ = false;  // the protective stop is a static contact's: guided out by hand
  bool stall_stop_ = false;   // the protective stop is a stall's: left by acknowledge() only
  bool stall_timing_ = false;
  double still_since_ = 0.0;
  bool acknowledged_ = false;
  bool restart_pending_ = false;
  bool stop_requested_ = false;
  bool fault_pending_ = false;
  TransitionReason pending_fault_ = TransitionReason::kInvalidInput;
  double last_df_ = 0.0;
  double threshold_df_ = 0.0;      // this cycle's (SupervisorOutput::threshold_df)
  std::vector<double> person_df_;  // per person, sized once for max_obstacles
  // Per obstacle, sized once for max_obstacles: the SSM terms and the growth.
  std::vector<SsmObstacleTerms> ssm_terms_;
  std::vector<double> growth_each_;
  bool info_ok_ = true;  // SupervisorInput::obstacle_info is empty or fits
  double threshold_field(const SupervisorInput& in, const GeneratorOutput& g) noexcept;
  std::vector<Transition> log_;  // ring buffer
  std::size_t log_head_ = 0, log_size_ = 0;
  long dropped_ = 0, total_ = 0;
  FaultCounters faults_;
  // The SSM monitor's workspace (at the reference's pose) and the monitor.
  RobotData path_data_;
  std::optional<SsmMonitor> path_ssm_;
  std::vector<SsmObstacleTerms> first_terms_;  // first_seen_inside()'s
  SsmResult first_result_;
  VecX rest_qd_;                                                   // ssm_clear()'s zero velocity
  double df_smoothed_ = std::numeric_limits<double>::quiet_NaN();  // the field's 0.1 s average
  double last_push_t_ = -std::numeric_limits<double>::infinity();  // SsmSuspend::kPush's
  double speed_scale_ = 1.0;
};

}  // namespace dangerfield
