#include "dangerfield/generator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "require.hpp"

namespace dangerfield {
namespace {

using detail::require;

bool all_finite(const Eigen::Ref<const VecX>& v) noexcept { return v.allFinite(); }

bool obstacles_finite(std::span<const Obstacle> obstacles) noexcept {
  return std::all_of(obstacles.begin(), obstacles.end(),
                     [](const Obstacle& o) { return is_valid(o); });
}

// Largest speed towards a bound `distance` ahead (>= 0) from which braking at
// a_max in steps of h (semi-implicit Euler) stops before the bound: the root
// of v^2 + 2 a h v = 2 a distance. Behind the bound (distance < 0) it asks to
// move back.
double braking_speed(double distance, double a_max, double h) noexcept {
  if (distance < 0.0) return distance / h;
  const double ah = a_max * h;
  return -ah + std::sqrt(ah * ah + 2.0 * a_max * distance);
}

}  // namespace

void GeneratorGains::validate_for_dof(int dof) const {
  // The projected mu is shorter than the attraction while alpha x gain <= 1.
  const double a = std::max(alpha, guard_alpha);
  if (dof > 6 && null_space_evasion && a * null_space_gain > 1.0) {
    char got[64];
    std::snprintf(got, sizeof got, "%g x %g", a, null_space_gain);
    throw Error("null_space_gain",
                std::string("expected alpha and guard_alpha times null_space_gain <= 1 on a "
                            "redundant arm (no equilibrium but the goal, docs/generator.md), "
                            "got ") +
                    got);
  }
}

void GeneratorGains::validate() const {
  require(std::isfinite(k_p) && k_p >= 0.0, "k_p", "a finite value >= 0", k_p);
  require(std::isfinite(k_o) && k_o >= 0.0, "k_o", "a finite value >= 0", k_o);
  require(std::isfinite(k_d) && k_d > 0.0, "k_d", "a finite value > 0 (K_D positive definite)",
          k_d);
  require(position_saturation > 0.0, "position_saturation", "a value > 0 (m; inf for none)",
          position_saturation);
  require(orientation_saturation > 0.0, "orientation_saturation", "a value > 0 (rad; inf for none)",
          orientation_saturation);
  require(std::isfinite(alpha) && alpha >= 0.0, "alpha", "a finite value >= 0", alpha);
  require(std::isfinite(alpha_gradient) && alpha_gradient > 0.0, "alpha_gradient",
          "a finite value > 0", alpha_gradient);
  require(static_band_m > 0.0, "static_band_m", "a value > 0 (m; inf: everywhere)", static_band_m);
  require(std::isfinite(beta) && beta >= 0.0, "beta", "a finite value >= 0", beta);
  require(std::isfinite(guard_alpha) && guard_alpha >= 0.0, "guard_alpha", "a finite value >= 0",
          guard_alpha);
  require(std::isfinite(guard_beta) && guard_beta >= 0.0, "guard_beta", "a finite value >= 0",
          guard_beta);
  require(
      std::isfinite(null_space_damping) && null_space_damping > 0.0 && null_space_damping <= 1.0,
      "null_space_damping", "a value in (0, 1] (m per rad)", null_space_damping);
  require(std::isfinite(null_space_gain) && null_space_gain >= 0.0 && null_space_gain <= 100.0,
          "null_space_gain", "a value in [0, 100]", null_space_gain);
  require(std::isfinite(beta_speed) && beta_speed > 0.0, "beta_speed", "a finite value > 0",
          beta_speed);
  require(std::isfinite(max_brake) && max_brake > 0.0, "max_brake", "a finite value > 0",
          max_brake);
  require(std::isfinite(joint_damping_ratio) && joint_damping_ratio >= 0.75, "joint_damping_ratio",
          "a finite value >= 0.75", joint_damping_ratio);
  require(joint_braking_scale > 0.0 && joint_braking_scale <= 1.0, "joint_braking_scale",
          "a value in (0, 1]", joint_braking_scale);
}

void LimitParams::validate() const {
  require(velocity_scale > 0.0 && velocity_scale <= 1.0, "velocity_scale", "a value in (0, 1]",
          velocity_scale);
  require(acceleration_scale > 0.0 && acceleration_scale <= 1.0, "acceleration_scale",
          "a value in (0, 1]", acceleration_scale);
  require(std::isfinite(position_margin) && position_margin >= 0.0, "position_margin",
          "a finite value >= 0", position_margin);
}

void GeneratorParams::validate() const {
  require(std::isfinite(period_s) && period_s > 0.0, "period_s", "a finite value > 0 (s)",
          period_s);
  require(substeps >= 1 && substeps <= 100, "substeps", "an integer in [1, 100]", substeps);
  require(max_obstacles >= 0, "max_obstacles", "an integer >= 0", max_obstacles);
  require(max_cloud_points >= 0, "max_cloud_points", "an integer >= 0", max_cloud_points);
  require(max_static_obstacles >= 0, "max_static_obstacles", "an integer >= 0",
          max_static_obstacles);
  cloud.validate();
  require(std::isfinite(max_tracking_error) && max_tracking_error > 0.0, "max_tracking_error",
          "a finite value > 0", max_tracking_error);
  gains.validate();
  limits.validate();
  field.validate();
  ssm.validate();
}

const char* to_string(GeneratorStatus status) noexcept {
  switch (status) {
    case GeneratorStatus::kOk:
      return "ok";
    case GeneratorStatus::kNotInitialised:
      return "not initialised";
    case GeneratorStatus::kInvalidInput:
      return "invalid input";
    case GeneratorStatus::kTooManyObstacles:
      return "too many obstacles";
    case GeneratorStatus::kTrackingError:
      return "tracking error";
    case GeneratorStatus::kLimitInfeasible:
      return "limit infeasible";
  }
  return "unknown";
}

namespace {

// Huber potential k (1/2 x^2 for x <= c, c x - 1/2 c^2 beyond) and the scale
// of its gradient, min(1, c / x).
void huber(double x, double c, double k, double* potential, double* scale) noexcept {
  if (x <= c) {
    *potential = 0.5 * k * x * x;
    *scale = 1.0;
  } else {
    *potential = k * (c * x - 0.5 * c * c);
    *scale = c / x;
  }
}

}  // namespace

TaskError task_error(const Eigen::Isometry3d& tool, const Eigen::Isometry3d& target,
                     const GeneratorGains& gains) noexcept {
  TaskError out;
  const Vec3 dp = target.translation() - tool.translation();
  // Log map of R_d R^T; Eigen goes through the quaternion, so theta in [0, pi]
  // and the axis stays well defined near pi.
  const Eigen::AngleAxisd rot(target.linear() * tool.linear().transpose());
  const double theta = rot.angle();
  out.e.head<3>() = dp;
  out.e.tail<3>() = theta * rot.axis();
  out.position_error = dp.norm();
  out.orientation_error = theta;
  double up = 0.0, uo = 0.0, sp = 1.0, so = 1.0;
  huber(out.position_error, gains.position_saturation, gains.k_p, &up, &sp);
  huber(theta, gains.orientation_saturation, gains.k_o, &uo, &so);
  out.pull.head<3>() = (gains.k_p * sp) * out.e.head<3>();
  out.pull.tail<3>() = (gains.k_o * so) * out.e.tail<3>();
  out.potential = up + uo;
  return out;
}

JointProfile joint_profile(double r, double speed, double deceleration,
                           const GeneratorGains& gains) noexcept {
  const double kd = gains.k_d;
  const double zeta = gains.joint_damping_ratio;
  const double w = kd / (4.0 * zeta * zeta);  // core stiffness k_d w, damping ratio zeta
  const double a = deceleration;
  const double c = a / kd;  // the lag of the damped system behind its flow
  // Where the core w r meets the braking curve sqrt(2 a r) - c (the smaller
  // root; real for zeta >= 1/sqrt(2)), and where that curve reaches `speed`.
  const double x =
      std::sqrt(2.0 * a) * (1.0 - std::sqrt(std::max(0.0, 1.0 - 0.5 / (zeta * zeta)))) / (2.0 * w);
  const double r_core = x * x;
  if (w * r_core >= speed) {  // slow moves: the core, then the cruise
    const double r_v = speed / w;
    if (r <= r_v) return {0.5 * w * r * r, w * r};
    return {0.5 * w * r_v * r_v + speed * (r - r_v), speed};
  }
  if (r <= r_core) return {0.5 * w * r * r, w * r};
  const double r_v = (speed + c) * (speed + c) / (2.0 * a);
  const auto curve = [&](double s) {  // Phi on the braking curve
    return 0.5 * w * r_core * r_core +
           (2.0 / 3.0) * std::sqrt(2.0 * a) * (s * std::sqrt(s) - r_core * std::sqrt(r_core)) -
           c * (s - r_core);
  };
  if (r <= r_v) return {curve(r), std::sqrt(2.0 * a * r) - c};
  return {curve(r_v) + speed * (r - r_v), speed};
}

TrajectoryGenerator::TrajectoryGenerator(const RobotModel& model, GeneratorParams params)
    : model_(&model),
      params_((params.validate(), params)),
      field_(model, params.field, params.max_obstacles),
      // The cell's SDF only: the control law never uses its kinetic field.
      static_field_(model, params.field, params.max_static_obstacles, FieldTerms::kStaticOnly),
      cloud_ws_(static_cast<std::size_t>(std::max(params.max_cloud_points, 0))),
      data_(model) {
  const int n = model.dof();
  lower_ = model.lower_limits().array() + params_.limits.position_margin;
  upper_ = model.upper_limits().array() - params_.limits.position_margin;
  for (int k = 0; k < n; ++k)
    if (!(lower_[k] < upper_[k]))
      throw Error("position_margin", "expected less than half the range of joint " +
                                         model.joints()[static_cast<std::size_t>(k)].name +
                                         ", got " + std::to_string(params_.limits.position_margin));
  v_max_ = model.velocity_limits() * params_.limits.velocity_scale;
  a_max_ = model.acceleration_limits() * params_.limits.acceleration_scale;
  scale_rate_ = 0.5 * (a_max_.array() / v_max_.array()).minCoeff();
  q_ = VecX::Zero(n);
  qd_ = VecX::Zero(n);
  contact_jacobian_ = Matrix3X::Zero(3, n);
  contact_gradient_ = VecX::Zero(n);
  candidate_qd_ = VecX::Zero(n);
  if (params_.ssm_guard) ssm_.emplace(model, params_.ssm, a_max_, params_.max_obstacles);
  null_space_ = params_.gains.null_space_evasion && model.dof() > 6;
  params_.gains.validate_for_dof(n);
}

void TrajectoryGenerator::plan_joint_move(const Eigen::Ref<const VecX>& from,
                                          const Eigen::Ref<const VecX>& to,
                                          JointTarget& target) const noexcept {
  const double r = (to - from).norm();
  double speed = std::numeric_limits<double>::infinity();
  double accel = speed;
  for (int k = 0; k < model_->dof(); ++k) {
    // Joint k moves at |u_k| times the speed along the line.
    const double u = r > 0.0 ? std::abs(to[k] - from[k]) / r : 1.0;
    if (u <= 0.0) continue;
    speed = std::min(speed, v_max_[k] / u);
    accel = std::min(accel, a_max_[k] / u);
  }
  target.speed = speed;
  target.deceleration = params_.gains.joint_braking_scale * accel;
}

GeneratorInput TrajectoryGenerator::make_input() const {
  GeneratorInput in;
  in.joint_target.q = VecX::Zero(model_->dof());
  in.measured_q = VecX::Zero(model_->dof());
  in.measured_qd = VecX::Zero(model_->dof());
  return in;
}

GeneratorOutput TrajectoryGenerator::make_output() const {
  const int n = model_->dof();
  GeneratorOutput out;
  for (VecX* v : {&out.q, &out.qd, &out.qdd, &out.qdd_requested, &out.attraction, &out.mu,
                  &out.f_mu, &out.damping, &out.brake, &out.external, &out.mu_tool})
    *v = VecX::Zero(n);
  out.field = field_.make_result();
  out.static_field = static_field_.make_result();
  out.grad_sdf_total = VecX::Zero(n);
  return out;
}

GeneratorOutput TrajectoryGenerator::make_output(std::span<const Obstacle> static_obstacles) const {
  GeneratorOutput out = make_output();
  static_field_.prepare_mesh_queries(out.static_field, static_obstacles);
  return out;
}

GeneratorStatus TrajectoryGenerator::reset(const Eigen::Ref<const VecX>& q,
                                           const Eigen::Ref<const VecX>& qd) noexcept {
  kinematics_fresh_ = false;
  const int n = model_->dof();
  if (q.size() != n || qd.size() != n || !all_finite(q) || !all_finite(qd))
    return GeneratorStatus::kInvalidInput;
  for (int k = 0; k < n; ++k)
    if (q[k] < lower_[k] || q[k] > upper_[k] || std::abs(qd[k]) > v_max_[k])
      return GeneratorStatus::kLimitInfeasible;
  q_ = q;
  qd_ = qd;
  initialised_ = true;
  hold_next_ = true;
  return GeneratorStatus::kOk;
}

double TrajectoryGenerator::limit_acceleration(double q, double qd, double requested, double lower,
                                               double upper, double v_max, double a_max, double h,
                                               bool* feasible) noexcept {
  // Velocity after the step must stay within +-v_max and within the speed from
  // which braking still stops inside [lower, upper] (evaluated at q: the step
  // itself is included in braking_speed's h term).
  const double v_hi = std::min(v_max, braking_speed(upper - q, a_max, h));
  const double v_lo = std::max(-v_max, -braking_speed(q - lower, a_max, h));
  const double a_hi = std::min(a_max, (v_hi - qd) / h);
  const double a_lo = std::max(-a_max, (v_lo - qd) / h);
  if (a_lo <= a_hi + 1e-9 * a_max) {
    *feasible = true;
    return std::clamp(requested, std::min(a_lo, a_hi), a_hi);
  }
  // Only reachable from a state outside the invariant set: brake hardest.
  *feasible = false;
  return std::clamp(-qd / h, -a_max, a_max);
}

void TrajectoryGenerator::guard_speed(const GeneratorInput& input, GeneratorOutput& out,
                                      double h) noexcept {
  // The candidate step's velocity, scaled to the largest sigma that keeps
  // S >= S_p for every pair; the limit stage then brakes at its limits if
  // the scaled velocity is further than one step's deceleration.
  if (input.hand_guiding || input.obstacles.empty() || !ssm_->measure(data_, input.obstacles))
    return;
  candidate_qd_ = qd_ + h * out.qdd_requested;
  if (input.ssm_obstacles.empty()) {
    const double reaction = input.ssm_data_age_s + params_.period_s + params_.ssm.reaction_s;
    ssm_->evaluate(data_, candidate_qd_, reaction, out.ssm);
  } else {
    ssm_->evaluate(data_, candidate_qd_, input.ssm_obstacles, out.ssm);
  }
  if (out.ssm.speed_scale < 1.0)
    out.qdd_requested = (out.ssm.speed_scale * candidate_qd_ - qd_) / h;
}

bool TrajectoryGenerator::integrate(GeneratorOutput& out, double h) noexcept {
  bool feasible_all = true;
  out.limited = false;
  for (int k = 0; k < model_->dof(); ++k) {
    bool feasible = true;
    const double a = limit_acceleration(q_[k], qd_[k], out.qdd_requested[k], lower_[k], upper_[k],
                                        v_max_[k] * limit_scale_, a_max_[k], h, &feasible);
    feasible_all = feasible_all && feasible;
    out.limited = out.limited || a != out.qdd_requested[k];
    out.qdd[k] = a;
    // Semi-implicit Euler; the clamp only guards against rounding at a bound.
    qd_[k] += a * h;
    q_[k] = std::clamp(q_[k] + qd_[k] * h, lower_[k], upper_[k]);
  }
  return feasible_all;
}

bool TrajectoryGenerator::per_obstacle_valid(const GeneratorInput& input) const noexcept {
  const std::size_t n = input.obstacles.size();
  if (!input.obstacle_growth_each_m.empty()) {
    if (input.obstacle_growth_each_m.size() != n) return false;
    for (const double g : input.obstacle_growth_each_m)
      if (!(std::isfinite(g) && g >= 0.0)) return false;
  }
  if (!input.ssm_obstacles.empty()) {
    if (input.ssm_obstacles.size() != n) return false;
    for (const SsmObstacleTerms& o : input.ssm_obstacles)
      if (!(o.reaction_s >= 0.0) || !(std::isfinite(o.intrusion_m) && o.intrusion_m >= 0.0))
        return false;
  }
  return true;
}

bool TrajectoryGenerator::joint_target_valid(const GeneratorInput& input) const noexcept {
  const JointTarget& jt = input.joint_target;
  if (input.target || jt.q.size() != model_->dof() || !jt.q.allFinite()) return false;
  if (!(std::isfinite(jt.speed) && jt.speed > 0.0) ||
      !(std::isfinite(jt.deceleration) && jt.deceleration > 0.0))
    return false;
  return (jt.q.array() >= lower_.array()).all() && (jt.q.array() <= upper_.array()).all();
}

void TrajectoryGenerator::emit_state(GeneratorOutput& out) const noexcept {
  out.q = q_;
  out.qd = qd_;
}

FieldStatus TrajectoryGenerator::evaluate_fields(std::span<const Obstacle> obstacles,
                                                 const PointCloud* cloud,
                                                 std::span<const Obstacle> static_obstacles,
                                                 double growth_m, GeneratorOutput& out,
                                                 std::span<const double> growth_each_m,
                                                 double exact_above) noexcept {
  // The person (primitives, then the cloud added), then the cell apart.
  FieldStatus fs =
      growth_each_m.empty()
          ? field_.evaluate(data_, qd_, obstacles, out.field, growth_m, exact_above)
          : field_.evaluate(data_, qd_, obstacles, out.field, growth_each_m, exact_above);
  if (fs == FieldStatus::kOk && cloud != nullptr)
    fs = field_.evaluate_cloud(data_, qd_, *cloud, params_.cloud, cloud_ws_, out.field, true);
  if (fs == FieldStatus::kOk)
    fs = static_field_.evaluate(data_, qd_, static_obstacles, out.static_field);
  out.field_valid = fs == FieldStatus::kOk;
  if (out.field_valid) {
    out.sdf = out.field.sdf;
    out.ddf = out.field.ddf;
    out.df = out.field.df;
    out.min_clearance = out.field.min_clearance;
    out.static_min_clearance = out.static_field.min_clearance;
  }
  return fs;
}

const RobotData& TrajectoryGenerator::kinematics_at_reference() noexcept {
  forward_kinematics(*model_, data_, q_);
  compute_tool_jacobian(*model_, data_);
  compute_link_jacobians(*model_, data_);
  kinematics_fresh_ = true;
  return data_;
}

GeneratorStatus TrajectoryGenerator::evaluate_terms(const GeneratorInput& input,
                                                    GeneratorOutput& out,
                                                    bool kinematics_done) noexcept {
  const GeneratorGains& g = params_.gains;
  if (!kinematics_done) {
    forward_kinematics(*model_, data_, q_);
    compute_tool_jacobian(*model_, data_);
    compute_link_jacobians(*model_, data_);
  }
  const FieldStatus fs = evaluate_fields(input.obstacles, input.cloud, input.static_obstacles,
                                         input.obstacle_growth_m, out, input.obstacle_growth_each_m,
                                         input.commanded_qdd != nullptr && input.cloud == nullptr
                                             ? input.field_exact_above
                                             : -std::numeric_limits<double>::infinity());
  if (fs == FieldStatus::kTooManyObstacles) return GeneratorStatus::kTooManyObstacles;
  if (fs != FieldStatus::kOk) return GeneratorStatus::kInvalidInput;
  if (input.commanded_qdd != nullptr) return commanded_terms(input, out);

  const Matrix6X& jac = data_.tool_jacobian;
  // Attraction and its potential: J^T K_P e = -grad U^T (docs/design.md sec. 2);
  // the errors of the kind of goal there is, 0 for the other.
  out.potential = out.position_error = out.orientation_error = 0.0;
  out.joint_error = out.joint_error_max = 0.0;
  out.attraction.setZero();
  if (input.target) {
    const TaskError te = task_error(tool_pose(*model_, data_), *input.target, g);
    out.attraction.noalias() = input.gamma * (jac.transpose() * te.pull);
    out.potential = te.potential;
    out.position_error = te.position_error;
    out.orientation_error = te.orientation_error;
  } else if (input.has_joint_target) {
    // -grad U = k_d Phi'(r) (q_d - q) / r: towards q_d along the line.
    const JointTarget& jt = input.joint_target;
    const double r = (jt.q - q_).norm();
    const JointProfile p = joint_profile(r, jt.speed, jt.deceleration, g);
    if (r > 0.0) out.attraction.noalias() = (input.gamma * g.k_d * p.speed / r) * (jt.q - q_);
    out.potential = g.k_d * p.phi;
    out.joint_error = r;
    out.joint_error_max = (jt.q - q_).cwiseAbs().maxCoeff();
  }

  // Evasive action (eq. 6) with gamma grad U = -attraction^T, and its weighting
  // (eq. 7); the cell's obstacles only within static_band_m of them.
  const double near = std::clamp(1.0 - out.static_min_clearance / g.static_band_m, 0.0, 1.0);
  out.grad_sdf_total = out.field.grad_sdf_q;
  if (near > 0.0)
    out.grad_sdf_total += (near * near * (3.0 - 2.0 * near)) * out.static_field.grad_sdf_q;
  const VecX& grad_sdf = out.grad_sdf_total;
  const double gu_norm = out.attraction.norm();
  const double gs_norm = grad_sdf.norm();
  const double gu_dot_gs = -out.attraction.dot(grad_sdf);
  out.mu = (-0.5 * (gu_norm * gs_norm + gu_dot_gs)) * grad_sdf;
  if (null_space_) {
    // Redundant arm: the tool's part out, mu <- N mu; a fixed-size 6x6 solve
    // (damped least squares, Wampler 1986), N never formed.
    Eigen::Matrix<double, 6, 6> jjt;
    jjt.noalias() = jac * jac.transpose();
    jjt.diagonal().array() += g.null_space_damping * g.null_space_damping;
    const Vec6 jmu = jac * out.mu;
    const Vec6 y = jjt.ldlt().solve(jmu);
    out.mu_tool.noalias() = jac.transpose() * y;
    out.mu -= out.mu_tool;
    out.mu *= g.null_space_gain;
  } else {
    out.mu_tool.setZero();
  }
  const double mu_qd = out.mu.dot(qd_);
  out.f_mu = out.mu;
  // P(qd) mu without squaring |qd| (a tiny qd would underflow to 0). Below
  // 1e-150 rad/s, F = I: the power q̇ᵀμ left is below 1e-150 |μ|.
  const double qd_norm = qd_.stableNorm();
  if (mu_qd > 0.0 && qd_norm > 1e-150) out.f_mu -= ((mu_qd / qd_norm) / qd_norm) * qd_;
  // Under the SSM guard the field's evasion and brake take their own gains.
  const double alpha = params_.ssm_guard ? g.guard_alpha : g.alpha;
  const double beta = params_.ssm_guard ? g.guard_beta : g.beta;
  out.alpha = alpha / (gs_norm * gs_norm + g.alpha_gradient * g.alpha_gradient);

  // Kinetic brake, vanishing at rest and bounded.
  const double speed = qd_.norm();
  const double dqd_norm = out.field.grad_df_qd.norm();
  out.beta = beta * std::min(1.0, speed / g.beta_speed);
  if (out.beta * dqd_norm > g.max_brake) out.beta = g.max_brake / dqd_norm;
  // One step of h takes at most the velocity along dDF/dqd it brakes
  // (h beta |dDF/dqd|^2 <= qd . dDF/dqd): the explicit step neither reverses
  // it nor chatters, and the brake alone never raises |qd| (docs/generator.md).
  const double h = params_.period_s / params_.substeps;
  const double braked = h * out.beta * dqd_norm * dqd_norm;
  const double along = qd_.dot(out.field.grad_df_qd);
  if (braked > along) out.beta = along > 0.0 ? out.beta * (along / braked) : 0.0;
  out.brake = -out.beta * out.field.grad_df_qd;

  out.damping = -g.k_d * qd_;
  out.external.noalias() = jac.transpose() * input.h_ext;
  if (input.guard_static_contact) guard_static_contact(out);
  out.qdd_requested =
      out.attraction + out.external + out.damping + out.alpha * out.f_mu + out.brake;
  if (!out.qdd_requested.allFinite()) return GeneratorStatus::kInvalidInput;
  return GeneratorStatus::kOk;
}

GeneratorStatus TrajectoryGenerator::commanded_terms(const GeneratorInput& input,
                                                     GeneratorOutput& out) noexcept {
  for (VecX* v : {&out.attraction, &out.mu, &out.f_mu, &out.damping, &out.brake, &out.external})
    v->setZero();
  out.alpha = out.beta = 0.0;
  out.potential = out.position_error = out.orientation_error = 0.0;
  out.joint_error = out.joint_error_max = 0.0;
  out.grad_sdf_total = out.field.grad_sdf_q + out.static_field.grad_sdf_q;
  if (input.has_joint_target) {
    out.joint_error = (input.joint_target.q - q_).norm();
    out.joint_error_max = (input.joint_target.q - q_).cwiseAbs().maxCoeff();
  }
  if (input.commanded_qdd->size() != model_->dof() || !input.commanded_qdd->allFinite())
    return GeneratorStatus::kInvalidInput;
  out.qdd_requested = *input.commanded_qdd;
  return GeneratorStatus::kOk;
}

void TrajectoryGenerator::guard_static_contact(GeneratorOutput& out) noexcept {
  for (const PairField& pair : out.static_field.pairs) {
    if (pair.clearance > 0.0) continue;
    // The link's point nearest the obstacle's witness, and the way out.
    const ClosestPoints c =
        closest_points(data_.link_segments[static_cast<std::size_t>(pair.link)], pair.point);
    const Vec3 away = c.on_first - pair.point;
    const double gap = away.norm();
    link_point_jacobian(data_, pair.link, c.s, contact_jacobian_);
    // dc/dq = n^T J(s): the clearance's gradient.
    VecX& grad = contact_gradient_;
    grad.noalias() = contact_jacobian_.transpose() * (away / std::max(gap, 1e-300));
    const double g2 = grad.squaredNorm();
    if (gap < 1e-9 || !(g2 > 1e-18)) {
      out.external.setZero();
      return;
    }
    const double push = out.external.dot(grad);
    if (push < 0.0) out.external -= (push / g2) * grad;
  }
}

GeneratorStatus TrajectoryGenerator::update(const GeneratorInput& input,
                                            GeneratorOutput& out) noexcept {
  const auto t0 = std::chrono::steady_clock::now();
  const int n = model_->dof();
  // Computed by kinematics_at_reference() since q_ last changed: used once.
  bool kinematics_done = std::exchange(kinematics_fresh_, false);
  out.ssm = SsmResult{};
  const bool measured_ok = input.has_measured && input.measured_q.size() == n &&
                           input.measured_qd.size() == n && all_finite(input.measured_q) &&
                           all_finite(input.measured_qd);
  GeneratorStatus status = GeneratorStatus::kOk;
  if (!initialised_) {
    if (!input.has_measured) return GeneratorStatus::kNotInitialised;
    if (!measured_ok) return GeneratorStatus::kInvalidInput;
    kinematics_done = false;
    status = reset(input.measured_q, input.measured_qd);
    if (status != GeneratorStatus::kOk) return status;
  }
  // Validate everything before using any of it.
  if (input.has_measured && !measured_ok) status = GeneratorStatus::kInvalidInput;
  if (!std::isfinite(input.gamma) || input.gamma < 0.0 || !input.h_ext.allFinite() ||
      (input.target &&
       (!input.target->translation().allFinite() || !is_rotation(input.target->linear()))) ||
      !obstacles_finite(input.obstacles) || !obstacles_finite(input.static_obstacles) ||
      (input.cloud != nullptr && !input.cloud->valid()) ||
      (input.has_joint_target && !joint_target_valid(input)) ||
      !(std::isfinite(input.obstacle_growth_m) && input.obstacle_growth_m >= 0.0) ||
      !per_obstacle_valid(input) || std::isnan(input.field_exact_above) ||
      !(input.velocity_limit_scale > 0.0 && input.velocity_limit_scale <= 1.0) ||
      (ssm_ && !input.hand_guiding && !input.obstacles.empty() && input.ssm_obstacles.empty() &&
       !(std::isfinite(input.ssm_data_age_s) && input.ssm_data_age_s >= 0.0)))
    status = GeneratorStatus::kInvalidInput;
  if (status == GeneratorStatus::kOk && input.has_measured &&
      (input.measured_q - q_).cwiseAbs().maxCoeff() > params_.max_tracking_error)
    status = GeneratorStatus::kTrackingError;
  if (status != GeneratorStatus::kOk) {
    (void)brake(input.obstacles, input.cloud, out, input.static_obstacles, input.obstacle_growth_m);
    out.compute_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return status;
  }

  // The speed slider: down at most as fast as the arm brakes, up at once.
  limit_scale_ =
      std::max(input.velocity_limit_scale, limit_scale_ - scale_rate_ * params_.period_s);
  const double h = params_.period_s / params_.substeps;
  if (hold_next_) {
    // First reference of a session: exactly the reset state.
    status = evaluate_terms(input, out, kinematics_done);
    hold_next_ = false;
    out.qdd.setZero();
    out.limited = false;
    emit_state(out);
  } else {
    for (int i = 0; i < params_.substeps && status == GeneratorStatus::kOk; ++i) {
      status = evaluate_terms(input, out, kinematics_done && i == 0);
      if (status == GeneratorStatus::kOk && ssm_ && input.commanded_qdd == nullptr)
        guard_speed(input, out, h);
      if (status == GeneratorStatus::kOk && !integrate(out, h))
        status = GeneratorStatus::kLimitInfeasible;
    }
    emit_state(out);
  }
  if (status != GeneratorStatus::kOk && status != GeneratorStatus::kLimitInfeasible)
    (void)brake(input.obstacles, input.cloud, out, input.static_obstacles, input.obstacle_growth_m);
  out.compute_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return status;
}

GeneratorStatus TrajectoryGenerator::brake(std::span<const Obstacle> obstacles,
                                           const PointCloud* cloud, GeneratorOutput& out,
                                           std::span<const Obstacle> static_obstacles,
                                           double obstacle_growth_m) noexcept {
  kinematics_fresh_ = false;
  if (!initialised_) return GeneratorStatus::kNotInitialised;
  out.ssm = SsmResult{};
  // Field for reporting only; invalid obstacles leave it marked invalid
  // (DangerField::evaluate checks every obstacle).
  forward_kinematics(*model_, data_, q_);
  compute_link_jacobians(*model_, data_);
  (void)evaluate_fields(obstacles, cloud, static_obstacles,
                        std::isfinite(obstacle_growth_m) ? std::max(obstacle_growth_m, 0.0) : 0.0,
                        out);
  for (VecX* v : {&out.attraction, &out.mu, &out.f_mu, &out.damping, &out.brake, &out.external})
    v->setZero();
  out.alpha = out.beta = 0.0;
  out.potential = out.position_error = out.orientation_error = 0.0;
  out.joint_error = out.joint_error_max = 0.0;
  hold_next_ = false;
  const double h = params_.period_s / params_.substeps;
  bool feasible = true;
  for (int i = 0; i < params_.substeps; ++i) {
    // Stop within this step where the acceleration limit allows.
    out.qdd_requested = (-qd_ / h).cwiseMax(-a_max_).cwiseMin(a_max_);
    feasible = integrate(out, h) && feasible;
  }
  emit_state(out);
  return feasible ? GeneratorStatus::kOk : GeneratorStatus::kLimitInfeasible;
}

}  // namespace dangerfield
