// The trajectory generator (eqs. 5-7) and its limit stage: behaviour tests.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <tuple>

#include "dangerfield/generator.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "goal_trials.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using testing::Rng;
using testing::test_count;
using testing::tool_at;
using testing::working_config;

const RobotModel& irb140() {
  static const RobotModel model = io::load_robot("irb140");
  return model;
}

double potential_at(const RobotModel& model, RobotData& data, const VecX& q,
                    const Eigen::Isometry3d& target, const GeneratorGains& g) {
  forward_kinematics(model, data, q);
  return task_error(tool_pose(model, data), target, g).potential;
}

Eigen::Isometry3d random_pose(Rng& rng) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Vec3(0.5, 0.0, 0.6) + rng.vec3(0.4);
  t.linear() = Eigen::AngleAxisd(rng.uniform(0.0, M_PI), rng.unit()).toRotationMatrix();
  return t;
}

bool bit_equal(const VecX& a, const VecX& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

// Sub-step-free simulation: the robot follows the reference exactly.
struct Sim {
  const RobotModel& model;
  GeneratorParams params;
  TrajectoryGenerator gen;
  GeneratorInput in;
  GeneratorOutput out;
  explicit Sim(GeneratorParams p = {}, const RobotModel& m = irb140())
      : model(m), params(p), gen(model, p), in(gen.make_input()), out(gen.make_output()) {}
};

// The IRB 140 with acceleration limits 50x higher: the limit stage then stays
// out of the way of the energy audit, which is about eq. 5 alone
// (docs/generator.md says what the limit stage does to passivity).
const RobotModel& irb140_unlimited_acceleration() {
  static const RobotModel model = [] {
    RobotDescription d = irb140().description();
    for (Joint& j : d.joints) j.limits.acceleration *= 50.0;
    return RobotModel(d);
  }();
  return model;
}

// The kinematics a path controller asks for before the step are the step's:
// the same bits as a step that computes them itself, and never reused after
// the reference moved (a reset, a brake, a step).
TEST(Generator, KinematicsAtTheReferenceAreReusedOnceAndOnlyAtThatPose) {
  Sim a, b;
  Rng rng(36);
  const VecX q0 = working_config(rng);
  const VecX qd0 = VecX::Zero(irb140().dof());
  VecX q1 = q0;
  q1[0] += 0.3;
  for (Sim* s : {&a, &b}) {
    ASSERT_EQ(s->gen.reset(q0, qd0), GeneratorStatus::kOk);
    s->in.target = tool_at(irb140(), q1);
    s->in.gamma = 1.0;
  }
  std::vector<Obstacle> person{Sphere{Vec3(0.6, 0.3, 0.7), 0.1}};
  a.in.obstacles = person;
  b.in.obstacles = person;
  const auto same = [&] {
    EXPECT_TRUE(bit_equal(a.out.q, b.out.q));
    EXPECT_TRUE(bit_equal(a.out.qd, b.out.qd));
    EXPECT_EQ(a.out.df, b.out.df);
  };
  for (int k = 0; k < 5; ++k) {
    const RobotData& data = a.gen.kinematics_at_reference();
    EXPECT_TRUE(data.tool_jacobian.allFinite());
    ASSERT_EQ(a.gen.update(a.in, a.out), GeneratorStatus::kOk);
    ASSERT_EQ(b.gen.update(b.in, b.out), GeneratorStatus::kOk);
    same();
  }
  // Asked for, then the reference moves before the step: computed again.
  (void)a.gen.kinematics_at_reference();
  ASSERT_EQ(a.gen.reset(q1, qd0), GeneratorStatus::kOk);
  ASSERT_EQ(b.gen.reset(q1, qd0), GeneratorStatus::kOk);
  ASSERT_EQ(a.gen.update(a.in, a.out), GeneratorStatus::kOk);
  ASSERT_EQ(b.gen.update(b.in, b.out), GeneratorStatus::kOk);
  same();
  // Faster than one braking step stops: the brake moves the reference.
  VecX fast = qd0;
  fast[0] = 0.5;
  for (Sim* s : {&a, &b}) {
    ASSERT_EQ(s->gen.reset(q1, fast), GeneratorStatus::kOk);
    ASSERT_EQ(s->gen.update(s->in, s->out), GeneratorStatus::kOk);
  }
  const VecX before_brake = a.gen.q();
  (void)a.gen.kinematics_at_reference();
  ASSERT_EQ(a.gen.brake(person, a.out), GeneratorStatus::kOk);
  ASSERT_EQ(b.gen.brake(person, b.out), GeneratorStatus::kOk);
  ASSERT_FALSE(bit_equal(a.gen.q(), before_brake));
  for (int k = 0; k < 2; ++k) {  // not asked for: computed by the step
    ASSERT_EQ(a.gen.update(a.in, a.out), GeneratorStatus::kOk);
    ASSERT_EQ(b.gen.update(b.in, b.out), GeneratorStatus::kOk);
    same();
  }
}

// A cloud in the input acts like the same points as primitives (all pairs
// integrated exactly), and a bad or oversized cloud stops the step.
TEST(Generator, CloudInputActsLikeItsPointsAndBadCloudsAreRefused) {
  GeneratorParams p;
  p.max_cloud_points = 40;
  p.cloud.exact_ratio = 1e9;  // every pair by link_field: the same as Point primitives
  Sim with_cloud(p), with_points(p);
  Rng rng(91);
  const VecX q = working_config(rng);
  VecX qd = VecX::Constant(6, 0.2);
  PointCloud cloud;
  std::vector<Obstacle> points;
  for (int i = 0; i < 12; ++i) {
    const Vec3 r = Vec3(0.6, 0.1, 0.7) + rng.vec3(0.3);
    cloud.push_back(r);
    points.push_back(Point{r});
  }
  for (Sim* s : {&with_cloud, &with_points}) {
    ASSERT_EQ(s->gen.reset(q, qd), GeneratorStatus::kOk);
    s->in.target = tool_at(irb140(), q);
  }
  with_cloud.in.cloud = &cloud;
  with_points.in.obstacles = points;
  for (int k = 0; k < 50; ++k) {
    ASSERT_EQ(with_cloud.gen.update(with_cloud.in, with_cloud.out), GeneratorStatus::kOk);
    ASSERT_EQ(with_points.gen.update(with_points.in, with_points.out), GeneratorStatus::kOk);
    EXPECT_NEAR(with_cloud.out.df, with_points.out.df, 1e-9 * with_points.out.df);
    EXPECT_LT((with_cloud.out.q - with_points.out.q).norm(), 1e-12);
  }
  EXPECT_GT(with_cloud.out.df, 0.0);
  // NaN: invalid, braking; too many points: refused.
  PointCloud bad = cloud;
  bad.y[3] = std::numeric_limits<double>::quiet_NaN();
  with_cloud.in.cloud = &bad;
  EXPECT_EQ(with_cloud.gen.update(with_cloud.in, with_cloud.out), GeneratorStatus::kInvalidInput);
  EXPECT_TRUE(with_cloud.out.q.allFinite());
  PointCloud big;
  for (int i = 0; i < 41; ++i) big.push_back(Vec3(1.0, 0.0, 1.0) + rng.vec3(0.1));
  with_cloud.in.cloud = &big;
  EXPECT_EQ(with_cloud.gen.update(with_cloud.in, with_cloud.out),
            GeneratorStatus::kTooManyObstacles);
  GeneratorParams negative;
  negative.max_cloud_points = -1;
  EXPECT_THROW(TrajectoryGenerator(irb140(), negative), std::invalid_argument);
}

TEST(Generator, AttractionIsMinusGradientOfPotential) {
  // J^T K_P(q) e = -grad U^T exactly, in the quadratic and the saturated
  // regions and near theta = pi: central differences of U against the term.
  Sim sim;
  RobotData data(sim.model);
  Rng rng(1);
  const int n = test_count(2000);
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const VecX q = working_config(rng);
    Eigen::Isometry3d target =
        i % 3 == 0 ? random_pose(rng) : tool_at(sim.model, working_config(rng));
    if (i % 7 == 0) {  // rotation error close to pi
      target = tool_at(sim.model, q);
      target.linear() =
          target.linear() * Eigen::AngleAxisd(M_PI - 1e-3, rng.unit()).toRotationMatrix();
    }
    sim.in.target = target;
    ASSERT_EQ(sim.gen.reset(q, VecX::Zero(6)), GeneratorStatus::kOk);
    ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
    const VecX fd = testing::central_gradient(
        [&](const VecX& x) { return potential_at(sim.model, data, x, target, sim.params.gains); },
        q, 1e-6);
    const double err = (sim.out.attraction + fd).norm() / std::max(1.0, fd.norm());
    worst = std::max(worst, err);
    ASSERT_LT(err, 1e-5) << "case " << i << " attraction " << sim.out.attraction.transpose()
                         << " -grad U " << -fd.transpose();
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

// The joint-space potential U = k_d Phi(|q_d - q|): the attraction is -grad U
// (central differences) in every region of Phi (core, braking curve, cruise),
// and Phi' is continuous, non-decreasing (U convex) and zero only at the goal.
TEST(Generator, JointAttractionIsMinusGradientOfItsPotential) {
  Sim sim;
  Rng rng(2);
  const GeneratorGains& g = sim.params.gains;
  const int n = test_count(2000);
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    const VecX q = rng.config(sim.model);
    VecX qd_goal = q;
    const double spread = std::pow(10.0, rng.uniform(-3.0, 0.5));  // 1 mrad to 3 rad away
    for (int k = 0; k < 6; ++k) qd_goal[k] += rng.uniform(-spread, spread);
    qd_goal = qd_goal.cwiseMax(sim.model.lower_limits()).cwiseMin(sim.model.upper_limits());
    sim.in.target.reset();
    sim.in.has_joint_target = true;
    sim.in.joint_target.q = qd_goal;
    sim.gen.plan_joint_move(q, qd_goal, sim.in.joint_target);
    ASSERT_EQ(sim.gen.reset(q, VecX::Zero(6)), GeneratorStatus::kOk);
    ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
    const auto U = [&](const VecX& x) {
      return g.k_d * joint_profile((qd_goal - x).norm(), sim.in.joint_target.speed,
                                   sim.in.joint_target.deceleration, g)
                         .phi;
    };
    EXPECT_NEAR(sim.out.potential, U(q), 1e-9 * (1.0 + U(q)));
    const VecX fd = testing::central_gradient(U, q, 1e-7);
    const double err = (sim.out.attraction + fd).norm() / std::max(1.0, fd.norm());
    worst = std::max(worst, err);
    ASSERT_LT(err, 1e-5) << "case " << i << " r = " << (qd_goal - q).norm();
    EXPECT_LE(sim.out.joint_error_max, sim.out.joint_error + 1e-15);
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
  // Phi' along r for several moves: continuous, non-decreasing, 0 only at 0.
  for (const double speed : {0.05, 0.5, 1.75, 6.0})
    for (const double decel : {0.5, 4.9, 40.0}) {
      double prev = 0.0;
      EXPECT_EQ(joint_profile(0.0, speed, decel, g).speed, 0.0);
      for (double r = 1e-6; r < 1e3; r *= 1.01) {
        const JointProfile p = joint_profile(r, speed, decel, g);
        ASSERT_GT(p.speed, 0.0) << speed << " " << decel << " r " << r;
        ASSERT_GE(p.speed, prev - 1e-12) << speed << " " << decel << " r " << r;
        ASSERT_NEAR(joint_profile(r * (1 + 1e-9), speed, decel, g).speed, p.speed, 1e-6 * speed)
            << "a jump at r " << r;
        ASSERT_LE(p.speed, speed * (1 + 1e-12));
        prev = p.speed;
      }
      EXPECT_NEAR(prev, speed, 1e-12);  // the cruise far away
    }
}

// plan_joint_move: the limiting joint runs exactly at its velocity and
// acceleration limits along the line, the others below theirs.
TEST(Generator, JointMovePlanIsTheSynchronisedProfilesSpeed) {
  Sim sim;
  Rng rng(4);
  for (int i = 0; i < 200; ++i) {
    const VecX a = rng.config(sim.model), b = rng.config(sim.model);
    JointTarget jt;
    sim.gen.plan_joint_move(a, b, jt);
    const VecX u = (b - a).normalized();
    const VecX v = (jt.speed * u).cwiseAbs().cwiseQuotient(sim.gen.velocity_bounds());
    const VecX acc = (jt.deceleration / sim.params.gains.joint_braking_scale * u)
                         .cwiseAbs()
                         .cwiseQuotient(sim.gen.acceleration_bounds());
    EXPECT_NEAR(v.maxCoeff(), 1.0, 1e-12);
    EXPECT_NEAR(acc.maxCoeff(), 1.0, 1e-12);
  }
}

TEST(Generator, QuadraticPotentialWithoutSaturationIsDesignU) {
  // With infinite saturations U is docs/design.md's 1/2 k_p |p_d - p|^2 + 1/2 k_o theta^2.
  GeneratorGains g;
  g.position_saturation = g.orientation_saturation = std::numeric_limits<double>::infinity();
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), b = Eigen::Isometry3d::Identity();
  b.translation() = Vec3(0.3, -0.4, 1.2);
  b.linear() = Eigen::AngleAxisd(2.5, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const TaskError te = task_error(a, b, g);
  EXPECT_NEAR(te.potential, 0.5 * g.k_p * 1.69 + 0.5 * g.k_o * 2.5 * 2.5, 1e-9);
  EXPECT_NEAR(te.orientation_error, 2.5, 1e-12);
  EXPECT_TRUE(te.e.tail<3>().isApprox(2.5 * Vec3(1, 2, 3).normalized(), 1e-12));
  EXPECT_TRUE(te.pull.head<3>().isApprox(g.k_p * Vec3(0.3, -0.4, 1.2), 1e-12));
}

// Passivity of the discrete system, with the integration error derived from
// the scheme. Semi-implicit Euler, a_k from (q_k, qd_k):
//   V_{k+1} - V_k = h qd_k.a_k + h^2/2 |a_k|^2 + gamma (U_{k+1} - U_k)
// and qd_k.a_k = -gamma grad U_k qd_k + qd_k.J^T h_ext + (damping, F mu and
// brake powers, all <= 0). So
//   V_{k+1} - V_k <= h xd_k^T h_ext + E_k,
//   E_k = h^2/2 |a_k|^2 + gamma (U_{k+1} - U_k - h grad U_k qd_k),
// E_k = O(h^2) per step; grad U_k qd_k by central differences along qd_k.
struct EnergyAudit {
  double v0 = 0.0, supplied = 0.0, slack = 0.0, v = 0.0, worst_margin = 1e300;
  double dissipated_evasion = 0.0, dissipated_brake = 0.0;
  int steps = 0;
  int guarded = 0;    // steps the SSM guard cut
  int projected = 0;  // steps the null-space projection took a part of mu out
};

// Softer gains than the defaults, so that the velocity limits are not reached
// either: the property holds for any gains, the audit needs the stage idle.
GeneratorParams audit_params() {
  GeneratorParams p;
  p.gains.k_p = 200.0;
  p.gains.k_o = 40.0;
  p.gains.k_d = 10.0;
  return p;
}

EnergyAudit audit_run(double gamma_in_v, std::uint64_t seed, bool with_static = false,
                      bool joint_goal = false, bool ssm_guard = false,
                      const RobotModel* robot = nullptr) {
  GeneratorParams params = audit_params();
  params.max_static_obstacles = 2;
  params.ssm_guard = ssm_guard;
  params.gains.guard_alpha = params.gains.alpha;  // every term of eq. 5 audited under the guard too
  params.gains.guard_beta = params.gains.beta;
  Sim sim(params, robot != nullptr ? *robot : irb140_unlimited_acceleration());
  RobotData data(sim.model);
  Rng rng(seed);
  const int n = sim.model.dof();
  // Another robot: a configuration at least 0.5 rad inside its limits.
  VecX q0 = robot == nullptr ? working_config(rng) : rng.config(sim.model);
  if (robot != nullptr) {
    const VecX lo = sim.model.lower_limits(), hi = sim.model.upper_limits();
    for (int k = 0; k < n; ++k) q0[k] = std::clamp(q0[k], lo[k] + 0.5, hi[k] - 0.5);
  }
  VecX qg = q0;
  for (int k = 0; k < n; ++k) qg[k] += rng.uniform(-0.3, 0.3);
  const Eigen::Isometry3d target = tool_at(sim.model, qg);
  const auto person =
      testing::paper_person(Vec3(rng.uniform(-0.2, 0.3), rng.uniform(-0.3, 0.3), -0.3));
  sim.in.target = target;
  if (joint_goal) {
    // Slower than the limits, so that the stage stays idle: the property
    // holds for any speed and deceleration.
    sim.in.target.reset();
    sim.in.has_joint_target = true;
    sim.in.joint_target = {qg, 0.3, 1.0};
  }
  sim.in.obstacles = person;
  sim.in.ssm_data_age_s = 0.3;  // a slow tracker: the guard acts often
  sim.in.gamma = 1.0;
  // A table under the tool and a pillar beside the arm, as static obstacles.
  const std::vector<Obstacle> cell{Box{tool_at(sim.model, q0).translation() - Vec3(0, 0, 0.25),
                                       rng.rotation(), Vec3(0.3, 0.3, 0.05)},
                                   Box{Vec3(rng.uniform(-0.3, 0.3), rng.uniform(0.4, 0.6), 0.5),
                                       Eigen::Matrix3d::Identity(), Vec3(0.1, 0.1, 0.5)}};
  if (with_static) sim.in.static_obstacles = cell;
  const double h = sim.params.period_s;
  const auto& gains = sim.params.gains;
  EXPECT_EQ(sim.gen.reset(q0, VecX::Zero(n)), GeneratorStatus::kOk);
  EXPECT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);  // the hold step
  EnergyAudit a;
  VecX q = sim.out.q, qd = sim.out.qd;
  auto U = [&](const VecX& x) {
    if (joint_goal) return gains.k_d * joint_profile((qg - x).norm(), 0.3, 1.0, gains).phi;
    return potential_at(sim.model, data, x, target, gains);
  };
  a.v0 = a.v = 0.5 * qd.squaredNorm() + gamma_in_v * U(q);
  for (int k = 0; k < 1000; ++k) {
    if (k % 50 == 0) {
      sim.in.h_ext.head<3>() = rng.vec3(20.0);
      sim.in.h_ext.tail<3>() = rng.vec3(2.0);
    }
    EXPECT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
    if (sim.out.limited) break;  // the audit covers the steps before the limit stage acts
    ++a.steps;
    a.guarded += sim.out.ssm.valid && sim.out.ssm.speed_scale < 1.0;
    a.projected += sim.out.mu_tool.norm() > 0.0;
    const VecX& acc = sim.out.qdd;
    const double eps = 1e-6;
    const double du_dir = (U(q + eps * qd) - U(q - eps * qd)) / (2 * eps);
    const double u0 = U(q), u1 = U(sim.out.q);
    a.supplied += h * qd.dot(sim.out.external);
    a.slack += std::abs(0.5 * h * h * acc.squaredNorm() + 1.0 * (u1 - u0 - h * du_dir));
    a.dissipated_evasion -= h * sim.out.alpha * qd.dot(sim.out.f_mu);
    a.dissipated_brake -= h * qd.dot(sim.out.brake);
    q = sim.out.q;
    qd = sim.out.qd;
    a.v = 0.5 * qd.squaredNorm() + gamma_in_v * U(q);
    a.worst_margin = std::min(a.worst_margin, a.supplied + a.slack - (a.v - a.v0));
  }
  return a;
}

// A redundant arm with the null-space evasion (docs/generator.md,
// "Null-space evasion"): the projected mu still only dissipates through F,
// so the audit holds on the iiwa 14, toward a pose and toward joints.
TEST(Generator, PassiveWithNullSpaceEvasionOnARedundantArm) {
  static const RobotModel iiwa = [] {
    RobotDescription d = io::load_robot("iiwa14").description();
    for (Joint& j : d.joints) j.limits.acceleration *= 50.0;
    return RobotModel(d);
  }();
  const int runs = std::max(4, test_count(16));
  int projected_runs = 0, audited = 0;
  for (int r = 0; r < runs; ++r) {
    const EnergyAudit a =
        audit_run(1.0, 700 + static_cast<std::uint64_t>(r), r % 4 == 3, r % 2 == 1, false, &iiwa);
    if (a.steps < 50) continue;  // left the limit stage's idle region at once
    ++audited;
    EXPECT_GE(a.worst_margin, -1e-9) << "run " << r << ": V(t) - V(0) exceeded the supplied energy";
    projected_runs += a.projected > 10;
  }
  EXPECT_GT(audited, runs / 2);
  EXPECT_GT(projected_runs, audited / 4);  // the projection acted in the audited steps
}

TEST(Generator, PassiveFromExternalWrenchToVelocity) {
  const int runs = test_count(20);
  int evasive_runs = 0, brake_runs = 0;
  double total_slack = 0.0, total_dissipated = 0.0;
  for (int r = 0; r < runs; ++r) {
    const EnergyAudit a = audit_run(1.0, 100 + static_cast<std::uint64_t>(r));
    ASSERT_GE(a.steps, 400) << "run " << r << ": the limit stage acted early; too little audited";
    EXPECT_GE(a.worst_margin, -1e-9) << "run " << r << ": V(t) - V(0) exceeded the supplied energy";
    total_slack += a.slack;
    total_dissipated += a.supplied - (a.v - a.v0);
    EXPECT_GE(a.dissipated_evasion, -1e-12);
    EXPECT_GE(a.dissipated_brake, -1e-12);
    evasive_runs += a.dissipated_evasion > 1e-6;
    brake_runs += a.dissipated_brake > 1e-6;
  }
  // The tolerance is small against what the runs dissipate: an energy leak of
  // that size would show.
  EXPECT_LT(total_slack, 0.25 * total_dissipated);
  RecordProperty("slack_over_dissipated", std::to_string(total_slack / total_dissipated));
  // The terms were active, so the audit covered them.
  EXPECT_GT(evasive_runs, 0);
  EXPECT_GT(brake_runs, runs / 2);
}

// The SSM guard (danger_field+ssm) scales the step's velocity down: it only
// removes energy, so the audit still holds with it acting.
TEST(Generator, PassiveWithTheSsmGuard) {
  const int runs = std::max(6, test_count(20));  // a few even in the sanitizer build
  int guarded_runs = 0;
  for (int r = 0; r < runs; ++r) {
    const EnergyAudit a =
        audit_run(1.0, 100 + static_cast<std::uint64_t>(r), false, r % 2 == 1, true);
    ASSERT_GE(a.steps, 400) << "run " << r;
    EXPECT_GE(a.worst_margin, -1e-9) << "run " << r << ": V(t) - V(0) exceeded the supplied energy";
    guarded_runs += a.guarded > 10;
  }
  EXPECT_GT(guarded_runs, runs / 4);  // the guard acted in the audited steps
}

// Static obstacles add to grad SDF in mu: F(mu, qd) still removes its power.
TEST(Generator, PassiveWithStaticObstacles) {
  const int runs = test_count(20);
  int evasive_runs = 0;
  for (int r = 0; r < runs; ++r) {
    const EnergyAudit a = audit_run(1.0, 200 + static_cast<std::uint64_t>(r), true);
    ASSERT_GE(a.steps, 400) << "run " << r;
    EXPECT_GE(a.worst_margin, -1e-9) << "run " << r;
    EXPECT_GE(a.dissipated_evasion, -1e-12);
    evasive_runs += a.dissipated_evasion > 1e-6;
  }
  EXPECT_GT(evasive_runs, 0);
}

// Static obstacles shape the evasive term only: DF, the brake and the
// person's clearance are those of the person; grad SDF is the sum.
TEST(Generator, StaticObstaclesEnterTheEvasionNotDfNorTheBrake) {
  GeneratorParams p;
  p.max_static_obstacles = 1;
  Sim a(p), b(p);
  Rng rng(41);
  const VecX q0 = working_config(rng);
  VecX qd0(6);
  for (int k = 0; k < 6; ++k) qd0[k] = rng.uniform(-0.5, 0.5);
  const auto person = testing::paper_person();
  const std::vector<Obstacle> table{Box{tool_at(a.model, q0).translation() - Vec3(0, 0, 0.2),
                                        Eigen::Matrix3d::Identity(), Vec3(0.4, 0.4, 0.05)}};
  for (Sim* s : {&a, &b}) {
    s->in.target = tool_at(s->model, working_config(rng));
    s->in.obstacles = person;
    ASSERT_EQ(s->gen.reset(q0, qd0), GeneratorStatus::kOk);
    ASSERT_EQ(s->gen.update(s->in, s->out), GeneratorStatus::kOk);  // the hold step
  }
  b.in.target = a.in.target;
  b.in.static_obstacles = table;
  ASSERT_EQ(a.gen.update(a.in, a.out), GeneratorStatus::kOk);
  ASSERT_EQ(b.gen.update(b.in, b.out), GeneratorStatus::kOk);
  EXPECT_EQ(a.out.df, b.out.df);
  EXPECT_EQ(a.out.min_clearance, b.out.min_clearance);
  EXPECT_TRUE(bit_equal(a.out.brake, b.out.brake));
  EXPECT_GT(b.out.static_field.sdf, 0.0);
  EXPECT_TRUE(std::isfinite(b.out.static_min_clearance));
  EXPECT_FALSE(std::isfinite(a.out.static_min_clearance));
  // Within static_band_m of the cell its grad SDF weighs smoothstep(1 - c / band).
  const double c = b.out.static_min_clearance, band = p.gains.static_band_m;
  const double x = std::clamp(1.0 - c / band, 0.0, 1.0);
  ASSERT_GT(x, 0.0) << "the table within the band: " << c << " m";
  EXPECT_LT((b.out.grad_sdf_total - b.out.field.grad_sdf_q -
             x * x * (3.0 - 2.0 * x) * b.out.static_field.grad_sdf_q)
                .norm(),
            1e-12 * (1.0 + b.out.grad_sdf_total.norm()));
  EXPECT_GT((b.out.mu - a.out.mu).norm(), 0.0);
  // Beyond the band the cell does not deflect the arm at all.
  Sim far(p);
  const std::vector<Obstacle> far_table{
      Box{tool_at(far.model, q0).translation() - Vec3(0, 0, band + 0.6),
          Eigen::Matrix3d::Identity(), Vec3(0.1, 0.1, 0.05)}};
  far.in.target = a.in.target;
  far.in.obstacles = person;
  ASSERT_EQ(far.gen.reset(q0, qd0), GeneratorStatus::kOk);
  ASSERT_EQ(far.gen.update(far.in, far.out), GeneratorStatus::kOk);
  far.in.static_obstacles = far_table;
  ASSERT_EQ(far.gen.update(far.in, far.out), GeneratorStatus::kOk);
  ASSERT_GT(far.out.static_min_clearance, band);
  EXPECT_TRUE(bit_equal(far.out.mu, a.out.mu));
  // Invalid or too many static obstacles stop the step like any bad input.
  const std::vector<Obstacle> bad{Box{Vec3(0, 0, NAN), Eigen::Matrix3d::Identity(), Vec3::Ones()}};
  b.in.static_obstacles = bad;
  EXPECT_EQ(b.gen.update(b.in, b.out), GeneratorStatus::kInvalidInput);
  EXPECT_TRUE(b.out.q.allFinite());
  const std::vector<Obstacle> two{table[0], table[0]};
  b.in.static_obstacles = two;
  EXPECT_EQ(b.gen.update(b.in, b.out), GeneratorStatus::kTooManyObstacles);
}

// The same audit towards a joint-space goal.
TEST(Generator, PassiveTowardsAJointGoal) {
  const int runs = test_count(20);
  int evasive_runs = 0;
  for (int r = 0; r < runs; ++r) {
    const EnergyAudit a = audit_run(1.0, 300 + static_cast<std::uint64_t>(r), r % 2 == 1, true);
    ASSERT_GE(a.steps, 400) << "run " << r;
    EXPECT_GE(a.worst_margin, -1e-9) << "run " << r;
    EXPECT_GE(a.dissipated_evasion, -1e-12);
    EXPECT_GE(a.dissipated_brake, -1e-12);
    evasive_runs += a.dissipated_evasion > 1e-6;
  }
  EXPECT_GT(evasive_runs, 0);
  EXPECT_LT(audit_run(0.5, 300, false, true).worst_margin, -1e-4);  // and it can fail
}

TEST(Generator, PassivityAuditDetectsAWrongPotential) {
  // The same audit with V built on U/2 must fail: the test can fail.
  const EnergyAudit a = audit_run(0.5, 100);
  EXPECT_LT(a.worst_margin, -1e-3);
}

// The paper's person somewhere within reach of the IRB 140's working poses.
std::vector<Obstacle> person_near_the_arm(Rng& rng) {
  return testing::paper_person(
      Vec3(rng.uniform(-0.5, 0.3), rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.0)));
}

// The campaigns' kinetic brake (scenarios/machine_tending.yaml, shared_bench.yaml).
GeneratorParams campaign_brake_params() {
  GeneratorParams p;
  p.gains.beta = 10.0;
  p.gains.max_brake = 60.0;
  return p;
}

// A joint velocity of norm `speed` (rad/s) in a random direction.
VecX random_velocity(Rng& rng, int n, double speed) {
  VecX qd(n);
  for (int k = 0; k < n; ++k) qd[k] = rng.uniform(-1.0, 1.0);
  return qd * (speed / qd.norm());
}

TEST(Generator, NoSpuriousEquilibria) {
  Sim sim;
  Rng rng(3);
  const int n = test_count(10000);
  double min_ratio = 1e300;
  int evading = 0;
  for (int i = 0; i < n; ++i) {
    const VecX q = working_config(rng);
    const auto person = person_near_the_arm(rng);
    sim.in.obstacles = person;
    sim.in.target = i % 2 == 0 ? random_pose(rng) : tool_at(sim.model, working_config(rng));
    // Every third case a joint-space goal.
    sim.in.has_joint_target = i % 3 == 2;
    if (sim.in.has_joint_target) {
      sim.in.target.reset();
      sim.in.joint_target.q = rng.config(sim.model);
      sim.gen.plan_joint_move(q, sim.in.joint_target.q, sim.in.joint_target);
    }
    // At rest: -gamma grad U + alpha mu vanishes only where grad U does.
    ASSERT_EQ(sim.gen.reset(q, VecX::Zero(6)), GeneratorStatus::kOk);
    ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
    const double gu = sim.out.attraction.norm();
    ASSERT_GT(gu, 1e-9);
    const double ratio = (sim.out.attraction + sim.out.alpha * sim.out.mu).norm() / gu;
    min_ratio = std::min(min_ratio, ratio);
    ASSERT_GT(ratio, 1e-6) << "case " << i;
    evading += sim.out.alpha * sim.out.mu.norm() > 0.01 * gu;
    // Moving: F mu never accelerates along qd, the brake only dissipates.
    VecX qd(6);
    for (int k = 0; k < 6; ++k) qd[k] = rng.uniform(-1.0, 1.0);
    ASSERT_EQ(sim.gen.reset(q, qd), GeneratorStatus::kOk);
    ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
    const double scale = qd.norm() * sim.out.mu.norm();
    ASSERT_LE(qd.dot(sim.out.f_mu), 1e-12 * scale) << "case " << i;
    const double brake_power = qd.dot(sim.out.brake);
    ASSERT_LE(brake_power, 0.0) << "case " << i;
    // Euler: qd . dDF/dqd = lambda2 DDF.
    const double lambda2 = sim.params.field.lambda2;
    ASSERT_NEAR(brake_power, -sim.out.beta * lambda2 * sim.out.ddf,
                1e-9 * (1.0 + sim.out.beta * sim.out.ddf))
        << "case " << i;
  }
  RecordProperty("min_ratio", std::to_string(min_ratio));
  EXPECT_GT(evading, n / 4) << "the evasive term was rarely active: the test would be vacuous";
}

// The iiwa with the null-space evasion: at rest the projected term is
// shorter than the attraction by the bound of docs/generator.md ("Null-space
// evasion"), 1 - alpha G |grad SDF|^2 / (|grad SDF|^2 + g^2), toward a pose
// and toward joints; and a product alpha x gain above 1 is refused.
TEST(Generator, NoSpuriousEquilibriaWithNullSpaceEvasion) {
  const RobotModel iiwa = io::load_robot("iiwa14");
  Rng rng(35);
  const auto inner = [&] {  // 0.5 rad inside every limit
    VecX q = rng.config(iiwa);
    for (int k = 0; k < 7; ++k)
      q[k] = std::clamp(q[k], iiwa.lower_limits()[k] + 0.5, iiwa.upper_limits()[k] - 0.5);
    return q;
  };
  const int n = test_count(4000);
  int evading = 0;
  for (const double gain : {1.0, 0.5}) {
    GeneratorParams p;
    p.gains.null_space_gain = gain;
    Sim sim(p, iiwa);
    const double g0 = p.gains.alpha_gradient;
    for (int i = 0; i < n / 2; ++i) {
      const VecX q = inner();
      const auto person = testing::paper_person(
          Vec3(rng.uniform(-0.8, 0.3), rng.uniform(-0.6, 0.6), rng.uniform(-0.8, 0.0)));
      sim.in.obstacles = person;
      sim.in.has_joint_target = i % 3 == 2;
      if (sim.in.has_joint_target) {
        sim.in.target.reset();
        sim.in.joint_target.q = inner();
        sim.gen.plan_joint_move(q, sim.in.joint_target.q, sim.in.joint_target);
      } else {
        sim.in.target = tool_at(iiwa, inner());
      }
      ASSERT_EQ(sim.gen.reset(q, VecX::Zero(7)), GeneratorStatus::kOk);
      ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk) << "case " << i;
      const double gu = sim.out.attraction.norm();
      ASSERT_GT(gu, 1e-9);
      // alpha(q) = alpha / (|grad SDF|^2 + g^2): |grad SDF|^2 from it.
      const double grad2 = sim.out.alpha > 0.0 ? p.gains.alpha / sim.out.alpha - g0 * g0 : 0.0;
      const double bound = 1.0 - p.gains.alpha * gain * grad2 / (grad2 + g0 * g0);
      const double ratio = (sim.out.attraction + sim.out.alpha * sim.out.mu).norm() / gu;
      ASSERT_GE(ratio, bound - 1e-9) << "case " << i;
      ASSERT_GT(ratio, 1e-6) << "case " << i;
      evading += sim.out.alpha * sim.out.mu.norm() > 0.01 * gu;
    }
  }
  EXPECT_GT(evading, n / 20)
      << "the projected evasion was rarely active: the test would be vacuous";
  GeneratorParams too_strong;
  too_strong.gains.null_space_gain = 1.5;
  try {
    TrajectoryGenerator gen(iiwa, too_strong);
    ADD_FAILURE() << "alpha x null_space_gain = 1.5 was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("null_space_gain"), std::string::npos) << e.what();
  }
  // A non-redundant arm does not project: any gain is accepted there.
  (void)TrajectoryGenerator(irb140(), too_strong);
}

TEST(Generator, ReachesGoals) {
  // Default gains; the numbers are reported (bench/goal_sweep compares gains).
  const testing::GoalTrials r =
      testing::run_goal_trials(irb140(), GeneratorParams{}, std::max(40, test_count(200)), 5);
  r.print();
  EXPECT_GE(r.near.reached, 0.95 * r.near.tried);
  EXPECT_GE(r.far.reached, 0.75 * r.far.tried);
  EXPECT_GE(r.obstructed.reached, 0.9 * r.obstructed.tried);
  EXPECT_GT(r.obstructed.min_clearance, 0.0);
}

// Every reference inside the limits and consistent with the step before.
void expect_within_limits(const RobotModel& model, const GeneratorParams& p, const VecX& q_prev,
                          const VecX& qd_prev, const GeneratorOutput& out, int step) {
  const double h = p.period_s;
  for (int k = 0; k < model.dof(); ++k) {
    const JointLimits& l = model.joints()[static_cast<std::size_t>(k)].limits;
    ASSERT_TRUE(std::isfinite(out.q[k]) && std::isfinite(out.qd[k]) && std::isfinite(out.qdd[k]));
    ASSERT_GE(out.q[k], l.lower) << "step " << step << " joint " << k;
    ASSERT_LE(out.q[k], l.upper) << "step " << step << " joint " << k;
    ASSERT_LE(std::abs(out.qd[k]), l.velocity * (1 + 1e-12)) << "step " << step << " joint " << k;
    ASSERT_LE(std::abs(out.qdd[k]), l.acceleration * (1 + 1e-12)) << "step " << step;
    // No jump: consecutive references differ by what the limits allow.
    ASSERT_LE(std::abs(out.qd[k] - qd_prev[k]), l.acceleration * h * (1 + 1e-9) + 1e-12);
    ASSERT_LE(std::abs(out.q[k] - q_prev[k]), l.velocity * h * (1 + 1e-9) + 1e-12);
  }
}

// Random states, goals outside the workspace or on the limits, obstacles
// inside the robot and huge pushes: every reference within the limits, no jump.
// Returns the fewest steps the limit stage changed in a run.
int adversarial_limits_run(const GeneratorParams& params) {
  Sim sim(params);
  int fewest_limited = std::numeric_limits<int>::max();
  Rng rng(7);
  const int runs = test_count(30);
  for (int r = 0; r < runs; ++r) {
    const VecX q0 = rng.config(sim.model);
    VecX qd0(6);
    for (int k = 0; k < 6; ++k) qd0[k] = rng.uniform(-0.2, 0.2);
    std::vector<Obstacle> obs;
    RobotData d(sim.model);
    forward_kinematics(sim.model, d, q0);
    // An obstacle inside the robot: along a link, and a sphere around the wrist.
    obs.push_back(Segment{d.link_segments[1].a, d.link_segments[1].b});
    obs.push_back(Sphere{d.link_segments[3].b, 0.3});
    Eigen::Isometry3d goal = random_pose(rng);
    goal.translation() = rng.unit() * 5.0;  // outside the workspace
    sim.in.target = goal;
    // Every other run a joint goal on the limits, at the fastest plan.
    sim.in.has_joint_target = r % 2 == 1;
    if (sim.in.has_joint_target) {
      sim.in.target.reset();
      for (int k = 0; k < 6; ++k)
        sim.in.joint_target.q[k] =
            rng.chance(0.5) ? sim.model.lower_limits()[k] : sim.model.upper_limits()[k];
      sim.gen.plan_joint_move(q0, sim.in.joint_target.q, sim.in.joint_target);
    }
    sim.in.obstacles = obs;
    sim.in.ssm_data_age_s = 0.1;
    sim.in.gamma = 1.0;
    EXPECT_EQ(sim.gen.reset(q0, qd0), GeneratorStatus::kOk);
    VecX q = q0, qd = qd0;
    int limited = 0;
    for (int k = 0; k < 1500; ++k) {
      if (k % 25 == 0) {  // huge, random pushes
        sim.in.h_ext.head<3>() = rng.vec3(1e5);
        sim.in.h_ext.tail<3>() = rng.vec3(1e4);
      }
      EXPECT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk)
          << "run " << r << " step " << k;
      expect_within_limits(sim.model, sim.params, q, qd, sim.out, k);
      if (::testing::Test::HasFatalFailure()) return 0;
      limited += sim.out.limited;
      q = sim.out.q;
      qd = sim.out.qd;
    }
    fewest_limited = std::min(fewest_limited, limited);
  }
  return fewest_limited;
}

TEST(Generator, LimitsHoldUnderAdversarialInput) {
  EXPECT_GT(adversarial_limits_run({}), 100);  // the stage was exercised in every run
}

// The SSM guard on: the obstacles inside the robot stop it (sigma = 0), at
// the limits and without a jump, whatever the pushes.
TEST(Generator, LimitsHoldUnderAdversarialInputWithTheSsmGuard) {
  GeneratorParams p;
  p.ssm_guard = true;
  p.gains.guard_alpha = p.gains.alpha;  // the field's evasion and brake act under the guard too
  p.gains.guard_beta = p.gains.beta;
  (void)adversarial_limits_run(p);
}

TEST(Generator, LimitStageKeepsBrakingDistanceAtTheBounds) {
  // Full speed towards a bound with a request to go on: the stage brakes in
  // time and stops at the bound, never past it.
  const double lower = -1.0, upper = 1.0, v_max = 3.0, a_max = 7.0, h = 0.004;
  Rng rng(8);
  for (int run = 0; run < test_count(200); ++run) {
    const double sign = run % 2 == 0 ? 1.0 : -1.0;
    double q = rng.uniform(-0.5, 0.5), qd = 0.0;
    double max_q = -1e9, min_q = 1e9;
    for (int k = 0; k < 2000; ++k) {
      bool feasible = false;
      const double requested = sign * rng.uniform(0.0, 1e3);
      const double a = TrajectoryGenerator::limit_acceleration(q, qd, requested, lower, upper,
                                                               v_max, a_max, h, &feasible);
      ASSERT_TRUE(feasible) << "run " << run << " step " << k;
      ASSERT_LE(std::abs(a), a_max * (1 + 1e-12));
      qd += a * h;
      q += qd * h;
      ASSERT_LE(std::abs(qd), v_max * (1 + 1e-12));
      max_q = std::max(max_q, q);
      min_q = std::min(min_q, q);
    }
    ASSERT_LE(max_q, upper + 1e-12);
    ASSERT_GE(min_q, lower - 1e-12);
    // It does get close: the stage is not over-conservative.
    if (sign > 0)
      EXPECT_GT(max_q, upper - 0.01);
    else
      EXPECT_LT(min_q, lower + 0.01);
  }
}

TEST(Generator, LimitStageReportsAnInfeasibleState) {
  bool feasible = true;
  // At the bound with full speed towards it: cannot stop in time.
  const double a =
      TrajectoryGenerator::limit_acceleration(0.999, 3.0, 0.0, -1, 1, 3, 7, 0.004, &feasible);
  EXPECT_FALSE(feasible);
  EXPECT_DOUBLE_EQ(a, -7.0);  // hardest braking
}

TEST(Generator, FirstReferenceEqualsMeasuredState) {
  Sim sim;
  Rng rng(9);
  for (int i = 0; i < test_count(50); ++i) {
    Sim fresh;
    fresh.in.has_measured = true;
    fresh.in.measured_q = working_config(rng);
    for (int k = 0; k < 6; ++k) fresh.in.measured_qd[k] = rng.uniform(-0.5, 0.5);
    fresh.in.target = random_pose(rng);
    const auto person = testing::paper_person();
    fresh.in.obstacles = person;
    ASSERT_FALSE(fresh.gen.initialised());
    ASSERT_EQ(fresh.gen.update(fresh.in, fresh.out), GeneratorStatus::kOk);
    EXPECT_TRUE(bit_equal(fresh.out.q, fresh.in.measured_q));
    EXPECT_TRUE(bit_equal(fresh.out.qd, fresh.in.measured_qd));
    EXPECT_EQ(fresh.out.qdd.norm(), 0.0);
  }
  // Without a measured state there is nothing to start from.
  EXPECT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kNotInitialised);
}

TEST(Generator, NonFiniteInputBrakesWithoutNaN) {
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity()};
  Rng rng(10);
  const auto person = testing::paper_person();
  // Each way an input can be corrupted.
  const std::vector<std::function<void(GeneratorInput&, std::vector<Obstacle>&, double)>> corrupt =
      {
          [](GeneratorInput& in, auto&, double x) { in.measured_q[2] = x; },
          [](GeneratorInput& in, auto&, double x) { in.measured_qd[4] = x; },
          [](GeneratorInput& in, auto&, double x) { in.target->translation()[1] = x; },
          [](GeneratorInput& in, auto&, double x) { in.target->linear()(0, 2) = x; },
          [](GeneratorInput& in, auto&, double x) { in.gamma = x; },
          [](GeneratorInput& in, auto&, double x) { in.h_ext[3] = x; },
          [](GeneratorInput&, auto& obs, double x) { std::get<Segment>(obs[1]).b[0] = x; },
          [](GeneratorInput&, auto& obs, double x) { std::get<Triangle>(obs[4]).c[2] = x; },
          [](GeneratorInput&, auto& obs, double x) { std::get<Sphere>(obs[5]).radius = x; },
          [](GeneratorInput&, auto& obs, double x) { obs.push_back(Point{Vec3(x, 0, 0)}); },
      };
  for (std::size_t c = 0; c < corrupt.size(); ++c)
    for (double x : bad) {
      Sim sim;
      std::vector<Obstacle> obs = person;
      const VecX q0 = working_config(rng);
      VecX qd0 = VecX::Constant(6, 0.8);
      ASSERT_EQ(sim.gen.reset(q0, qd0), GeneratorStatus::kOk);
      sim.in.target = random_pose(rng);
      sim.in.has_measured = true;
      sim.in.measured_q = q0;
      sim.in.obstacles = obs;
      ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
      corrupt[c](sim.in, obs, x);
      sim.in.obstacles = obs;
      VecX q_prev = sim.out.q, qd_prev = sim.out.qd;
      for (int k = 0; k < 100; ++k) {
        ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kInvalidInput)
            << "corruption " << c << " value " << x;
        expect_within_limits(sim.model, sim.params, q_prev, qd_prev, sim.out, k);
        // Braking: the speed of every joint only decreases.
        ASSERT_TRUE((sim.out.qd.cwiseAbs().array() <= qd_prev.cwiseAbs().array() + 1e-15).all());
        q_prev = sim.out.q;
        qd_prev = sim.out.qd;
      }
      EXPECT_EQ(sim.out.qd.norm(), 0.0) << "not at standstill after 0.4 s of braking";
    }
}

TEST(Generator, WeightingIsFiniteForAnAlmostStillArm) {
  // Found in the head_on scenario: after a suspension q̇ ~ 1e-170, |q̇|^2
  // underflows to 0 and P(q̇) mu was NaN. Now finite and still q̇ᵀFμ <= 0.
  Sim sim;
  const auto person = testing::paper_person(Vec3(-0.2, 0.0, -0.3));
  sim.in.obstacles = person;
  Rng rng(14);
  int positive = 0;
  for (int i = 0; i < 200; ++i) {
    sim.in.target = random_pose(rng);
    for (double scale : {1e-170, 1e-160, 1e-300, 1e-320}) {
      VecX qd(6);
      for (int k = 0; k < 6; ++k) qd[k] = scale * rng.uniform(-1.0, 1.0);
      ASSERT_EQ(sim.gen.reset(working_config(rng), qd), GeneratorStatus::kOk);
      ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk) << "scale " << scale;
      ASSERT_TRUE(sim.out.f_mu.allFinite());
      positive += sim.out.mu.dot(qd) > 0.0;
      // stableNorm: |q̇| itself would underflow here.
      const double nq = qd.stableNorm(), power_scale = nq * sim.out.mu.stableNorm();
      ASSERT_LE(qd.dot(sim.out.f_mu), (nq > 1e-150 ? 1e-12 : 1.0) * power_scale)
          << "scale " << scale;
    }
  }
  EXPECT_GT(positive, 100);  // the projected branch was taken
}

TEST(Generator, WrongSizesAndBadStatesAreRejected) {
  Sim sim;
  EXPECT_EQ(sim.gen.reset(VecX::Zero(5), VecX::Zero(5)), GeneratorStatus::kInvalidInput);
  VecX q = VecX::Zero(6);
  q[1] = 2.5;  // beyond joint 2's upper limit (110 deg)
  EXPECT_EQ(sim.gen.reset(q, VecX::Zero(6)), GeneratorStatus::kLimitInfeasible);
  EXPECT_FALSE(sim.gen.initialised());
  EXPECT_EQ(sim.gen.reset(VecX::Zero(6), VecX::Constant(6, 100.0)),
            GeneratorStatus::kLimitInfeasible);
  ASSERT_EQ(sim.gen.reset(VecX::Zero(6), VecX::Zero(6)), GeneratorStatus::kOk);
  sim.in.has_measured = true;
  sim.in.measured_q = VecX::Zero(4);
  EXPECT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kInvalidInput);
  EXPECT_TRUE(sim.out.q.allFinite());
}

TEST(Generator, TrackingErrorIsReported) {
  Sim sim;
  ASSERT_EQ(sim.gen.reset(VecX::Zero(6), VecX::Zero(6)), GeneratorStatus::kOk);
  sim.in.has_measured = true;
  sim.in.measured_q = VecX::Zero(6);
  ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
  sim.in.measured_q[3] = 1.5 * sim.params.max_tracking_error;
  EXPECT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kTrackingError);
}

TEST(Generator, TooManyObstaclesIsReported) {
  GeneratorParams p;
  p.max_obstacles = 2;
  Sim sim(p);
  const auto person = testing::paper_person();
  sim.in.obstacles = person;
  ASSERT_EQ(sim.gen.reset(VecX::Zero(6), VecX::Zero(6)), GeneratorStatus::kOk);
  EXPECT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kTooManyObstacles);
  EXPECT_TRUE(sim.out.q.allFinite());
}

TEST(Generator, DeterministicBitForBit) {
  Rng rng(11);
  const VecX q0 = working_config(rng);
  const Eigen::Isometry3d target = tool_at(irb140(), working_config(rng));
  auto run = [&](std::vector<VecX>& qs, std::vector<VecX>& qds, std::vector<double>& dfs) {
    Sim sim;
    const auto person = testing::paper_person(Vec3(-0.2, 0.0, -0.3));
    sim.in.obstacles = person;
    sim.in.target = target;
    Rng push(12);
    (void)sim.gen.reset(q0, VecX::Zero(6));
    for (int k = 0; k < 500; ++k) {
      if (k % 20 == 0) sim.in.h_ext.head<3>() = push.vec3(50.0);
      (void)sim.gen.update(sim.in, sim.out);
      qs.push_back(sim.out.q);
      qds.push_back(sim.out.qdd_requested);
      dfs.push_back(sim.out.df);
    }
  };
  std::vector<VecX> q1, q2, r1, r2;
  std::vector<double> d1, d2;
  run(q1, r1, d1);
  run(q2, r2, d2);
  for (std::size_t k = 0; k < q1.size(); ++k) {
    ASSERT_TRUE(bit_equal(q1[k], q2[k])) << "step " << k;
    ASSERT_TRUE(bit_equal(r1[k], r2[k])) << "step " << k;
    ASSERT_EQ(std::memcmp(&d1[k], &d2[k], sizeof(double)), 0) << "step " << k;
  }
}

TEST(Generator, SubstepsConvergeToTheSameTrajectory) {
  // Halving the step changes the path by O(h): 1, 2 and 4 substeps.
  Rng rng(13);
  const VecX q0 = working_config(rng);
  VecX qg = q0;
  for (int k = 0; k < 6; ++k) qg[k] += 0.3;
  const Eigen::Isometry3d target = tool_at(irb140(), qg);
  std::vector<VecX> finals;
  for (int substeps : {1, 2, 4}) {
    GeneratorParams p;
    p.substeps = substeps;
    Sim sim(p);
    sim.in.target = target;
    (void)sim.gen.reset(q0, VecX::Zero(6));
    (void)sim.gen.update(sim.in, sim.out);
    for (int k = 0; k < 100; ++k) ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
    finals.push_back(sim.out.q);
  }
  const double d12 = (finals[0] - finals[1]).norm(), d24 = (finals[1] - finals[2]).norm();
  EXPECT_GT(d12, 0.0);
  EXPECT_LT(d24, 0.75 * d12);  // first order: about half
}

TEST(Generator, SlowsDownNearAPerson) {
  // The same motion with and without the paper's person in its path (the
  // supervisor is not involved): the kinetic brake and the evasion lower the speed.
  const testing::PassBy alone = testing::pass_by_person(irb140(), GeneratorParams{}, false);
  const testing::PassBy near = testing::pass_by_person(irb140(), GeneratorParams{}, true);
  near.print(alone);
  EXPECT_GT(alone.time_to_goal, 0.0);
  EXPECT_GT(near.time_to_goal, 0.0);  // and still gets there
  EXPECT_LT(near.peak_tool_speed, 0.75 * alone.peak_tool_speed);
  EXPECT_GT(near.min_clearance,
            0.0);  // keeping clear of a person in the path is the supervisor's job
}

TEST(Generator, SuspendedArmYieldsToAPush) {
  // No target (gamma = 0, U = 0): an admittance. A push along +y moves the tool along +y.
  Sim sim;
  VecX q0(6);
  q0 << 0.0, 0.3, -0.3, 0.0, 0.8, 0.0;
  ASSERT_EQ(sim.gen.reset(q0, VecX::Zero(6)), GeneratorStatus::kOk);
  sim.in.target.reset();
  sim.in.gamma = 0.0;
  sim.in.h_ext.head<3>() = Vec3(0.0, 40.0, 0.0);
  const Vec3 p0 = tool_at(sim.model, q0).translation();
  for (int k = 0; k < 250; ++k) ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
  const Vec3 moved = tool_at(sim.model, sim.out.q).translation() - p0;
  // Unit joint inertia: the tool moves along J J^T f, within 90 deg of f.
  EXPECT_GT(moved.y(), 0.05);
  EXPECT_GT(moved.normalized().y(), 0.7);
  EXPECT_EQ(sim.out.attraction.norm(), 0.0);
  EXPECT_EQ(sim.out.mu.norm(), 0.0);
  // Let go: damping brings it to rest.
  sim.in.h_ext.setZero();
  for (int k = 0; k < 500; ++k) ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
  EXPECT_LT(sim.out.qd.norm(), 1e-3);
}

// The kinetic brake's explicit step (docs/generator.md, "beta"): with the
// campaigns' brake (beta 10, max_brake 60) and a person near, beta |dDF/dqd|
// reaches thousands per second, far past 2/h, so an uncapped step reversed
// the velocity it braked and grew it. Now one step takes at most the velocity
// along dDF/dqd: it never reverses it and never raises |qd|, at any speed.
TEST(Generator, TheBrakesStepNeverReversesNorRaisesTheSpeed) {
  const GeneratorParams params = campaign_brake_params();
  Sim sim(params);
  Rng rng(71);
  const int n = test_count(4000);
  const double h = params.period_s;
  int capped = 0;
  for (int i = 0; i < n; ++i) {
    const VecX q = working_config(rng);
    const auto person = person_near_the_arm(rng);
    sim.in.obstacles = person;
    sim.in.target.reset();
    sim.in.gamma = 0.0;  // the suspension: no goal, so no mu
    // Speeds from 1e-9 to 1 rad/s, log-uniform: the direction drawn first.
    VecX qd = random_velocity(rng, 6, 1.0);
    qd *= std::pow(10.0, rng.uniform(-9.0, 0.0));
    ASSERT_EQ(sim.gen.reset(q, qd), GeneratorStatus::kOk);
    ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
    const VecX& d = sim.out.field.grad_df_qd;
    const VecX after = qd + h * sim.out.brake;
    ASSERT_LE(after.norm(), qd.norm() * (1.0 + 1e-12)) << "case " << i;
    ASSERT_GE(after.dot(d), -1e-12 * qd.norm() * d.norm()) << "case " << i;
    // The schedule's beta, before the step's cap.
    const double schedule =
        std::min(params.gains.beta * std::min(1.0, qd.norm()), params.gains.max_brake / d.norm());
    capped += sim.out.beta < schedule * (1.0 - 1e-9);
  }
  EXPECT_GT(capped, n / 10) << "the cap rarely acted: the test would be vacuous";
}

// Found in the shared-bench campaign (episode 7012, danger_field): suspended
// beside a person, an arm at rest to 1e-13 rad/s was driven by the brake's
// step to 0.02 rad/s, chattering at max_brake every cycle, and drifted down
// into the bench. Now it stays at rest.
TEST(Generator, ASuspendedArmBesideAPersonStaysAtRest) {
  Sim sim(campaign_brake_params());
  Rng rng(72);
  const int n = test_count(20);
  for (int i = 0; i < n; ++i) {
    const VecX q0 = working_config(rng);
    const auto person = person_near_the_arm(rng);
    sim.in.obstacles = person;
    sim.in.target.reset();
    sim.in.gamma = 0.0;
    const VecX qd0 = random_velocity(rng, 6, 1e-13);
    ASSERT_EQ(sim.gen.reset(q0, qd0), GeneratorStatus::kOk);
    double fastest = 0.0;
    for (int k = 0; k < 500; ++k) {
      ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk);
      fastest = std::max(fastest, sim.out.qd.norm());
    }
    EXPECT_LE(fastest, 1e-13 * (1.0 + 1e-9)) << "case " << i << ": DF " << sim.out.df;
    EXPECT_LT((sim.out.q - q0).norm(), 1e-12) << "case " << i;
  }
}

TEST(Generator, InvalidParametersNameTheParameter) {
  const auto message = [](auto mutate) {
    GeneratorParams p;
    mutate(p);
    try {
      p.validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message([](GeneratorParams& p) { p.period_s = 0; }).find("period_s"),
            std::string::npos);
  EXPECT_NE(message([](GeneratorParams& p) { p.gains.k_d = -1; }).find("k_d"), std::string::npos);
  EXPECT_NE(message([](GeneratorParams& p) { p.gains.alpha = NAN; }).find("alpha"),
            std::string::npos);
  EXPECT_NE(
      message([](GeneratorParams& p) { p.limits.velocity_scale = 1.5; }).find("velocity_scale"),
      std::string::npos);
  EXPECT_NE(message([](GeneratorParams& p) { p.substeps = 0; }).find("substeps"),
            std::string::npos);
  EXPECT_NE(message([](GeneratorParams& p) { p.field.k1 = -1; }).find("k1"), std::string::npos);
  EXPECT_EQ(message([](GeneratorParams&) {}), "no error");
}

}  // namespace
}  // namespace dangerfield

namespace dangerfield {
namespace {

// The robot's speed slider (GeneratorInput::velocity_limit_scale): the
// velocity limits follow it down no faster than the arm brakes (no jump, the
// limit stage feasible), up at once; bad values are refused.
TEST(Generator, TheSpeedSliderScalesTheVelocityLimitsWithoutAJump) {
  Rng rng(73);
  const int runs = test_count(20);
  int braked = 0;  // runs faster than the slider allows when it moved
  for (int r = 0; r < runs; ++r) {
    Sim sim;
    const VecX q0 = sim.model.lower_limits() * 0.6;
    const VecX goal = sim.model.upper_limits() * 0.6;
    sim.in.has_joint_target = true;
    sim.in.joint_target.q = goal;
    sim.gen.plan_joint_move(q0, goal, sim.in.joint_target);
    ASSERT_EQ(sim.gen.reset(q0, VecX::Zero(6)), GeneratorStatus::kOk);
    const VecX& v = sim.gen.velocity_bounds();
    const VecX& a = sim.gen.acceleration_bounds();
    const double h = sim.gen.params().period_s;
    const double slider = rng.uniform(0.05, 0.9);
    const int switch_at = 60 + static_cast<int>(rng.uniform(0.0, 200.0));
    VecX qd_before = VecX::Zero(6);
    double ratio_after = 0.0;
    for (int i = 0; i < 1500; ++i) {
      sim.in.velocity_limit_scale = i < switch_at ? 1.0 : slider;
      ASSERT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kOk)
          << "run " << r << " step " << i;
      for (int k = 0; k < 6; ++k) {
        // Never more than the acceleration limit from one step to the next.
        ASSERT_LE(std::abs(sim.out.qd[k] - qd_before[k]), a[k] * h * (1.0 + 1e-9) + 1e-12)
            << "run " << r << " step " << i << " joint " << k;
        if (i > switch_at + 400)
          ratio_after = std::max(ratio_after, std::abs(sim.out.qd[k]) / v[k]);
        if (i == switch_at && std::abs(sim.out.qd[k]) > (slider + 0.05) * v[k]) ++braked;
      }
      qd_before = sim.out.qd;
      sim.in.has_measured = true;
      sim.in.measured_q = sim.out.q;
    }
    EXPECT_LE(ratio_after, slider + 1e-9) << "run " << r;
    EXPECT_NEAR(sim.gen.velocity_limit_scale(), slider, 1e-12);
  }
  EXPECT_GT(braked, 0);
  // Refused: 0 (the robot does not move: the caller holds instead), negative, above 1, NaN.
  for (const double bad : {0.0, -0.5, 1.5, std::numeric_limits<double>::quiet_NaN()}) {
    Sim sim;
    ASSERT_EQ(sim.gen.reset(working_config(rng), VecX::Zero(6)), GeneratorStatus::kOk);
    sim.in.target = random_pose(rng);
    sim.in.velocity_limit_scale = bad;
    EXPECT_EQ(sim.gen.update(sim.in, sim.out), GeneratorStatus::kInvalidInput) << bad;
  }
}

}  // namespace
}  // namespace dangerfield
