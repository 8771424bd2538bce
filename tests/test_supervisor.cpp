// The safety supervisor (paper Fig. 6): suspension with hysteresis, smooth
// resume, protective stop and recovery, task progress, the transition log.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/supervisor.hpp"
#include "test_util.hpp"

namespace dangerfield {
namespace {

const RobotModel& irb140() {
  static const RobotModel model = io::load_robot("irb140");
  return model;
}

VecX home() {
  VecX q(6);
  q << 0.0, 0.3, -0.3, 0.0, 0.8, 0.0;
  return q;
}

Eigen::Isometry3d tool_at(const VecX& q) {
  RobotData data(irb140());
  forward_kinematics(irb140(), data, q);
  return tool_pose(irb140(), data);
}

// A ball beside the tool at home: near, mid and far positions.
Sphere ball(double y) { return Sphere{Vec3(0.6, y, 0.65), 0.1}; }
constexpr double kNear = 0.45, kMid = 0.8, kMid2 = 1.0, kFar = 2.5;

double df_at_home(double y) {
  const DangerField field(irb140(), FieldParams{}, 1);
  RobotData data(irb140());
  forward_kinematics(irb140(), data, home());
  compute_link_jacobians(irb140(), data);
  FieldResult r = field.make_result();
  const Obstacle o = ball(y);
  EXPECT_EQ(field.evaluate(data, VecX::Zero(6), std::span<const Obstacle>(&o, 1), r),
            FieldStatus::kOk);
  return r.df;
}

// Thresholds between the ball's positions: near > sup > mid > inf > far.
SupervisorParams thresholds() {
  SupervisorParams p;
  p.df_sup = 0.5 * (df_at_home(kNear) + df_at_home(kMid));
  p.df_inf = 0.5 * (df_at_home(kMid) + df_at_home(kFar));
  p.min_suspension_s = 0.5;
  p.gamma_ramp_s = 0.5;
  p.recovery_hold_s = 0.5;
  return p;
}

Task two_waypoints(int cycles, double dwell_s = 0.2) {
  VecX qa = home(), qb = home();
  qa[0] -= 0.3;
  qb[0] += 0.3;
  qb[2] += 0.2;
  Task t;
  t.waypoints = {{"pick", tool_at(qa), dwell_s, 0.005, 0.02, 1.745e-3, qa},
                 {"place", tool_at(qb), dwell_s, 0.005, 0.02, 1.745e-3, qb}};
  t.cycles = cycles;
  return t;
}

Task hold_home() {
  Task t;
  t.waypoints = {{"home", tool_at(home()), 1e6, 0.005, 0.02, 1.745e-3, home()}};
  return t;
}

// A cell whose robot tracks the reference exactly; the ball is the person.
struct Cell {
  Supervisor sup;
  SupervisorInput in;
  SupervisorOutput out;
  std::vector<Obstacle> obstacles{ball(kFar)};
  VecX q_meas = home();
  double t = 0.0;
  std::vector<Transition> log;
  VecX q_prev, qd_prev, qdd_prev;
  double max_dq_ratio = 0.0, max_dqd_ratio = 0.0;  // consecutive-reference steps over the limits
  bool have_prev = false;

  explicit Cell(Task task, SupervisorParams p = thresholds(), GeneratorParams g = {})
      : sup(irb140(), g, p, std::move(task)), in(sup.make_input()), out(sup.make_output()) {}

  SupervisorState step() {
    in.t_s = t;
    in.has_measured = true;
    in.measured_q = q_meas;
    in.obstacles = obstacles;
    const SupervisorState s = sup.update(in, out);
    Transition tr;
    while (sup.pop_transition(tr)) log.push_back(tr);
    if (out.reference_valid) {
      const GeneratorOutput& g = out.generator;
      EXPECT_TRUE(g.q.allFinite() && g.qd.allFinite() && g.qdd.allFinite()) << "t " << t;
      if (have_prev) {
        const VecX v = irb140().velocity_limits(), a = irb140().acceleration_limits();
        const double h = sup.generator().params().period_s;
        max_dq_ratio = std::max(max_dq_ratio,
                                ((g.q - q_prev).cwiseAbs().array() / (v.array() * h)).maxCoeff());
        max_dqd_ratio = std::max(
            max_dqd_ratio, ((g.qd - qd_prev).cwiseAbs().array() / (a.array() * h)).maxCoeff());
      }
      EXPECT_TRUE(check_limits(irb140(), g.q, g.qd, g.qdd, 1e-9).ok()) << "t " << t;
      q_prev = g.q;
      qd_prev = g.qd;
      qdd_prev = g.qdd;
      have_prev = true;
      q_meas = g.q;
    }
    t += sup.generator().params().period_s;
    return s;
  }
  void run_for(double seconds) {
    const double end = t + seconds;
    while (t < end - 1e-9) step();
  }
  int count(SupervisorState to) const {
    int n = 0;
    for (const Transition& tr : log) n += tr.to == to;
    return n;
  }
};

TEST(Supervisor, ThresholdsOfTheseTestsAreOrdered) {
  const SupervisorParams p = thresholds();
  EXPECT_GT(df_at_home(kNear), p.df_sup);
  EXPECT_LT(df_at_home(kMid), p.df_sup);
  EXPECT_GT(df_at_home(kMid2), p.df_inf);
  EXPECT_LT(df_at_home(kFar), p.df_inf);
}

TEST(Supervisor, WaitsForTheMeasuredStateBeforeSendingAnything) {
  Cell cell(two_waypoints(1));
  cell.in.t_s = 0.0;
  cell.in.has_measured = false;
  EXPECT_EQ(cell.sup.update(cell.in, cell.out), SupervisorState::kStarting);
  EXPECT_FALSE(cell.out.reference_valid);
  cell.step();
  EXPECT_EQ(cell.out.state, SupervisorState::kRunning);
  EXPECT_TRUE(cell.out.reference_valid);
  EXPECT_EQ(cell.out.generator.q, home());  // the first reference is the measured state
}

TEST(Supervisor, CompletesTheTaskAndLogsEveryTransition) {
  Cell cell(two_waypoints(2));
  int last_waypoint = -1, waypoint_changes = 0;
  while (cell.t < 30.0 && cell.step() != SupervisorState::kDone) {
    if (cell.out.waypoint != last_waypoint) ++waypoint_changes;
    last_waypoint = cell.out.waypoint;
  }
  ASSERT_EQ(cell.out.state, SupervisorState::kDone) << "not done after 30 s";
  EXPECT_EQ(cell.out.cycles_completed, 2);
  EXPECT_EQ(cell.out.cycle, 1);
  EXPECT_EQ(cell.log.back().cycle, 1);
  EXPECT_EQ(waypoint_changes, 4);  // pick, place, pick, place
  ASSERT_EQ(cell.log.size(), 2u);
  EXPECT_EQ(cell.log[0].reason, TransitionReason::kStarted);
  EXPECT_EQ(cell.log[0].from, SupervisorState::kStarting);
  EXPECT_EQ(cell.log[1].reason, TransitionReason::kTaskComplete);
  EXPECT_GT(cell.log[1].t_s, cell.log[0].t_s);
  EXPECT_EQ(cell.sup.transitions_total(), 2);
  EXPECT_EQ(cell.sup.transitions_dropped(), 0);
  // Done means holding the last pose.
  cell.run_for(1.0);
  EXPECT_EQ(cell.out.state, SupervisorState::kDone);
  EXPECT_LT(cell.out.generator.position_error, 0.005);
  EXPECT_LE(cell.max_dq_ratio, 1.0 + 1e-9);
  EXPECT_LE(cell.max_dqd_ratio, 1.0 + 1e-9);
}

TEST(Supervisor, SuspendsAboveSupAndResumesBelowInfFromTheInterruptedWaypoint) {
  Cell cell(two_waypoints(1, 1.0));
  // Let it reach the first waypoint and start the second leg.
  while (cell.t < 20.0 && cell.out.waypoint == 0) cell.step();
  ASSERT_EQ(cell.out.waypoint, 1);
  cell.run_for(0.2);
  const double t_near = cell.t;
  cell.obstacles[0] = ball(kNear);
  cell.run_for(0.1);
  ASSERT_EQ(cell.out.state, SupervisorState::kSuspended);
  EXPECT_EQ(cell.out.gamma, 0.0);
  EXPECT_EQ(cell.out.generator.attraction.norm(), 0.0);
  const Transition& s = cell.log.back();
  EXPECT_EQ(s.reason, TransitionReason::kFieldAboveSup);
  EXPECT_GT(s.df, cell.sup.params().df_sup);
  EXPECT_GE(s.t_s, t_near);
  EXPECT_EQ(s.waypoint, 1);
  // Ball between the thresholds: stays suspended.
  cell.obstacles[0] = ball(kMid);
  cell.run_for(2.0);
  EXPECT_EQ(cell.out.state, SupervisorState::kSuspended);
  // Ball gone: resumes the interrupted waypoint, after the minimum time.
  cell.obstacles[0] = ball(kFar);
  cell.step();
  EXPECT_EQ(cell.out.state, SupervisorState::kRunning);
  EXPECT_EQ(cell.log.back().reason, TransitionReason::kFieldBelowInf);
  EXPECT_LT(cell.log.back().df, cell.sup.params().df_inf);
  EXPECT_EQ(cell.out.waypoint, 1);
  while (cell.t < 30.0 && cell.step() != SupervisorState::kDone) {
  }
  EXPECT_EQ(cell.out.state, SupervisorState::kDone);
  EXPECT_EQ(cell.count(SupervisorState::kSuspended), 1);
  EXPECT_LE(cell.max_dq_ratio, 1.0 + 1e-9);
  EXPECT_LE(cell.max_dqd_ratio, 1.0 + 1e-9);
}

TEST(Supervisor, FieldBetweenTheThresholdsDoesNotChatter) {
  Cell cell(hold_home());
  cell.run_for(0.5);
  // Oscillating between DF_inf and DF_sup while running: no transition.
  for (int i = 0; i < 40; ++i) {
    cell.obstacles[0] = ball(i % 2 == 0 ? kMid : kMid2);
    cell.run_for(0.05);
  }
  EXPECT_EQ(cell.out.state, SupervisorState::kRunning);
  EXPECT_EQ(cell.log.size(), 1u);  // only the start
  // One spike above DF_sup, then the same oscillation: suspended throughout.
  cell.obstacles[0] = ball(kNear);
  cell.run_for(0.05);
  for (int i = 0; i < 40; ++i) {
    cell.obstacles[0] = ball(i % 2 == 0 ? kMid : kMid2);
    cell.run_for(0.05);
  }
  EXPECT_EQ(cell.out.state, SupervisorState::kSuspended);
  EXPECT_EQ(cell.log.size(), 2u);
  // And a field chattering around DF_sup itself suspends once.
  cell.obstacles[0] = ball(kFar);
  cell.run_for(1.0);
  ASSERT_EQ(cell.out.state, SupervisorState::kRunning);
  for (int i = 0; i < 40; ++i) {
    cell.obstacles[0] = ball(i % 2 == 0 ? kNear : kMid);
    cell.run_for(0.02);
  }
  EXPECT_EQ(cell.count(SupervisorState::kSuspended), 2);
  EXPECT_EQ(cell.log.size(), 4u);
}

TEST(Supervisor, GammaRampsUpWithoutAJumpInAcceleration) {
  Cell cell(two_waypoints(1, 1.0));
  while (cell.t < 20.0 && cell.out.waypoint == 0) cell.step();
  cell.obstacles[0] = ball(kNear);
  cell.run_for(0.6);
  ASSERT_EQ(cell.out.state, SupervisorState::kSuspended);
  cell.run_for(1.0);  // comes to rest
  cell.obstacles[0] = ball(kFar);
  double gamma_prev = 0.0, max_dgamma = 0.0, max_dqdd = 0.0;
  VecX qdd_prev = cell.out.generator.qdd;
  const double h = 0.004, ramp = cell.sup.params().gamma_ramp_s;
  for (int k = 0; k < 200; ++k) {
    cell.step();
    max_dgamma = std::max(max_dgamma, std::abs(cell.out.gamma - gamma_prev));
    max_dqdd = std::max(max_dqdd, (cell.out.generator.qdd - qdd_prev).cwiseAbs().maxCoeff());
    gamma_prev = cell.out.gamma;
    qdd_prev = cell.out.generator.qdd;
  }
  EXPECT_EQ(cell.out.state, SupervisorState::kRunning);
  EXPECT_EQ(cell.out.gamma, 1.0);
  EXPECT_LE(max_dgamma, 1.5 * h / ramp + 1e-12);  // smoothstep's steepest slope
  // Compare: switching gamma straight to 1 would step qdd by the whole attraction.
  EXPECT_LT(max_dqdd, 0.1 * cell.out.generator.attraction.norm() + 0.5);
}

// Data older than max_obstacle_age_s are not a stop: the person is their
// reachable set (the arm goes on, as slowly as that set asks). Blind for
// longer than max_blind_s, the arm stops.
TEST(Supervisor, StaleObstacleDataBrakesToAProtectiveStopAndRecovers) {
  SupervisorParams p = thresholds();
  Cell cell(two_waypoints(1, 1.0), p);
  while (cell.t < 10.0 && cell.out.generator.qd.norm() < 0.3) cell.step();
  ASSERT_EQ(cell.out.state, SupervisorState::kRunning);
  ASSERT_GT(cell.out.generator.qd.norm(), 0.3);  // moving
  cell.in.obstacles_age_s = 1.0;                 // the tracker went silent for a second
  cell.step();
  EXPECT_EQ(cell.out.state, SupervisorState::kRunning);
  EXPECT_EQ(cell.sup.faults().stale_obstacles, 0);
  cell.in.obstacles_age_s = p.max_blind_s + 0.1;  // and then some
  cell.step();
  EXPECT_EQ(cell.out.state, SupervisorState::kProtectiveStop);
  EXPECT_EQ(cell.log.back().reason, TransitionReason::kStaleObstacles);
  // Brakes to standstill within the limits, and stays.
  cell.run_for(1.0);
  EXPECT_EQ(cell.out.generator.qd.norm(), 0.0);
  cell.run_for(1.0);
  EXPECT_EQ(cell.out.state, SupervisorState::kProtectiveStop);
  // Data fresh again: recovery after recovery_hold_s of valid input.
  cell.in.obstacles_age_s = 0.0;
  const double t_valid = cell.t;
  while (cell.t < t_valid + 5.0 && cell.step() == SupervisorState::kProtectiveStop) {
  }
  EXPECT_EQ(cell.out.state, SupervisorState::kRunning);
  EXPECT_EQ(cell.log.back().reason, TransitionReason::kRecovered);
  EXPECT_GE(cell.log.back().t_s - t_valid, p.recovery_hold_s - 1e-9);
  EXPECT_LT(cell.log.back().t_s - t_valid, p.recovery_hold_s + 0.01);
  while (cell.t < 30.0 && cell.step() != SupervisorState::kDone) {
  }
  EXPECT_EQ(cell.out.state, SupervisorState::kDone);
  EXPECT_LE(cell.max_dq_ratio, 1.0 + 1e-9);
  EXPECT_LE(cell.max_dqd_ratio, 1.0 + 1e-9);
}

TEST(Supervisor, NewSessionRestartsFromTheMeasuredStateAndKeepsTheTask) {
  Cell cell(two_waypoints(1, 0.5));
  while (cell.t < 10.0 && cell.out.generator.qd.norm() < 0.3) cell.step();
  ASSERT_EQ(cell.out.state, SupervisorState::kRunning);
  const int waypoint = cell.out.waypoint;
  // The robot went silent and stopped short of the last reference.
  VecX q_robot = cell.out.generator.q;
  q_robot[0] -= 0.01;
  cell.q_meas = q_robot;
  cell.sup.restart();
  cell.step();
  EXPECT_EQ(cell.out.state, SupervisorState::kRunning);
  EXPECT_EQ(cell.log.back().reason, TransitionReason::kNewSession);
  EXPECT_EQ(cell.out.generator.q, q_robot);  // exactly the measured joints, at rest
  EXPECT_EQ(cell.out.generator.qd.norm(), 0.0);
  EXPECT_EQ(cell.out.waypoint, waypoint);
  EXPECT_EQ(cell.out.gamma, 0.0);  // the attraction ramps up again
  cell.max_dq_ratio = 0.0;
  while (cell.t < 30.0 && cell.step() != SupervisorState::kDone) {
  }
  EXPECT_EQ(cell.out.state, SupervisorState::kDone) << "t " << cell.t;
  std::printf("restarted at waypoint %d, done at t = %.3f s\n", waypoint, cell.t);
  EXPECT_LE(cell.max_dq_ratio, 1.0 + 1e-9);
  EXPECT_EQ(cell.count(SupervisorState::kProtectiveStop), 0);
}

TEST(Supervisor, NewSessionOutsideTheLimitsIsAProtectiveStop) {
  Cell cell(hold_home());
  cell.run_for(0.2);
  VecX q_robot = home();
  q_robot[1] = 3.0;  // beyond joint 2's upper limit
  cell.q_meas = q_robot;
  cell.sup.restart();
  cell.in.t_s = cell.t;
  cell.in.measured_q = q_robot;
  cell.in.has_measured = true;
  (void)cell.sup.update(cell.in, cell.out);
  EXPECT_EQ(cell.out.state, SupervisorState::kProtectiveStop);
  EXPECT_EQ(cell.sup.faults().limit, 1);
}

TEST(Supervisor, RequestedStopBrakesWithinTheLimitsAndIsNeverRecovered) {
  Cell cell(two_waypoints(3, 0.5));
  while (cell.t < 10.0 && cell.out.generator.qd.norm() < 0.5) cell.step();
  ASSERT_EQ(cell.out.state, SupervisorState::kRunning);
  EXPECT_FALSE(cell.sup.stopped());
  cell.sup.request_stop();
  cell.max_dq_ratio = cell.max_dqd_ratio = 0.0;
  cell.step();
  EXPECT_EQ(cell.out.state, SupervisorState::kProtectiveStop);
  EXPECT_EQ(cell.log.back().reason, TransitionReason::kStopRequested);
  int cycles = 1;
  while (!cell.sup.stopped() && cycles < 1000) {
    cell.step();
    ++cycles;
  }
  EXPECT_TRUE(cell.sup.stopped());
  std::printf("standstill %d cycles after the stop request\n", cycles);
  EXPECT_LE(cell.max_dq_ratio, 1.0 + 1e-9);
  EXPECT_LE(cell.max_dqd_ratio, 1.0 + 1e-9);  // braking at most at the acceleration limits
  cell.run_for(3.0);                          // valid input, field low: still stopped
  EXPECT_EQ(cell.out.state, SupervisorState::kProtectiveStop);
  const FaultCounters& f = cell.sup.faults();
  EXPECT_EQ(f.invalid_input + f.stale_obstacles + f.limit + f.tracking_error, 0);
}

TEST(Supervisor, ManualRecoveryWaitsForAcknowledge) {
  SupervisorParams p = thresholds();
  p.auto_recover = false;
  Cell cell(hold_home(), p);
  cell.run_for(0.2);
  cell.in.obstacles_age_s = std::numeric_limits<double>::infinity();
  cell.run_for(0.2);
  cell.in.obstacles_age_s = 0.0;
  cell.run_for(3.0);
  EXPECT_EQ(cell.out.state, SupervisorState::kProtectiveStop);
  cell.sup.acknowledge();
  cell.step();
  EXPECT_EQ(cell.out.state, SupervisorState::kRunning);
}

TEST(Supervisor, NonFiniteInputStopsTheTask) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int what = 0; what < 5; ++what) {
    Cell cell(two_waypoints(1, 1.0));
    cell.run_for(0.5);
    ASSERT_EQ(cell.out.state, SupervisorState::kRunning);
    const VecX q_good = cell.q_meas;
    for (int k = 0; k < 50; ++k) {
      switch (what) {
        case 0:
          cell.q_meas[1] = nan;
          break;
        case 1:
          cell.in.h_ext[2] = nan;
          break;
        case 2:
          cell.obstacles[0] = Sphere{Vec3(nan, 0, 0), 0.1};
          break;
        case 3:
          cell.in.obstacles_age_s = nan;
          break;
        case 4:
          cell.in.measured_qd[0] = std::numeric_limits<double>::infinity();
          break;
      }
      cell.step();
      ASSERT_EQ(cell.out.state, SupervisorState::kProtectiveStop) << "corruption " << what;
    }
    // Counted every cycle, under the right heading.
    const FaultCounters& f = cell.sup.faults();
    EXPECT_EQ(what == 3 ? f.stale_obstacles : f.invalid_input, 50) << "corruption " << what;
    EXPECT_TRUE(cell.out.generator.q.allFinite());
    // Repaired: recovers, and the task completes.
    cell.q_meas = cell.out.generator.q;
    cell.in.h_ext.setZero();
    cell.in.obstacles_age_s = 0.0;
    cell.in.measured_qd.setZero();
    cell.obstacles[0] = ball(kFar);
    while (cell.t < 30.0 && cell.step() != SupervisorState::kDone) {
    }
    EXPECT_EQ(cell.out.state, SupervisorState::kDone) << "corruption " << what;
    EXPECT_LE(cell.max_dq_ratio, 1.0 + 1e-9);
    EXPECT_LE(cell.max_dqd_ratio, 1.0 + 1e-9);
    (void)q_good;
  }
}

TEST(Supervisor, ArmCanBeGuidedByHandWhileSuspended) {
  Cell cell(hold_home());
  cell.run_for(0.3);
  cell.obstacles[0] = ball(kNear);
  cell.run_for(0.1);
  ASSERT_EQ(cell.out.state, SupervisorState::kSuspended);
  const Vec3 p0 = tool_at(cell.q_meas).translation();
  cell.in.h_ext.head<3>() = Vec3(0.0, 0.0, 30.0);  // lift the tool
  cell.run_for(1.0);
  cell.in.h_ext.setZero();
  cell.run_for(0.5);
  EXPECT_GT(tool_at(cell.q_meas).translation().z() - p0.z(), 0.05);
  EXPECT_EQ(cell.out.state, SupervisorState::kSuspended);
  // Person leaves: the task pulls the tool back to its waypoint.
  cell.obstacles[0] = ball(kFar);
  cell.run_for(6.0);
  EXPECT_EQ(cell.out.state, SupervisorState::kRunning);
  EXPECT_LT(cell.out.generator.position_error, 0.005);
}

TEST(Supervisor, KeepsClearOfAPersonWalkingIntoTheCell) {
  // The paper's person walks up to the arm during a pick-and-place and leaves
  // again; thresholds of docs/generator.md. The task suspends before anyone is
  // touched and completes afterwards.
  SupervisorParams p;
  p.df_sup = 32.0;
  p.df_inf = 22.0;
  VecX qa(6), qb(6);
  qa << -0.8, 0.4, -0.2, 0.0, 0.9, 0.0;
  qb << 0.8, 0.3, -0.1, 0.0, 0.8, 0.0;
  Task task;
  task.waypoints = {{"pick", tool_at(qa), 0.5, 0.005, 0.02, 1.745e-3, qa},
                    {"place", tool_at(qb), 0.5, 0.005, 0.02, 1.745e-3, qb}};
  task.cycles = 5;
  Cell cell(task, p);
  cell.q_meas = qa;
  double min_clearance = 1e9;
  while (cell.t < 60.0 && cell.out.state != SupervisorState::kDone) {
    // Walks in from 2.5 m to 0.6 m in front of the base between t = 5 s and 9 s, stays 3 s, leaves.
    const double t = cell.t;
    const double x = t < 5    ? 2.5
                     : t < 9  ? 2.5 - 1.9 * (t - 5) / 4
                     : t < 12 ? 0.6
                     : t < 16 ? 0.6 + 1.9 * (t - 12) / 4
                              : 2.5;
    const auto person = testing::paper_person(Vec3(x - 0.6, -0.2, -0.3));
    cell.obstacles.assign(person.begin(), person.end());
    cell.step();
    if (cell.out.generator.field_valid)
      min_clearance = std::min(min_clearance, cell.out.generator.min_clearance);
  }
  std::printf("done at t = %.1f s, %d suspension(s), closest approach %.3f m\n", cell.t,
              cell.count(SupervisorState::kSuspended), min_clearance);
  EXPECT_EQ(cell.out.state, SupervisorState::kDone);
  EXPECT_GE(cell.count(SupervisorState::kSuspended), 1);
  EXPECT_GT(min_clearance, 0.12);  // 0.144 m: suspended well before a touch
  EXPECT_LE(cell.max_dq_ratio, 1.0 + 1e-9);
  EXPECT_LE(cell.max_dqd_ratio, 1.0 + 1e-9);
}

// The stall: the tool's shortest way in space is the long way round
// joint 1, whose limit stops it. A Cartesian goal stalls there and says so; the
// same waypoint as a joint goal goes round the other way and is reached.
TEST(Supervisor, AStallIsAProtectiveStopThatSaysWhyAndWaitsForTheOperator) {
  constexpr double kDeg = M_PI / 180.0;
  VecX from = home(), to = home();
  from[0] = 170 * kDeg;
  to[0] = -170 * kDeg;
  for (const bool by_joints : {false, true}) {
    Task task;
    task.waypoints = {{"round", tool_at(to), 0.0, 0.005, 0.02, 1.745e-3, by_joints ? to : VecX()}};
    Cell cell(task);
    cell.q_meas = from;
    cell.run_for(20.0);
    if (by_joints) {
      EXPECT_EQ(cell.out.state, SupervisorState::kDone);
      EXPECT_EQ(cell.sup.faults().stalled, 0);
      continue;
    }
    ASSERT_EQ(cell.out.state, SupervisorState::kProtectiveStop);
    EXPECT_EQ(cell.sup.faults().stalled, 1);
    const auto stall = std::find_if(cell.log.begin(), cell.log.end(), [](const Transition& t) {
      return t.reason == TransitionReason::kStalled;
    });
    ASSERT_NE(stall, cell.log.end());
    std::printf("%.2f s: %s\n", stall->t_s, stall->detail);
    EXPECT_NE(std::string(stall->detail).find("from waypoint 0 (round)"), std::string::npos);
    EXPECT_NE(std::string(stall->detail).find("joint_1 at its upper limit"), std::string::npos);
    EXPECT_EQ(stall->from, SupervisorState::kRunning);
    // At rest for stall_time_s first; the stop holds, auto_recover or not.
    EXPECT_GT(stall->t_s, cell.sup.params().stall_time_s);
    cell.run_for(10.0);
    EXPECT_EQ(cell.out.state, SupervisorState::kProtectiveStop);
    // The operator acknowledges: it tries again, and stalls again.
    cell.sup.acknowledge();
    cell.run_for(2.0);
    EXPECT_EQ(cell.count(SupervisorState::kRunning), 2);  // started, recovered
    cell.run_for(10.0);
    EXPECT_EQ(cell.sup.faults().stalled, 2);
  }
}

// A person near the arm explains it being at rest: no stall while they stay.
TEST(Supervisor, APersonNearTheArmIsNoStall) {
  constexpr double kDeg = M_PI / 180.0;
  VecX from = home(), to = home();
  from[0] = 170 * kDeg;
  to[0] = -170 * kDeg;
  Task task;
  task.waypoints = {{"round", tool_at(to), 0.0, 0.005, 0.02, 1.745e-3, VecX()}};
  SupervisorParams p = thresholds();
  p.df_inf = 1e6;  // the ball never suspends the task here
  p.df_sup = 2e6;
  Cell cell(task, p);
  cell.q_meas = from;
  cell.run_for(2.0);
  // A ball 0.3 m from the resting arm's tool.
  const Vec3 tool = tool_at(cell.q_meas).translation();
  cell.obstacles = {Sphere{tool + Vec3(0, 0, 0.4), 0.1}};
  cell.run_for(20.0);
  EXPECT_EQ(cell.sup.faults().stalled, 0);
  EXPECT_EQ(cell.out.state, SupervisorState::kRunning);
  cell.obstacles = {ball(kFar)};
  cell.run_for(5.0);
  EXPECT_EQ(cell.sup.faults().stalled, 1);
}

TEST(Supervisor, InvalidParametersAndTasksAreNamed) {
  const auto message = [](SupervisorParams p, Task t) {
    try {
      Supervisor s(irb140(), GeneratorParams{}, p, std::move(t));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  SupervisorParams p = thresholds();
  EXPECT_EQ(message(p, hold_home()), "no error");
  SupervisorParams swapped = p;
  std::swap(swapped.df_inf, swapped.df_sup);
  EXPECT_NE(message(swapped, hold_home()).find("df_sup"), std::string::npos);
  EXPECT_NE(message(SupervisorParams{}, hold_home()).find("df_inf"), std::string::npos);
  Task empty;
  EXPECT_NE(message(p, empty).find("at least one waypoint"), std::string::npos);
  Task bad = hold_home();
  bad.waypoints[0].tolerance_m = 0.0;
  EXPECT_NE(message(p, bad).find("waypoint 0 (home) tolerance_m"), std::string::npos);
  bad = hold_home();
  bad.waypoints[0].pose.linear() *= 2.0;
  EXPECT_NE(message(p, bad).find("rotation"), std::string::npos);
}

}  // namespace
}  // namespace dangerfield
