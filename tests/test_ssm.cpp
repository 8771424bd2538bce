// Speed and separation monitoring (ISO/TS 15066 5.5.4): S_p against hand
// computation, the speed scale against its definition, the approach speed
// against finite differences, the monitor against signed_clearance, and the
// generator's SSM guard.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "dangerfield/generator.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/ssm.hpp"
#include "goal_trials.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

using testing::Rng;
using testing::test_count;

const RobotModel& irb140() {
  static const RobotModel model = io::load_robot("irb140");
  return model;
}

// A random pose and velocity (|qd| <= 2 rad/s) of the IRB 140, kinematics
// and link Jacobians computed, and the paper's person somewhere in reach.
std::vector<Obstacle> random_state(Rng& rng, RobotData& data, VecX& qd) {
  const RobotModel& model = irb140();
  const VecX q = rng.config(model);
  qd.resize(model.dof());
  for (int k = 0; k < model.dof(); ++k) qd[k] = rng.uniform(-2.0, 2.0);
  forward_kinematics(model, data, q);
  compute_link_jacobians(model, data);
  return testing::paper_person(rng.vec3(0.6));
}

SsmParams hand_params() {
  SsmParams p;
  p.stop_delay_s = 0.1;
  p.intrusion_m = 0.1;
  p.sensor_error_m = 0.05;
  p.robot_error_m = 0.01;
  return p;
}

// Worked by hand: S = 1.0 m (beyond 0.5 m: v_h = 1.6), v_r = 0.5 m/s,
// T_r = 0.2 s, braking 0.3 s after a 0.1 s delay (T_s = 0.4 s):
// S_h = 1.6 x 0.6 = 0.96, S_r = 0.5 x 0.2 = 0.1, S_s = 0.5 x (0.1 + 0.15) =
// 0.125, C + Z_d + Z_r = 0.16: S_p = 1.345.
TEST(Ssm, ProtectiveSeparationByHand) {
  const SsmTerms t = protective_separation(hand_params(), 1.0, 0.5, 0.2, 0.3);
  EXPECT_DOUBLE_EQ(t.human_speed, 1.6);
  EXPECT_DOUBLE_EQ(t.stopping_time, 0.4);
  EXPECT_NEAR(t.s_h, 0.96, 1e-15);
  EXPECT_NEAR(t.s_r, 0.1, 1e-15);
  EXPECT_NEAR(t.s_s, 0.125, 1e-15);
  EXPECT_NEAR(t.constant, 0.16, 1e-15);
  EXPECT_NEAR(t.required, 1.345, 1e-14);
  EXPECT_NEAR(t.margin(), -0.345, 1e-14);
  // Within 0.5 m the person is taken to move at 2.0 m/s: S_h = 2.0 x 0.6.
  const SsmTerms near = protective_separation(hand_params(), 0.4, 0.5, 0.2, 0.3);
  EXPECT_NEAR(near.s_h, 1.2, 1e-15);
  EXPECT_NEAR(near.required, 1.585, 1e-14);
  // Moving away counts as no approach: S_r = S_s = 0.
  const SsmTerms away = protective_separation(hand_params(), 1.0, -0.7, 0.2, 0.3);
  EXPECT_EQ(away.approach_speed, 0.0);
  EXPECT_EQ(away.s_r + away.s_s, 0.0);
  EXPECT_NEAR(away.required, 0.96 + 0.16, 1e-14);
}

TEST(Ssm, BrakingTimeIsTheSlowestJointsAtItsLimit) {
  VecX qd(3), a(3);
  qd << 1.0, -3.0, 0.5;
  a << 2.0, 10.0, 0.25;
  EXPECT_DOUBLE_EQ(braking_time(qd, a), 2.0);  // joint 2: 0.5 / 0.25
  EXPECT_EQ(braking_time(VecX::Zero(3), a), 0.0);
}

// sigma is the largest scale with S_p(sigma) <= S: S_p at sigma is within
// S, and just above sigma it is not (or sigma is 1, or 0 when even rest is
// too close).
TEST(Ssm, SpeedScaleIsTheLargestThatKeepsTheSeparation) {
  Rng rng(15066);
  const int runs = test_count(20000);
  int interior = 0;
  for (int r = 0; r < runs; ++r) {
    SsmParams p;
    p.reaction_s = rng.uniform(0.0, 0.1);
    p.stop_delay_s = rng.chance(0.3) ? 0.0 : rng.uniform(0.0, 0.2);
    p.intrusion_m = rng.uniform(0.0, 0.1);
    p.guard_margin_m = rng.chance(0.5) ? 0.0 : rng.uniform(0.0, 0.1);
    const double s = rng.uniform(-0.1, 2.0), v = rng.uniform(-0.5, 2.5);
    const double tr = rng.uniform(0.0, 0.4), tb = rng.chance(0.2) ? 0.0 : rng.uniform(0.0, 0.8);
    const double sigma = largest_speed_scale(p, s, v, tr, tb);
    ASSERT_GE(sigma, 0.0);
    ASSERT_LE(sigma, 1.0);
    // S_p at the v_h the scale plans with (near ahead of near_distance_m),
    // kept with the guard's margin to spare.
    SsmParams q = p;
    q.human_speed = q.human_speed_near = speed_scale_human_speed(p, s, tr, tb);
    const double keep = s - p.guard_margin_m;
    const auto sp = [&](double x) {
      return protective_separation(q, s, x * v, tr, x * tb).required;
    };
    if (sp(0.0) > keep) {
      EXPECT_EQ(sigma, 0.0) << "run " << r;
      continue;
    }
    EXPECT_LE(sp(sigma), keep + 1e-12) << "run " << r;
    if (sigma < 1.0) {
      ++interior;
      EXPECT_NEAR(sp(sigma), keep, 1e-12) << "run " << r;
      EXPECT_GT(sp(std::min(1.0, sigma + 1e-6)), keep) << "run " << r;
    }
  }
  EXPECT_GT(interior, runs / 10);  // the root was exercised, not only the ends
}

TEST(Ssm, SpeedScaleDegenerateCases) {
  const SsmParams p = hand_params();
  EXPECT_EQ(largest_speed_scale(p, 0.0, 1.0, 0.1, 0.2), 0.0);    // touching
  EXPECT_EQ(largest_speed_scale(p, -0.2, 0.0, 0.0, 0.0), 0.0);   // overlapping, at rest
  EXPECT_EQ(largest_speed_scale(p, 100.0, 1.0, 0.1, 0.2), 1.0);  // far away
  EXPECT_EQ(largest_speed_scale(p, std::nan(""), 1.0, 0.1, 0.2), 0.0);
  // At rest (v_r = 0, no braking) the separation needed is v_h (T_r + delay)
  // + C + Z, v_h the near speed when the person could be within 0.5 m by then.
  EXPECT_EQ(largest_speed_scale(p, 0.6 * 2.0 + 0.16 + 1e-9, 0.0, 0.5, 0.0), 1.0);
  EXPECT_EQ(largest_speed_scale(p, 0.6 * 2.0 + 0.16 - 1e-9, 0.0, 0.5, 0.0), 0.0);
  EXPECT_EQ(speed_scale_human_speed(p, 0.6 * 2.0 + 0.16, 0.5, 0.0), 2.0);
  EXPECT_EQ(speed_scale_human_speed(p, 0.5 + 0.6 * 2.0 + 1e-9, 0.5, 0.0), 1.6);
}

TEST(Ssm, InvalidParametersNameTheParameter) {
  const auto key_of = [](SsmParams p) {
    try {
      p.validate();
    } catch (const Error& e) {
      return e.key();
    }
    return std::string("no error");
  };
  SsmParams p;
  EXPECT_EQ(key_of(p), "no error");
  p.human_speed = 0.0;
  EXPECT_EQ(key_of(p), "human_speed");
  p = {};
  p.human_speed_near = 1.0;  // below human_speed
  EXPECT_EQ(key_of(p), "human_speed_near");
  p = {};
  p.reaction_s = -1.0;
  EXPECT_EQ(key_of(p), "reaction_s");
  p = {};
  p.sensor_error_m = std::nan("");
  EXPECT_EQ(key_of(p), "sensor_error_m");
  p = {};
  p.guard_margin_m = -0.01;
  EXPECT_EQ(key_of(p), "guard_margin_m");
}

// v_r is minus the rate of change of the distance from the link point to a
// fixed point of the person: central differences along qd.
TEST(Ssm, ApproachSpeedIsTheDistancesRateOfChange) {
  const RobotModel& model = irb140();
  RobotData data(model), moved(model);
  Rng rng(42);
  const int runs = test_count(200);
  for (int r = 0; r < runs; ++r) {
    const VecX q = rng.config(model);
    VecX qd(model.dof());
    for (int k = 0; k < model.dof(); ++k) qd[k] = rng.uniform(-1.0, 1.0);
    forward_kinematics(model, data, q);
    compute_link_jacobians(model, data);
    const int link = rng.integer(0, static_cast<int>(model.links().size()) - 1);
    const double s = rng.uniform();
    const Segment& seg = data.link_segments[static_cast<std::size_t>(link)];
    const Vec3 on_link = seg.a + s * (seg.b - seg.a);
    const Vec3 person = on_link + rng.unit() * rng.uniform(0.2, 1.0);
    const Vec3 toward = (person - on_link).normalized();
    const auto distance = [&](double eps) {
      forward_kinematics(model, moved, q + eps * qd);
      const Segment& m = moved.link_segments[static_cast<std::size_t>(link)];
      return (person - (m.a + s * (m.b - m.a))).norm();
    };
    const double eps = 1e-6;
    const double fd = -(distance(eps) - distance(-eps)) / (2 * eps);
    EXPECT_NEAR(approach_speed(data, link, s, toward, qd), fd, 1e-7) << "run " << r;
  }
}

// LinkEndVelocities: one product per link end, the same bits as
// approach_speed()'s per pair, a zero `toward` (overlap) included; the
// field's own (FieldResult::link_velocities) are the same workspace's values.
TEST(Ssm, LinkEndVelocitiesGiveApproachSpeedsBitForBit) {
  const RobotModel& model = irb140();
  RobotData data(model);
  LinkEndVelocities velocities(model);
  EXPECT_EQ(LinkEndVelocities().size(), 0u);
  ASSERT_EQ(velocities.size(), model.links().size());
  const DangerField field(model, FieldParams{}, 1);
  FieldResult result = field.make_result();
  const std::vector<Obstacle> person{Point{Vec3(0.6, 0.3, 0.9)}};
  Rng rng(43);
  const int runs = test_count(200);
  for (int r = 0; r < runs; ++r) {
    forward_kinematics(model, data, rng.config(model));
    compute_link_jacobians(model, data);
    VecX qd(model.dof());
    for (int k = 0; k < model.dof(); ++k) qd[k] = rng.uniform(-2.0, 2.0);
    velocities.update(data, qd);
    ASSERT_EQ(field.evaluate(data, qd, person, result), FieldStatus::kOk);
    for (int link = 0; link < static_cast<int>(model.links().size()); ++link) {
      const double s = rng.chance(0.2) ? (rng.chance(0.5) ? 0.0 : 1.0) : rng.uniform();
      const Vec3 toward = rng.chance(0.2) ? Vec3::Zero() : rng.unit();
      ASSERT_EQ(approach_speed(velocities, link, s, toward),
                approach_speed(data, link, s, toward, qd))
          << "run " << r << " link " << link;
      ASSERT_EQ(result.link_velocities.a(link), velocities.a(link)) << "run " << r;
      ASSERT_EQ(result.link_velocities.b(link), velocities.b(link)) << "run " << r;
    }
  }
}

// The monitor's separations are signed_clearance's; its worst pair is the
// least margin; scaling the velocity by its speed_scale leaves every pair's
// margin >= 0; no person, too many and overlapping have their own results.
TEST(Ssm, MonitorFindsTheWorstPairAndASafeScale) {
  const RobotModel& model = irb140();
  RobotData data(model);
  const VecX decel = model.acceleration_limits();
  SsmMonitor monitor(model, SsmParams{}, decel, 6);
  Rng rng(5);
  const int runs = test_count(300);
  int scaled = 0;
  for (int r = 0; r < runs; ++r) {
    VecX qd;
    const auto person = random_state(rng, data, qd);
    ASSERT_TRUE(monitor.measure(data, person));
    SsmResult res;
    const double tr = rng.uniform(0.0, 0.3);
    monitor.evaluate(data, qd, tr, res);
    ASSERT_TRUE(res.valid);
    double min_s = 1e300, min_margin = 1e300;
    const double tb = braking_time(qd, decel);
    for (std::size_t i = 0; i < model.links().size(); ++i)
      for (std::size_t j = 0; j < person.size(); ++j) {
        const double s =
            signed_clearance(data.link_segments[i], model.links()[i].radius, person[j]);
        min_s = std::min(min_s, s);
        const ClosestPoints cp = closest_points(data.link_segments[i], person[j]);
        const Vec3 n = s > 0.0 && cp.distance > 1e-12
                           ? Vec3((cp.on_second - cp.on_first) / cp.distance)
                           : Vec3::Zero();
        const double v = approach_speed(data, static_cast<int>(i), cp.s, n, qd);
        min_margin =
            std::min(min_margin, protective_separation(monitor.params(), s, v, tr, tb).margin());
      }
    EXPECT_DOUBLE_EQ(res.min_separation, min_s);
    EXPECT_DOUBLE_EQ(res.worst.margin(), min_margin);
    // At the scaled velocity no pair is short of S_p.
    SsmResult at_scale;
    monitor.evaluate(data, res.speed_scale * qd, tr, at_scale);
    if (res.speed_scale > 0.0) {
      EXPECT_GE(at_scale.worst.margin(), -1e-12) << "run " << r;
    }
    scaled += res.speed_scale > 0.0 && res.speed_scale < 1.0;
  }
  EXPECT_GT(scaled, runs / 10);

  // No person: nothing to keep apart from.
  ASSERT_TRUE(monitor.measure(data, {}));
  SsmResult none;
  monitor.evaluate(data, VecX::Ones(model.dof()), 0.1, none);
  EXPECT_FALSE(none.valid);
  EXPECT_EQ(none.speed_scale, 1.0);
  EXPECT_TRUE(std::isinf(none.min_separation));
  // More primitives than the workspace, or an invalid one: refused.
  const std::vector<Obstacle> seven(7, Obstacle{Sphere{Vec3(2, 0, 0), 0.1}});
  EXPECT_FALSE(monitor.measure(data, seven));
  EXPECT_FALSE(monitor.measure(data, std::vector<Obstacle>{Sphere{Vec3(2, 0, 0), -1.0}}));
  // A person around the tool: overlapping, every motion is approach, stop.
  const Vec3 tool = data.link_segments.back().b;
  ASSERT_TRUE(monitor.measure(data, std::vector<Obstacle>{Sphere{tool, 0.2}}));
  SsmResult inside;
  monitor.evaluate(data, VecX::Zero(model.dof()), 0.1, inside);
  EXPECT_LT(inside.min_separation, 0.0);
  EXPECT_EQ(inside.speed_scale, 0.0);
}

// Each obstacle with its own T_r (several people, each as old as their own
// frame): all equal is the single-T_r evaluation bit for bit; apart, the
// worst margin is the least over the pairs of their own S_p, and the speed
// scale keeps every pair.
TEST(Ssm, EachObstacleWithItsOwnReactionTime) {
  const RobotModel& model = irb140();
  RobotData data(model);
  const VecX decel = model.acceleration_limits();
  SsmMonitor monitor(model, SsmParams{}, decel, 6);
  Rng rng(6);
  for (int r = 0; r < test_count(200); ++r) {
    VecX qd;
    const auto person = random_state(rng, data, qd);
    ASSERT_TRUE(monitor.measure(data, person));
    const double tr = rng.uniform(0.0, 0.3);
    const std::vector<double> same(person.size(), tr);
    SsmResult a, b;
    monitor.evaluate(data, qd, tr, a);
    monitor.evaluate(data, qd, same, b);
    EXPECT_EQ(a.worst.margin(), b.worst.margin());
    EXPECT_EQ(a.speed_scale, b.speed_scale);
    std::vector<double> own(person.size());
    for (double& t : own) t = rng.uniform(0.0, 0.5);
    SsmResult c;
    monitor.evaluate(data, qd, own, c);
    const double tb = braking_time(qd, decel);
    double least = 1e300;
    for (const SsmPair& p : monitor.pairs()) {
      const double v = approach_speed(data, p.link, p.s, p.toward, qd);
      least = std::min(least, protective_separation(monitor.params(), p.separation, v,
                                                    own[static_cast<std::size_t>(p.obstacle)], tb)
                                  .margin());
    }
    EXPECT_EQ(c.worst.margin(), least);
    EXPECT_EQ(c.worst.reaction_time, own[static_cast<std::size_t>(c.worst_obstacle)]);
    SsmResult at_scale;
    monitor.evaluate(data, c.speed_scale * qd, own, at_scale);
    if (c.speed_scale > 0.0) {
      EXPECT_GE(at_scale.worst.margin(), -1e-12) << "run " << r;
    }
    // Too few values: the others' T_r is unbounded, their S_p infinite.
    SsmResult short_list;
    monitor.evaluate(data, qd, std::span<const double>(own).first(1), short_list);
    ASSERT_GT(person.size(), 1u);
    EXPECT_EQ(short_list.speed_scale, 0.0);
    EXPECT_TRUE(std::isinf(short_list.worst.required));
  }
}

// The generator's guard: with a person in reach, each step's velocity is cut
// to what S >= S_p allows (or braked towards it at the limits), never more
// than the unguarded step's; limits hold, no jump, and the person's
// separation at the new state keeps S_p whenever the brake was not needed.
TEST(Ssm, GuardOnlyRemovesSpeedAndKeepsTheSeparation) {
  const RobotModel& model = irb140();
  GeneratorParams plain, guarded;
  guarded.ssm_guard = true;
  guarded.gains.guard_alpha = plain.gains.alpha;  // the same field's terms: only the guard differs
  guarded.gains.guard_beta = plain.gains.beta;
  TrajectoryGenerator a(model, plain), b(model, guarded);
  GeneratorInput in = a.make_input();
  GeneratorOutput oa = a.make_output(), ob = b.make_output();
  Rng rng(9);
  const int runs = std::max(6, test_count(20));  // a few even in the sanitizer build
  int cut = 0, kept = 0;
  RobotData data(model);
  SsmMonitor check(model, guarded.ssm, b.acceleration_bounds(), guarded.max_obstacles);
  for (int r = 0; r < runs; ++r) {
    const VecX q0 = testing::working_config(rng);
    VecX qg = q0;
    for (int k = 0; k < 6; ++k) qg[k] += rng.uniform(-1.0, 1.0);
    qg = qg.cwiseMax(model.lower_limits()).cwiseMin(model.upper_limits());
    in.has_joint_target = true;
    a.plan_joint_move(q0, qg, in.joint_target);
    in.joint_target.q = qg;
    const auto person = testing::paper_person(rng.vec3(0.4) + Vec3(0.2, 0, -0.2));
    in.obstacles = person;
    in.ssm_data_age_s = rng.uniform(0.0, 0.25);
    ASSERT_EQ(b.reset(q0, VecX::Zero(6)), GeneratorStatus::kOk);
    ASSERT_EQ(b.update(in, ob), GeneratorStatus::kOk);  // the hold step
    VecX q = ob.q, qd = ob.qd;
    for (int k = 0; k < 400; ++k) {
      // The unguarded step from the same state, for comparison.
      ASSERT_EQ(a.reset(q, qd), GeneratorStatus::kOk);
      ASSERT_EQ(a.update(in, oa), GeneratorStatus::kOk);  // hold
      ASSERT_EQ(a.update(in, oa), GeneratorStatus::kOk);
      ASSERT_EQ(b.update(in, ob), GeneratorStatus::kOk) << "run " << r << " step " << k;
      ASSERT_TRUE(ob.ssm.valid);
      const double h = guarded.period_s;
      for (int j = 0; j < 6; ++j) {
        const JointLimits& l = model.joints()[static_cast<std::size_t>(j)].limits;
        ASSERT_LE(std::abs(ob.qd[j] - qd[j]), l.acceleration * h * (1 + 1e-9) + 1e-12);
        ASSERT_GE(ob.q[j], l.lower);
        ASSERT_LE(ob.q[j], l.upper);
      }
      if (ob.ssm.speed_scale < 1.0) {
        ++cut;
        // Slower than the unguarded step, the guard never adds speed.
        EXPECT_LE(ob.qd.norm(), std::max(oa.qd.norm(), qd.norm()) + 1e-12);
        if (!ob.limited && ob.ssm.speed_scale > 0.0) {
          // Reached in one step: S >= S_p at the state the step started from
          // (sigma 0: too close even at rest, the arm stops).
          forward_kinematics(model, data, q);
          compute_link_jacobians(model, data);
          ASSERT_TRUE(check.measure(data, person));
          SsmResult res;
          check.evaluate(data, ob.qd, in.ssm_data_age_s + h, res);
          EXPECT_GE(res.worst.margin(), -1e-9) << "run " << r << " step " << k;
          ++kept;
        }
      }
      q = ob.q;
      qd = ob.qd;
    }
  }
  RecordProperty("steps_cut", cut);
  RecordProperty("cut_and_kept", kept);
  std::printf("steps cut %d, of them reached in one step %d\n", cut, kept);
  EXPECT_GT(cut, 5 * runs);
  EXPECT_GT(kept, runs);
}

// Hand guiding (SUSPENDED) is not SSM: the guard stays off, the arm yields.
TEST(Ssm, GuardIsOffWhileHandGuiding) {
  const RobotModel& model = irb140();
  GeneratorParams p;
  p.ssm_guard = true;
  TrajectoryGenerator gen(model, p);
  GeneratorInput in = gen.make_input();
  GeneratorOutput out = gen.make_output();
  Rng rng(3);
  const VecX q0 = testing::working_config(rng);
  RobotData data(model);
  forward_kinematics(model, data, q0);
  const Vec3 tool = tool_pose(model, data).translation();
  const std::vector<Obstacle> hand{Sphere{tool + Vec3(0.05, 0, 0), 0.04}};
  in.obstacles = hand;
  in.gamma = 0.0;
  in.h_ext.head<3>() = Vec3(-40.0, 0.0, 0.0);
  in.hand_guiding = true;
  ASSERT_EQ(gen.reset(q0, VecX::Zero(6)), GeneratorStatus::kOk);
  for (int k = 0; k < 50; ++k) ASSERT_EQ(gen.update(in, out), GeneratorStatus::kOk);
  EXPECT_FALSE(out.ssm.valid);
  EXPECT_GT(out.qd.norm(), 0.01);  // it moves with the push
  // The same push with the guard on: the hand is within S_p, no motion.
  in.hand_guiding = false;
  ASSERT_EQ(gen.reset(q0, VecX::Zero(6)), GeneratorStatus::kOk);
  for (int k = 0; k < 50; ++k) ASSERT_EQ(gen.update(in, out), GeneratorStatus::kOk);
  EXPECT_TRUE(out.ssm.valid);
  EXPECT_EQ(out.ssm.speed_scale, 0.0);
  EXPECT_LT(out.qd.norm(), 1e-12);
  // A guarded step needs a finite age for the person's data.
  in.ssm_data_age_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(gen.update(in, out), GeneratorStatus::kInvalidInput);
}

}  // namespace
}  // namespace dangerfield
