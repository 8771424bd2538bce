// What the controllers lose to people, and what they need not lose
// (docs/generator.md, "Dwell is work"; docs/campaigns.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "dangerfield/sim/simulator.hpp"
#include "test_util.hpp"

namespace dangerfield::sim {
namespace {

std::string scenario_path(const std::string& name) {
  return std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
}

// A standing person of the NiTE layout at floor point (x, y).
Skeleton standing(int id, double x, double y) {
  const SkeletonLayout nite = SkeletonLayout::nite15();
  Skeleton s = Skeleton::for_layout(nite);
  s.person = id;
  const std::pair<const char*, Vec3> joints[] = {
      {"head", {0, 0, 1.65}},           {"neck", {0, 0, 1.5}},
      {"torso", {0, 0, 1.2}},           {"left_shoulder", {0, 0.2, 1.45}},
      {"left_elbow", {0, 0.25, 1.15}},  {"left_hand", {0.05, 0.25, 0.9}},
      {"right_shoulder", {0, -0.2, 1.45}}, {"right_elbow", {0, -0.25, 1.15}},
      {"right_hand", {0.05, -0.25, 0.9}},  {"left_hip", {0, 0.1, 0.93}},
      {"left_knee", {0.03, 0.1, 0.5}},  {"left_foot", {0, 0.1, 0.05}},
      {"right_hip", {0, -0.1, 0.93}},   {"right_knee", {0.03, -0.1, 0.5}},
      {"right_foot", {0, -0.1, 0.05}}};
  for (const auto& [name, p] : joints) {
    const auto i = static_cast<std::size_t>(nite.index(name));
    s.position[i] = Vec3(x, y, 0.0) + p;
    s.confidence[i] = 1.0;
  }
  return s;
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
    sc.replay.push_back(TrackerFrame{t, k, true, {standing(0, 3.0, 2.5)}});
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
  for (const auto& e : std::filesystem::directory_iterator(std::string(DANGERFIELD_SOURCE_DIR) +
                                                           "/scenarios"))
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

}  // namespace
}  // namespace dangerfield::sim
