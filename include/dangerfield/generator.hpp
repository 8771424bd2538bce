// The sensor-based trajectory generator: one integration step of the dynamic
// system (paper eqs. 5-7, docs/design.md sec. 2) per control cycle, followed by a
// limit stage that keeps the joint references inside the position (braking
// distance included), velocity and acceleration limits.
//
//   qdd = J^T (gamma K_P e + h_ext) - K_D qd + alpha(q) F(mu, qd) mu
//         - beta(q, qd) (dDF/dqd)^T
//
// The generator integrates its own reference state (q, qd): the field, the
// Jacobians and the attraction are evaluated at the reference, which is the
// state the passivity argument is about. The measured robot state starts a
// session (reset) and is checked against the reference every cycle.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <span>

#include "dangerfield/danger_field.hpp"
#include "dangerfield/robot_model.hpp"
#include "dangerfield/ssm.hpp"

namespace dangerfield {

using Vec6 = Eigen::Matrix<double, 6, 1>;

/// Gains of eq. 5 and the schedules of alpha(q) and beta(q, qd). Units: the
/// system is a unit-inertia joint space, so every term is an acceleration
/// (rad/s^2 for revolute joints). Defaults: docs/generator.md says how they
/// were chosen.
struct GeneratorGains {
  double k_p = 1600.0;  ///< Position stiffness of K_P (per s^2; rad/s^2 per m of J per m of error).
  double k_o = 200.0;   ///< Orientation stiffness of K_P (per s^2).
  double k_d = 30.0;    ///< Joint damping K_D = k_d I (1/s).
  /// Errors beyond these get a constant pull: U grows linearly past them
  /// (a Huber potential, the paper's K_P(q)), so Jᵀ K_P(q) e = -grad U still
  /// holds exactly and the attraction is bounded far from the goal. Infinity
  /// gives docs/design.md's quadratic U.
  double position_saturation = 0.05;    ///< (m), > 0.
  double orientation_saturation = 0.3;  ///< (rad), > 0.
  /// alpha(q) = alpha / (|grad SDF|^2 + alpha_gradient^2): the evasive action
  /// alpha F mu is then at most `alpha` times the attraction |grad U|, reached
  /// where |grad SDF| >> alpha_gradient and fading out far from obstacles.
  double alpha = 1.0;           ///< Dimensionless, >= 0.
  double alpha_gradient = 5.0;  ///< |grad SDF| scale of the fade-in (1/m per rad), > 0.
  /// The cell's static obstacles deflect the arm only within this of them
  /// (m, > 0; inf: everywhere, the paper's field): their grad SDF in eq. 6
  /// weighs smoothstep(1 - c / static_band_m) at the arm's least static
  /// clearance c. A taught path that keeps clear of the cell is then not
  /// bent by it; an arm deflected toward it is pushed back.
  double static_band_m = 0.2;
  /// beta(q, qd) = beta min(1, |qd| / beta_speed), reduced further so that
  /// |beta dDF/dqd| <= max_brake: the brake vanishes at rest (no equilibrium
  /// away from the goal) and never exceeds a set deceleration.
  double beta = 3.0;        ///< >= 0 (rad/s^2 per unit of dDF/dqd).
  double beta_speed = 1.0;  ///< |qd| at which the brake reaches full strength (rad/s), > 0.
  double max_brake = 40.0;  ///< Largest brake acceleration |beta dDF/dqd| (rad/s^2), > 0.
  /// Joint-space goals (JointTarget): the damping ratio of the potential's
  /// quadratic core with K_D (1 = critically damped: no overshoot), >= 0.75
  /// (below it the braking curve and the core do not meet).
  double joint_damping_ratio = 1.0;
  /// The share of the move's deceleration limit its braking curve is planned
  /// with (plan_joint_move()); the rest would absorb the lag of the damped
  /// system behind its gradient flow, which the curve already subtracts. 1:
  /// the synchronised trapezoid's own braking, as the path controllers'. In
  /// (0, 1].
  double joint_braking_scale = 1.0;
  /// alpha and beta while the SSM guard is on (GeneratorParams::ssm_guard,
  /// danger_field+ssm), >= 0. The guard keeps S >= S_p; a second veto of the
  /// field only costs time: on machine_tending (100 paired episodes against
  /// ssm) beta 10 made -6.2 %, beta 0 -0.6 %, and with beta 0 alpha 1 gave
  /// the guard a mean sigma of 0.695 and -0.6 %, alpha 3 0.697 and -1.6 %,
  /// alpha 0 0.689 and +0.1 % (docs/ssm.md, "The field under the guard").
  double guard_alpha = 0.0;
  double guard_beta = 0.0;
  /// Redundant arms (dof > 6): the evasive action mu is projected onto the
  /// null space of the tool Jacobian, mu <- N mu with N = I - J^T (J J^T +
  /// lambda^2 I)^-1 J, so that it moves the elbow and upper arm away and not
  /// the tool (docs/generator.md, "Null-space evasion"). false, or dof <= 6:
  /// the paper's mu.
  bool null_space_evasion = true;
  /// lambda of N (J's unit: m per rad), > 0: the damping that keeps N
  /// bounded at a singularity, where the tool's part left is lambda^2 /
  /// (sigma^2 + lambda^2) of it along J's singular value sigma.
  double null_space_damping = 0.01;
  /// The projected mu is this times as strong (>= 0): it leaves the tool alone,
  /// so it may push harder than the paper's mu.
  double null_space_gain = 1.0;

  /// Throws Error naming the gain and what was expected.
  void validate() const;
  /// For an arm of `dof` joints: on a redundant one with the null-space
  /// evasion, alpha and guard_alpha times null_space_gain at most 1 (no
  /// equilibrium but the goal, docs/generator.md); throws
  /// Error("null_space_gain") otherwise. Not real-time (setup).
  void validate_for_dof(int dof) const;
};

/// Limit stage: the fractions of the model's velocity and acceleration limits
/// the references may use, and a margin kept inside the position limits.
struct LimitParams {
  double velocity_scale = 1.0;      ///< In (0, 1].
  double acceleration_scale = 1.0;  ///< In (0, 1].
  /// Kept inside [lower, upper] (rad or m), >= 0. reset() refuses a state
  /// inside the margin band (kLimitInfeasible): move the arm out first.
  double position_margin = 0.0;
  void validate() const;
};

struct GeneratorParams {
  double period_s = 0.004;  ///< Control period (s), > 0.
  int substeps = 1;         ///< Integration steps per period (field re-evaluated each), >= 1.
  GeneratorGains gains;
  FieldParams field;
  LimitParams limits;
  int max_obstacles = 16;  ///< Capacity for obstacle primitives (workspace sized once).
  /// Capacity for the cell's static obstacles (GeneratorInput::static_obstacles), >= 0.
  int max_static_obstacles = 0;
  /// Capacity for point-cloud points (GeneratorInput::cloud; workspace sized once), >= 0.
  int max_cloud_points = 0;
  CloudParams cloud;  ///< How the cloud's pairs are integrated.
  /// Largest |q_ref - q_measured| on any joint before update() reports
  /// kTrackingError (rad or m), > 0. The real controller lags 10-20 ms: at
  /// 200 deg/s that is up to 0.07 rad.
  double max_tracking_error = 0.25;
  /// The SSM guard (controller `danger_field+ssm`, docs/ssm.md): each step's
  /// velocity is scaled to the largest sigma in [0, 1] for which S >= S_p
  /// holds between every link and every obstacle primitive with the terms of
  /// `ssm`; where reaching it needs more than the deceleration limits, the
  /// limit stage brakes at them. It only removes speed. A Supervisor sets it
  /// from SupervisorParams::controller (on for danger_field+ssm only).
  bool ssm_guard = false;
  SsmParams ssm;
  /// Throws Error naming the parameter and what was expected.
  void validate() const;
};

/// Outcome of update() and brake(). Anything but kOk means the output holds a
/// braking step (never a NaN reference) and the caller should stop the task.
enum class GeneratorStatus {
  kOk,
  kNotInitialised,    ///< No reset() yet and no measured state in the input: no output.
  kInvalidInput,      ///< NaN/Inf, wrong size, gamma < 0 or a non-rotation in the input.
  kTooManyObstacles,  ///< More obstacle primitives than max_obstacles (or points than
                      ///< max_cloud_points).
  kTrackingError,     ///< The measured joints are further than max_tracking_error from q_ref.
  kLimitInfeasible,   ///< The state cannot be kept inside the limits (outside at reset).
};
const char* to_string(GeneratorStatus status) noexcept;

/// A joint-space goal: a taught configuration, reached along the straight line
/// in joint space (docs/generator.md, "Joint-space goals"). Its potential is
/// U(q) = k_d Phi(r), r = |q_d - q| (Euclidean, rad), with Phi'(r) the speed
/// of its gradient flow: k_joint r near the goal, then the braking curve
/// sqrt(2 A r) - A / k_d, then the cruise speed. The pull -grad U = k_d
/// Phi'(r) (q_d - q) / r points at q_d everywhere, so inside the convex
/// joint-limit box there is no constrained minimum; plan_joint_move() sets
/// speed and deceleration from the joints' limits along the move.
struct JointTarget {
  VecX q;                     ///< Goal (rad or m), size dof, inside the position limits.
  double speed = 1.0;         ///< Cruise speed along the line (|qd|, rad/s), > 0.
  double deceleration = 1.0;  ///< Braking along the line the curve is planned with (rad/s^2), > 0.
};

/// The joint-space potential at distance r (rad) from its goal: Phi(r) (so
/// U = k_d Phi) and Phi'(r), the speed of the gradient flow. Real-time safe.
struct JointProfile {
  double phi;
  double speed;
};
JointProfile joint_profile(double r, double speed, double deceleration,
                           const GeneratorGains& gains) noexcept;

/// One cycle's input. The measured state is optional (has_measured); it
/// starts the session when the generator has not been reset.
struct GeneratorInput {
  bool has_measured = false;
  /// The robot's share of its speed (UR's speed slider), in (0, 1] (else
  /// kInvalidInput): the velocity limits are scaled by it. A lower value is
  /// reached at most as fast as the arm can brake (half the acceleration
  /// limit), so the limit stage stays feasible and nothing jumps; a higher
  /// one at once. 1 leaves every result bit for bit as without it.
  double velocity_limit_scale = 1.0;
  VecX measured_q;   ///< Size dof (rad or m).
  VecX measured_qd;  ///< Size dof (rad/s or m/s); zero if the robot does not report it.
  /// Desired tool pose in the base frame; none while suspended (then U = 0).
  /// Its rotation must be orthonormal to 1e-6 (else kInvalidInput).
  std::optional<Eigen::Isometry3d> target;
  /// A joint-space goal instead of `target` (used when has_joint_target; its q
  /// is allocated by make_input()). Outside the position limits, non-finite,
  /// or given together with `target`: kInvalidInput.
  bool has_joint_target = false;
  JointTarget joint_target;
  double gamma = 1.0;         ///< Weight of the attraction, >= 0.
  Vec6 h_ext = Vec6::Zero();  ///< [force (N); moment (N m)] at the tool point, base frame.
  std::span<const Obstacle> obstacles;  ///< Obstacle primitives (m), base frame.
  const PointCloud* cloud = nullptr;    ///< Obstacle points (m), base frame; none if null.
  /// The cell's fixed obstacles (the machine, a table; boxes, meshes, any
  /// primitive). Their static field adds to grad SDF in the evasive term
  /// (eq. 6 and alpha(q)), so the arm is deflected from them as from the
  /// person; they are kept out of DF (what the supervisor compares with its
  /// thresholds: a table next to the task would otherwise suspend it for
  /// ever) and out of the kinetic brake (it would slow every pass by a
  /// fixture). Passivity is unchanged: F(mu, qd) removes any power of mu.
  std::span<const Obstacle> static_obstacles;
  /// Guiding out of a contact with a static obstacle (the supervisor sets it
  /// in a kStaticContact stop): for every link in contact with one
  /// (clearance <= 0), the component of J^T h_ext that would drive it
  /// further in (along -dc/dq) is removed; where the way out is unknown (the
  /// link's axis on the obstacle) the push is not used at all.
  bool guard_static_contact = false;
  /// How far the person may have moved since the obstacles' capture (m,
  /// >= 0 and finite, else kInvalidInput): the field (not the SSM guard,
  /// whose T_r holds the age) sees every primitive grown by this much
  /// (DangerField::evaluate). The supervisor passes age_growth_mps x age.
  double obstacle_growth_m = 0.0;
  /// Each obstacle's own growth (m; empty: obstacle_growth_m for every one),
  /// one per `obstacles` entry, each >= 0 and finite (else kInvalidInput):
  /// the supervisor leaves the person guiding the arm by hand ungrown.
  std::span<const double> obstacle_growth_each_m;
  /// With commanded_qdd (a motion that does not use the field) and no cloud:
  /// where the person field's bound is at most this, the output's field is
  /// that bound (GeneratorOutput::field.bounded; DangerField::evaluate's
  /// exact_above). -inf, the default: always the exact field; NaN: kInvalidInput.
  double field_exact_above = -std::numeric_limits<double>::infinity();
  /// The age of the obstacle data the SSM guard plans with (s, capture to
  /// use, the tracker's latency included): T_r = this + period_s +
  /// ssm.reaction_s. The supervisor passes max_obstacle_age_s, the most the
  /// data may age before it is refused: with the current age, S_p would grow
  /// between frames faster than any brake (v_h per second of age). >= 0 and
  /// finite when the guard is on and there are obstacles, else kInvalidInput.
  double ssm_data_age_s = 0.0;
  /// The SSM guard's terms of each obstacle (empty: every one with T_r from
  /// ssm_data_age_s, no C of its own, monitored): one per `obstacles` entry,
  /// with T_r >= 0 (+inf: unknown age, nothing may move toward it) and C
  /// finite and >= 0, else kInvalidInput. The supervisor sets each
  /// primitive's own C (ObstacleInfo::intrusion_m) and exempts the person
  /// guiding the arm by hand, and no one else.
  std::span<const SsmObstacleTerms> ssm_obstacles;
  /// A path controller's step (the supervisor's `ssm` and `zone_stop`
  /// controllers): when set (size dof), this acceleration replaces the terms
  /// of eq. 5, which are then zero; the field is still evaluated (for the
  /// record and the supervisor), the limit stage still applies, the SSM
  /// guard does not (the path controller scales its own speed).
  const VecX* commanded_qdd = nullptr;
  /// Every obstacle is the person guiding the arm by hand: the SSM guard is
  /// off, as ISO/TS 15066 5.5.3 hand guiding is not SSM. With others in the
  /// cell, exempt the guide alone instead (ssm_obstacles[j].exempt): the
  /// supervisor does.
  bool hand_guiding = false;
};

/// One cycle's output: the next reference and every term of eq. 5, evaluated
/// at the reference state the step started from (the last substep's).
struct GeneratorOutput {
  VecX q, qd, qdd;     ///< Next joint reference after the limit stage.
  VecX qdd_requested;  ///< Sum of the terms of eq. 5, before the limit stage.
  VecX attraction;     ///< J^T gamma K_P e = -gamma grad U^T.
  VecX mu;             ///< Eq. 6 (with gamma grad U in place of grad U).
  VecX f_mu;           ///< F(mu, qd) mu, eq. 7; the evasive term is alpha * f_mu.
  VecX damping;        ///< -K_D qd.
  VecX brake;          ///< -beta (dDF/dqd)^T.
  VecX external;       ///< J^T h_ext.
  /// The part of eq. 6's mu taken out by the null-space projection (the part
  /// that would move the tool); zero without it. mu is what is left.
  VecX mu_tool;
  double alpha = 0.0;              ///< alpha(q) used.
  double beta = 0.0;               ///< beta(q, qd) used.
  double potential = 0.0;          ///< U(q) (without gamma), 0 without a target.
  double position_error = 0.0;     ///< |p_d - p| (m), 0 without a target.
  double orientation_error = 0.0;  ///< theta of R_d R^T (rad), 0 without a target.
  double joint_error = 0.0;        ///< |q_d - q| (rad), 0 without a joint target.
  double joint_error_max = 0.0;    ///< max_k |q_d,k - q_k| (rad), 0 without a joint target.
  double sdf = 0.0, ddf = 0.0, df = 0.0;
  double min_clearance = 0.0;  ///< Link surface to obstacle (m); +inf without obstacles.
  /// Link surface to the nearest static obstacle (m); +inf without any.
  double static_min_clearance = 0.0;
  VecX grad_sdf_total;       ///< grad SDF of the person and the static obstacles (eq. 6).
  bool field_valid = false;  ///< False when the field could not be evaluated.
  bool limited = false;      ///< The limit stage changed qdd on some joint.
  FieldResult field;         ///< Per-pair detail of the last field evaluation.
  FieldResult static_field;  ///< The static obstacles' field (per pair).
  /// The SSM guard's evaluation at the candidate step's velocity (valid:
  /// false when the guard is off or there is no obstacle); its speed_scale is
  /// the sigma the step was scaled by.
  SsmResult ssm;
  double compute_time_s = 0.0;  ///< Wall time of the call (the only non-deterministic field).
};

/// The trajectory generator. Construct and make_input()/make_output() at
/// setup (they allocate); reset(), update() and brake() are noexcept,
/// allocation-free and deterministic.
class TrajectoryGenerator {
 public:
  /// Throws Error for invalid parameters. The model must
  /// outlive the generator.
  TrajectoryGenerator(const RobotModel& model, GeneratorParams params);

  const RobotModel& model() const noexcept { return *model_; }
  const GeneratorParams& params() const noexcept { return params_; }
  const DangerField& danger_field() const noexcept { return field_; }
  GeneratorInput make_input() const;
  GeneratorOutput make_output() const;
  /// An output readied for the cell's static obstacles, those passed as
  /// GeneratorInput::static_obstacles every cycle: its meshes' queries start
  /// from the last cycle's bounds (DangerField::prepare_mesh_queries). The
  /// references are the same as with make_output(), at less work. Setup
  /// (allocates); throws Error for more than max_static_obstacles.
  GeneratorOutput make_output(std::span<const Obstacle> static_obstacles) const;

  /// Starts a session at the measured state: the next update() returns exactly
  /// (q, qd) with qdd = 0, so the first reference never jumps. Returns
  /// kInvalidInput for NaN/Inf or wrong sizes, kLimitInfeasible for a state
  /// outside the position or velocity limits (the state is not taken then).
  [[nodiscard]] GeneratorStatus reset(const Eigen::Ref<const VecX>& q,
                                      const Eigen::Ref<const VecX>& qd) noexcept;
  bool initialised() const noexcept { return initialised_; }
  const VecX& q() const noexcept { return q_; }
  /// The kinematics at the reference q() (frames, tool and link Jacobians),
  /// computed now; the next update() starts from them instead of computing
  /// them again (a path controller's scale, then its step). Real-time safe.
  const RobotData& kinematics_at_reference() noexcept;
  const VecX& qd() const noexcept { return qd_; }
  /// The velocity limits' scale in use (GeneratorInput::velocity_limit_scale, rate limited).
  double velocity_limit_scale() const noexcept { return limit_scale_; }

  /// One control period. On kOk the output is the integrated step; on any
  /// other status (except kNotInitialised) it is a braking step.
  [[nodiscard]] GeneratorStatus update(const GeneratorInput& input, GeneratorOutput& out) noexcept;

  /// One period of braking towards standstill, each joint at its acceleration
  /// limit, inside the position limits. The field is evaluated for reporting
  /// when the obstacles are valid. Returns kNotInitialised before reset().
  [[nodiscard]] GeneratorStatus brake(std::span<const Obstacle> obstacles,
                                      GeneratorOutput& out) noexcept {
    return brake(obstacles, nullptr, out);
  }
  /// The same with a point cloud (or null), the static obstacles and the
  /// obstacles' growth (GeneratorInput::obstacle_growth_m) in the reported field.
  [[nodiscard]] GeneratorStatus brake(std::span<const Obstacle> obstacles, const PointCloud* cloud,
                                      GeneratorOutput& out,
                                      std::span<const Obstacle> static_obstacles = {},
                                      double obstacle_growth_m = 0.0) noexcept;

  /// Speed and deceleration of a joint move from `from` to `to` (sizes dof):
  /// the largest along the line that keep every joint within its scaled
  /// velocity and acceleration limits (the synchronised profile's), the
  /// deceleration times joint_braking_scale. Real-time safe.
  void plan_joint_move(const Eigen::Ref<const VecX>& from, const Eigen::Ref<const VecX>& to,
                       JointTarget& target) const noexcept;
  /// The position bounds the references keep (the limits less position_margin).
  const VecX& lower_bounds() const noexcept { return lower_; }
  const VecX& upper_bounds() const noexcept { return upper_; }
  /// The scaled velocity and acceleration limits the references keep.
  const VecX& velocity_bounds() const noexcept { return v_max_; }
  const VecX& acceleration_bounds() const noexcept { return a_max_; }

  /// The limit stage for one joint: the acceleration closest to `requested`
  /// such that after a step h (semi-implicit Euler) the velocity is within
  /// +-v_max, |a| <= a_max, and braking at a_max stops inside [lower, upper].
  /// Sets *feasible to false when no such acceleration exists (then it returns
  /// the hardest braking). Real-time safe.
  static double limit_acceleration(double q, double qd, double requested, double lower,
                                   double upper, double v_max, double a_max, double h,
                                   bool* feasible) noexcept;

 private:
  // The person's field (primitives and cloud) and the static one at (q_, qd_),
  // after the kinematics; sets field_valid and the summary fields when kOk.
  FieldStatus evaluate_fields(
      std::span<const Obstacle> obstacles, const PointCloud* cloud,
      std::span<const Obstacle> static_obstacles, double growth_m, GeneratorOutput& out,
      std::span<const double> growth_each_m = {},
      double exact_above = -std::numeric_limits<double>::infinity()) noexcept;
  // Evaluates kinematics (unless already at q_: kinematics_at_reference()),
  // field and every term at (q_, qd_) into out.
  GeneratorStatus evaluate_terms(const GeneratorInput& input, GeneratorOutput& out,
                                 bool kinematics_done = false) noexcept;
  // Removes from out.external what would drive a link deeper into a static
  // obstacle it touches (GeneratorInput::guard_static_contact).
  void guard_static_contact(GeneratorOutput& out) noexcept;
  // The terms for a commanded acceleration (GeneratorInput::commanded_qdd).
  GeneratorStatus commanded_terms(const GeneratorInput& input, GeneratorOutput& out) noexcept;
  // The SSM guard on out.qdd_requested (GeneratorParams::ssm_guard).
  void guard_speed(const GeneratorInput& input, GeneratorOutput& out, double h) noexcept;
  // Limit stage and one semi-implicit Euler step of h seconds from out.qdd_requested.
  bool integrate(GeneratorOutput& out, double h) noexcept;
  void emit_state(GeneratorOutput& out) const noexcept;
  bool joint_target_valid(const GeneratorInput& input) const noexcept;
  bool per_obstacle_valid(
      const GeneratorInput& input) const noexcept;  // the spans' sizes and values

  const RobotModel* model_;
  GeneratorParams params_;
  DangerField field_;
  DangerField static_field_;
  CloudWorkspace cloud_ws_;
  RobotData data_;
  bool kinematics_fresh_ = false;  // data_ is at q_ (kinematics_at_reference())
  VecX lower_, upper_, v_max_, a_max_;
  double limit_scale_ = 1.0;  // velocity_limit_scale as reached
  double scale_rate_ = 0.0;   // the most it falls per second: 0.5 min_k a_max / v_max
  VecX q_, qd_;
  Matrix3X contact_jacobian_;  // guard_static_contact's workspace
  VecX contact_gradient_;
  std::optional<SsmMonitor> ssm_;  // with ssm_guard
  VecX candidate_qd_;              // the guard's workspace
  bool null_space_ = false;        // project mu (null_space_evasion and dof > 6)
  bool initialised_ = false;
  bool hold_next_ = false;  // the first update() after reset() emits the reset state
};

/// Attractive potential and task error of docs/design.md sec. 2 at a tool pose:
/// e = [p_d - p; theta n] with R_d R^T = exp(theta [n]x). `pull` = K_P(q) e:
/// k_p e_p and k_o theta n while the errors are below their saturations,
/// then of constant length; `potential` is the U with J^T pull = -grad U^T
/// (1/2 k_p |e_p|^2 + 1/2 k_o theta^2 below the saturations). Real-time safe.
struct TaskError {
  Vec6 e;
  Vec6 pull;
  double potential;
  double position_error;
  double orientation_error;
};
TaskError task_error(const Eigen::Isometry3d& tool, const Eigen::Isometry3d& target,
                     const GeneratorGains& gains) noexcept;

}  // namespace dangerfield
