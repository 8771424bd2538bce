// What the controllers lose to people, and what they need not lose
// (docs/generator.md, "Dwell is work"; docs/campaigns.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dangerfield/geometry.hpp"
#include "dangerfield/people.hpp"
#include "dangerfield/sim/simulator.hpp"
#include "test_util.hpp"

namespace dangerfield::sim {
namespace {

std::string scenario_path(const std::string& name) {
  return std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
}

// The machine-tending cycle with a person far off (3 m), seen by a tracker
// at 30 Hz that loses every frame in [lost_from_s, lost_from_s + lost_s):
// longer than max_blind_s, a stale-data stop there, then the recovery.
Scenario far_person_with_a_loss(Controller c, double lost_from_s, double lost_s) {
  Scenario sc = load_scenario(scenario_path("no_person"));
  sc.supervisor.controller = c;
  sc.duration_s = 30.0;
  sc.task.cycles = 1;
  sc.replay_layout = SkeletonLayout::nite15();
  for (int k = -30; k < static_cast<int>(sc.duration_s * 30.0); ++k) {
    const double t = k / 30.0;
    if (t >= lost_from_s && t < lost_from_s + lost_s) continue;
    sc.replay.push_back(TrackerFrame{t, k, true, {testing::standing_person(0, 3.0, 2.5)}});
  }
  return sc;
}

// When the task first went past waypoint `index` (s; -1: never), the
// protective stops, and the time out of RUNNING (suspended or stopped).
struct Progress {
  double passed_s = -1.0;
  int stops = 0;
  double stopped_s = 0.0;
};
Progress run_until_passed(const Scenario& sc, int index) {
  Progress p;
  RunOptions o;
  o.keep_records = false;
  o.on_cycle = [&](const CycleView& v) {
    if (p.passed_s < 0.0 && v.record.waypoint > index) p.passed_s = v.record.t;
  };
  const SimResult r = run_scenario(sc, o);
  double from = -1.0;
  for (const Transition& t : r.summary.transitions) {
    if (t.to == SupervisorState::kProtectiveStop) ++p.stops;
    if (t.from == SupervisorState::kRunning && t.to != SupervisorState::kRunning) from = t.t_s;
    if (t.to == SupervisorState::kRunning && t.from != SupervisorState::kRunning && from >= 0.0) {
      p.stopped_s += t.t_s - from;
      from = -1.0;
    }
  }
  return p;
}

// Dwell is work: a stale-data stop in the middle of the pick's 8 s dwell
// does not restart it. The arm stays at the pick through the stop, so the
// task goes past it as much later as the stop lasted, for every controller.
TEST(Throughput, AnInterruptedDwellGoesOnWhereItStopped) {
  for (const Controller c : {Controller::kDangerField, Controller::kDangerFieldSsm,
                             Controller::kSsm, Controller::kZoneStop}) {
    const Progress clean = run_until_passed(far_person_with_a_loss(c, 1e9, 0.0), 2);
    ASSERT_GT(clean.passed_s, 8.0) << to_string(c);
    EXPECT_EQ(clean.stops, 0) << to_string(c);
    // The loss 6 s before the pick's dwell would end, 2.5 s long.
    const Progress lost = run_until_passed(far_person_with_a_loss(c, clean.passed_s - 6.0, 2.5), 2);
    std::printf("%s: past the pick at %.3f s, with a stop of %.3f s in its dwell at %.3f s\n",
                to_string(c), clean.passed_s, lost.stopped_s, lost.passed_s);
    ASSERT_EQ(lost.stops, 1) << to_string(c);
    EXPECT_NEAR(lost.passed_s - clean.passed_s, lost.stopped_s, 0.02) << to_string(c);
  }
}

// A dwell the arm was guided away from starts again: the hand-guiding
// scenario's person takes the tool at the `right` waypoint (dwell 4 s) and
// carries it 20 cm; after the resume the arm goes back and dwells 4 s anew.
TEST(Throughput, ADwellTheArmWasGuidedAwayFromStartsAgain) {
  Scenario sc = load_scenario(scenario_path("hand_guiding"));
  sc.task.cycles = 1;
  sc.duration_s = 35.0;
  const SimResult r = run_scenario(sc);
  ASSERT_EQ(r.summary.suspensions.size(), 1u);
  const double resumed = r.summary.suspensions[0].second;
  // Past `right` (the last waypoint): the task is done.
  ASSERT_TRUE(r.summary.done);
  EXPECT_GT(r.summary.done_at_s - resumed, 4.0);  // back to it, then the whole dwell
}

// Nominal parity: with nobody in the cell the paper's generator makes the
// path controllers' cycle, within 1 %, on every shipped scenario (its joint
// moves brake at the trapezoid's own deceleration, the cell deflects it only
// near the cell's obstacles, and its gamma ramp is 0.3 s). The sanitizer
// build runs the three distinct cells.
TEST(Throughput, NobodyInTheCellEveryControllerMakesTheSameCycle) {
  std::vector<std::string> names;
  for (const auto& e :
       std::filesystem::directory_iterator(std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios"))
    if (e.path().extension() == ".yaml" && e.path().filename().string()[0] != '.')
      names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  if (testing::test_count(100) < 100) names = {"hand_guiding", "head_on", "machine_tending"};
  for (const std::string& name : names) {
    Scenario sc = load_scenario(scenario_path(name));
    sc.people.clear();
    sc.replay.clear();
    double cycle[2] = {};
    int i = 0;
    for (const Controller c : {Controller::kDangerField, Controller::kSsm}) {
      sc.supervisor.controller = c;
      RunOptions quiet;
      quiet.keep_records = false;
      quiet.stop_when_done = true;
      const SimSummary s = run_scenario(sc, quiet).summary;
      ASSERT_TRUE(s.done) << name << ", " << to_string(c);
      cycle[i++] = s.cycle_time_mean_s;
    }
    std::printf("%s: empty-cell cycle %.3f s (danger_field) against %.3f s (ssm): %+.2f %%\n",
                name.c_str(), cycle[0], cycle[1], 100.0 * (cycle[0] / cycle[1] - 1.0));
    EXPECT_LT(std::abs(cycle[0] / cycle[1] - 1.0), 0.01) << name;
  }
}

// The distance from point p to a primitive's defining geometry (a capsule's
// or a segment's axis, a triangle, a sphere's centre) (m).
double to_axis(const Vec3& p, const Obstacle& o) {
  const Segment at{p, p};
  if (const auto* c = std::get_if<Capsule>(&o)) return closest_points(at, c->axis).distance;
  if (const auto* t = std::get_if<Triangle>(&o)) return closest_points(at, *t).distance;
  if (const auto* s = std::get_if<Sphere>(&o)) return (p - s->center).norm();
  return closest_points(at, o).distance;
}
// The defining points of a primitive.
std::vector<Vec3> points_of(const Obstacle& o) {
  if (const auto* c = std::get_if<Capsule>(&o)) return {c->axis.a, c->axis.b};
  if (const auto* t = std::get_if<Triangle>(&o)) return {t->a, t->b, t->c};
  if (const auto* s = std::get_if<Sphere>(&o)) return {s->center};
  return {};
}

// A person walking at random, slowly enough that every part of them (the
// hands swing) stays below v_h = 1.6 m/s, seen by a tracker with periods of
// loss of 0.2-1.5 s.
ScenarioPerson random_walker(testing::Rng& rng, double duration_s) {
  ScenarioPerson person;
  PersonParams& p = person.motion;
  const double bearing = rng.uniform(-M_PI, M_PI), range = rng.uniform(1.2, 2.5);
  p.start = Vec3(range * std::cos(bearing), range * std::sin(bearing), 0.0);
  p.heading_deg = rng.uniform(-180.0, 180.0);
  for (double at = rng.uniform(0.0, 1.0); at < duration_s; at += rng.uniform(0.8, 2.5)) {
    PersonAction a;
    a.at_s = at;
    const double b = rng.uniform(-M_PI, M_PI), d = rng.uniform(0.4, 2.0);
    a.point = Vec3(d * std::cos(b), d * std::sin(b), 0.0);
    a.speed = rng.uniform(0.3, 0.7);
    p.timeline.push_back(a);
  }
  TrackerParams& t = person.tracker;
  t.latency_s = rng.uniform(0.0, 0.1);
  t.rate_hz = rng.uniform(15.0, 60.0);
  t.loss_per_min = rng.uniform(10.0, 30.0);
  t.loss_s = rng.uniform(0.2, 1.5);
  return person;
}

// The reachable set holds the true person: data older than the stale bound
// are the last seen body grown by v_h x their age, and every point of the
// true body lies within it, through every period of loss (random walks).
TEST(Throughput, TheGrownSetHoldsTheTruePersonThroughLosses) {
  Scenario base = load_scenario(scenario_path("head_on"));
  base.duration_s = 8.0;
  testing::Rng rng(3434);
  const int runs = testing::test_count(40);
  double worst = -1e300;  // the largest excess over v_h x age (m), < 0: inside
  long stale_cycles = 0, checked_cycles = 0;
  for (int r = 0; r < runs; ++r) {
    Scenario sc = base;
    sc.seed = static_cast<std::uint64_t>(r + 1);
    sc.people = {random_walker(rng, sc.duration_s)};
    sc.supervisor.max_obstacle_age_s = stale_bound_s(
        sc.people[0].tracker.latency_s, sc.people[0].tracker.rate_hz, sc.generator.period_s);
    RunOptions o;
    o.keep_records = false;
    std::vector<Obstacle> before;
    double fast_t = -1e300;  // when a part of the person last moved faster than v_h
    o.on_cycle = [&](const CycleView& v) {
      const double t = v.record.t, v_h = sc.generator.ssm.human_speed;
      for (std::size_t k = 0; k < v.truth.size() && before.size() == v.truth.size(); ++k) {
        const std::vector<Vec3> now = points_of(v.truth[k]), was = points_of(before[k]);
        for (std::size_t i = 0; i < now.size(); ++i)
          if ((now[i] - was[i]).norm() > v_h * sc.generator.period_s) fast_t = t;
      }
      before.assign(v.truth.begin(), v.truth.end());
      const double age = v.record.person_age_s;
      if (v.tracked.size() != v.truth.size() || !std::isfinite(age)) return;
      if (age > sc.supervisor.max_obstacle_age_s) ++stale_cycles;
      if (fast_t >= t - age) return;  // a hand flung faster than v_h: no reachable set holds
      ++checked_cycles;
      for (std::size_t k = 0; k < v.truth.size(); ++k)
        for (const Vec3& p : points_of(v.truth[k]))
          worst = std::max(worst, to_axis(p, v.tracked[k]) - v_h * age);
    };
    const SimSummary s = run_scenario(sc, o).summary;
    EXPECT_EQ(s.protective_stops, 0) << "run " << r;  // every loss shorter than max_blind_s
  }
  std::printf(
      "%d runs, %ld cycles with stale data, %ld cycles checked (every part of the person "
      "below v_h since the capture); the true body at most %.4f m beyond v_h x age (< 0: "
      "inside the grown set)\n",
      runs, stale_cycles, checked_cycles, worst);
  EXPECT_GT(stale_cycles, 25L * runs);  // the counts scale with the runs (sanitizer runs fewer)
  EXPECT_GT(checked_cycles, 250L * runs);
  EXPECT_LT(worst, 0.0);
}

// Losses of a tracker degrade and do not stop: with every loss shorter than
// max_blind_s no controller makes a protective stop, the SSM controllers keep
// S >= S_p while they move and the truth holds within SSM's assumptions;
// the same losses stop every controller when the cell allows no reachable
// set (max_blind_s = max_obstacle_age_s, the stop of before).
TEST(Throughput, TrackerLossesDegradeAndDoNotStopTheArm) {
  testing::Rng rng(1313);
  const int runs = testing::test_count(10);
  long stops_blind_at_once = 0;
  for (int r = 0; r < runs; ++r) {
    Scenario sc = load_scenario(scenario_path("head_on"));
    sc.duration_s = 20.0;
    sc.seed = static_cast<std::uint64_t>(r + 1);
    sc.people = {random_walker(rng, sc.duration_s)};
    sc.supervisor.max_obstacle_age_s = stale_bound_s(
        sc.people[0].tracker.latency_s, sc.people[0].tracker.rate_hz, sc.generator.period_s);
    for (const Controller c : {Controller::kDangerField, Controller::kDangerFieldSsm,
                               Controller::kSsm, Controller::kZoneStop}) {
      sc.supervisor.controller = c;
      sc.supervisor.max_blind_s = 2.0;
      const SimSummary s = run_scenario(sc, RunOptions{nullptr, nullptr, nullptr, false}).summary;
      EXPECT_EQ(s.protective_stops, 0) << "run " << r << ", " << to_string(c);
      // The paper's controller alone promises no S_p: a walker may reach its
      // suspended arm as the kinetic brake drifts it away (docs/ssm.md).
      if (c != Controller::kDangerField) {
        EXPECT_EQ(s.true_contacts_moving, 0) << "run " << r << ", " << to_string(c);
        EXPECT_EQ(s.true_ssm_violation_by_reason_s[2], 0.0) << "run " << r << ", " << to_string(c);
      }
      if (c == Controller::kDangerFieldSsm || c == Controller::kSsm) {
        EXPECT_EQ(s.ssm_violation_s, 0.0) << "run " << r << ", " << to_string(c);
      }
      sc.supervisor.max_blind_s = sc.supervisor.max_obstacle_age_s;
      stops_blind_at_once +=
          run_scenario(sc, RunOptions{nullptr, nullptr, nullptr, false}).summary.protective_stops;
    }
  }
  std::printf("%d runs x 4 controllers: 0 protective stops; blind at once: %ld\n", runs,
              stops_blind_at_once);
  EXPECT_GT(stops_blind_at_once, 4 * runs);
}

// The suspension of danger_field+ssm on SSM's terms (docs/ssm.md, "The field
// under the guard"). A person walks up to the arm and stays (head_on): with
// ssm_suspend `field` the field suspends the arm above df_sup, and it resumes
// as soon as S >= S_p + the guard's margin holds at rest and the field is
// falling, while it is still above df_inf; without ssm_resume only below
// df_inf. With `push` (the default) the field suspends nobody: the guard
// alone slows and holds, and the arm keeps S >= S_p throughout.
TEST(Throughput, UnderTheGuardTheSuspensionResumesOnSsmsTerms) {
  Scenario base = load_scenario(scenario_path("head_on"));
  base.supervisor.controller = Controller::kDangerFieldSsm;
  const auto run = [&](SsmSuspend suspend, bool resume) {
    Scenario sc = base;
    sc.supervisor.ssm_suspend = suspend;
    sc.supervisor.ssm_resume = resume;
    return run_scenario(sc).summary;
  };
  const auto resumed_by = [](const SimSummary& s, TransitionReason why) -> const Transition* {
    for (const Transition& t : s.transitions)
      if (t.from == SupervisorState::kSuspended && t.reason == why) return &t;
    return nullptr;
  };
  const SimSummary field = run(SsmSuspend::kField, true);
  const SimSummary field_inf = run(SsmSuspend::kField, false);
  const SimSummary push = run(SsmSuspend::kPush, true);
  ASSERT_GE(field.suspensions_total, 1);
  const Transition* clear = resumed_by(field, TransitionReason::kSsmClear);
  ASSERT_NE(clear, nullptr);
  EXPECT_GT(clear->df, base.supervisor.df_inf);  // earlier than the paper's rule
  EXPECT_LT(clear->df, base.supervisor.df_sup);
  EXPECT_EQ(resumed_by(field_inf, TransitionReason::kSsmClear), nullptr);
  EXPECT_EQ(push.suspensions_total, 0);
  std::printf(
      "head_on, danger_field+ssm: done at %.3f s (field, resumed on SSM's terms at %.3f s, "
      "DF %.2f), %.3f s (field, resumed below df_inf), %.3f s (push)\n",
      field.done_at_s, clear->t_s, clear->df, field_inf.done ? field_inf.done_at_s : -1.0,
      push.done_at_s);
  ASSERT_TRUE(field.done && push.done);
  if (field_inf.done) {
    EXPECT_LT(field.done_at_s, field_inf.done_at_s);
  }
  EXPECT_LE(push.done_at_s, field.done_at_s);
  for (const SimSummary* s : {&field, &field_inf, &push}) {
    EXPECT_EQ(s->ssm_violation_s, 0.0);
    EXPECT_EQ(s->true_contacts_moving, 0);
    EXPECT_EQ(s->protective_stops, 0);
  }
}

// Hand guiding stays as it is under the guard: with ssm_suspend `push` a
// person pulling the tool suspends the arm (they guide it), and it resumes
// once their hand has let go for min_suspension_s.
TEST(Throughput, UnderTheGuardAPushStillSuspendsAndTheLetGoResumes) {
  Scenario sc = load_scenario(scenario_path("hand_guiding"));
  sc.supervisor.controller = Controller::kDangerFieldSsm;
  sc.supervisor.ssm_suspend = SsmSuspend::kPush;
  sc.task.cycles = 1;
  const SimSummary s = run_scenario(sc).summary;
  ASSERT_EQ(s.suspensions_total, 1);
  const Transition* resumed = nullptr;
  for (const Transition& t : s.transitions)
    if (t.from == SupervisorState::kSuspended) resumed = &t;
  ASSERT_NE(resumed, nullptr);
  EXPECT_EQ(resumed->reason, TransitionReason::kPushEnded);
  EXPECT_GE(resumed->t_s - s.suspensions[0].first, sc.supervisor.min_suspension_s);
  EXPECT_TRUE(s.done);
  EXPECT_EQ(s.protective_stops, 0);
}

}  // namespace
}  // namespace dangerfield::sim
