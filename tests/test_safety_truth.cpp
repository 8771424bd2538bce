// What the simulator counts and what the controllers see (docs/ssm.md,
// "What a run counts"): a hand on the tool exempts only its person, the
// person has legs, the truth is checked beside what the controller saw, and
// recordings say who left.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "dangerfield/io/config_error.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "dangerfield/people.hpp"
#include "dangerfield/sim/simulator.hpp"
#include "dangerfield/supervisor.hpp"
#include "test_util.hpp"

namespace dangerfield::sim {
namespace {

SimSummary run_quiet(const Scenario& sc) {
  RunOptions quiet;
  quiet.keep_records = false;
  return run_scenario(sc, quiet).summary;
}

Scenario with(Scenario sc, Controller c) {
  sc.supervisor.controller = c;
  return sc;
}

// The hand-guiding cell: person 0 walks up to the tool and guides it toward
// person 1, who stands by and lays a hand in the guided tool's way meanwhile
// (a hand 9 cm aside, at (0.40, 0.27, 0.96), was missed by 2 mm once the
// brake's step was capped: docs/generator.md).
const char* kGuideAndBystander = R"(name: guide_and_bystander
robot: irb140
duration_s: 30
seed: 3
period_s: 0.004
start_q_deg: [0, 20, -70, 0, 70, 0]
generator: {velocity_scale: 0.5}
supervisor: {df_sup: 42.0, df_inf: 30.0, max_obstacle_age_s: 0.2}
task:
  cycles: 1
  waypoints:
    - {name: left, q_deg: [-30, 20, -70, 0, 70, 0], dwell_s: 2.0}
    - {name: right, q_deg: [30, 20, -70, 0, 70, 0], dwell_s: 4.0}
hand: {stiffness: 800, damping: 60, max_force: 150}
people:
  - start: [2.5, 0.0]
    heading_deg: 180
    tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.005}
    timeline:
      - {at: 6, walk_to: [0.8, 0.0], speed: 1.0, face_deg: 180}
      - {at: 10, guide_to: [0.45, 0.6, 1.0], arm: right, duration_s: 4.0}
      - {at: 17, release: right, duration_s: 0.8}
      - {at: 18.5, walk_to: [2.5, 0.0], speed: 1.2}
  - start: [0.45, 1.6]
    heading_deg: -90
    tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.005}
    timeline:
      - {at: 6, walk_to: [0.43, 0.75], speed: 0.8, face_deg: -90}
      - {at: 11, reach: [0.42, 0.35, 0.98], arm: left, duration_s: 1.0}
      - {at: 16, lower_arm: left, duration_s: 1.0}
      - {at: 18.5, walk_to: [0.45, 2.5], speed: 1.2}
)";

// The guide's hand on the tool is on purpose; the bystander's hand on the
// arm is not. Without a guard (the paper's controller) the guided arm
// touches the bystander, and it is counted; with the SSM guard the guided
// motion stops short of the bystander's S_p, which holds while it moves.
TEST(SafetyTruth, AHandOnTheToolExemptsOnlyItsPerson) {
  const Scenario sc = parse_scenario(kGuideAndBystander, "guide_and_bystander.yaml");
  const SimSummary field = run_quiet(with(sc, Controller::kDangerField));
  const SimSummary guarded = run_quiet(with(sc, Controller::kDangerFieldSsm));
  std::printf(
      "danger_field: %ld contact cycles (person %d), S < S_p %.2f s moving; danger_field+ssm: "
      "%ld, %.2f s; guided contact cycles %ld and %ld\n",
      field.contacts, field.min_clearance_person, field.ssm_violation_s, guarded.contacts,
      guarded.ssm_violation_s, field.guided_contact_cycles, guarded.guided_contact_cycles);
  // The bystander's contact counts, while the guide's do not.
  EXPECT_GT(field.contacts, 0);
  EXPECT_EQ(field.min_clearance_person, 1);
  EXPECT_EQ(field.true_contacts_moving, field.contacts);
  EXPECT_GT(field.ssm_violation_s, 1.0);
  EXPECT_GT(field.guided_contact_cycles, 100);
  // Under the guard: the bystander is kept outside S_p, the guide still guides.
  EXPECT_EQ(guarded.contacts, 0);
  EXPECT_EQ(guarded.true_contacts_moving, 0);
  EXPECT_EQ(guarded.ssm_violation_s, 0.0);
  EXPECT_EQ(guarded.true_ssm_violation_s, 0.0);
  EXPECT_GT(guarded.guided_contact_cycles, 100);
  EXPECT_TRUE(guarded.done);
}

// The supervisor's rule, alone: suspended under a push, the SSM guard
// leaves out the person marked on_tool and no one else; a push with nobody
// marked is someone unknown's, and the guard stays on for all.
TEST(SafetyTruth, TheGuardLeavesOutTheGuideAlone) {
  const RobotModel model = io::load_robot("irb140");
  VecX q0(6);
  q0 << 0.0, 0.3, -0.3, 0.0, 0.8, 0.0;
  RobotData data(model);
  forward_kinematics(model, data, q0);
  const Vec3 tool = tool_pose(model, data).translation();
  Task task;
  task.waypoints = {{"here", tool_pose(model, data), 1e6, 0.005, 0.02, 1.745e-3, q0}};
  SupervisorParams sp;
  sp.controller = Controller::kDangerFieldSsm;
  sp.df_sup = 1e-6;  // suspended at once: a hand may guide it
  sp.df_inf = 1e-7;
  // The guide's hand at the tool; a bystander 0.3 m beside it.
  const std::vector<Obstacle> guide_only{Sphere{tool + Vec3(0.05, 0, 0), 0.04}};
  std::vector<Obstacle> both = guide_only;
  both.push_back(Sphere{tool + Vec3(0.0, 0.3, 0.0), 0.05});
  const auto moved = [&](const std::vector<Obstacle>& people, std::vector<ObstacleInfo> info) {
    Supervisor sup(model, GeneratorParams{}, sp, task);
    SupervisorInput in = sup.make_input();
    SupervisorOutput out = sup.make_output();
    in.has_measured = true;
    in.measured_q = q0;
    in.obstacles = people;
    in.obstacle_info = info;
    in.h_ext.head<3>() = Vec3(-40.0, 0.0, 0.0);  // pulled toward the guide's hand
    for (int k = 0; k < 100; ++k) {
      in.t_s = 0.004 * k;
      (void)sup.update(in, out);
      in.measured_q = out.generator.q;
    }
    EXPECT_EQ(sup.state(), SupervisorState::kSuspended);
    return (out.generator.q - q0).norm();
  };
  // The guide alone, marked: the arm follows the hand.
  EXPECT_GT(moved(guide_only, {{0.0, 0.0, true}}), 0.01);
  // Not marked (or no one said whose hand): guarded, the hand within S_p: held.
  EXPECT_LT(moved(guide_only, {{0.0, 0.0, false}}), 1e-9);
  EXPECT_LT(moved(guide_only, {}), 1e-9);
  // The guide marked beside a bystander within S_p: held for the bystander.
  EXPECT_LT(moved(both, {{0.0, 0.0, true}, {0.0, 0.0, false}}), 1e-9);
  // A bystander far off does not hold it.
  both[1] = Sphere{tool + Vec3(0.0, 3.0, 0.0), 0.05};
  EXPECT_GT(moved(both, {{0.0, 0.0, true}, {0.0, 0.0, false}}), 0.01);
  // A list of another size is invalid input: a protective stop.
  Supervisor sup(model, GeneratorParams{}, sp, task);
  SupervisorInput in = sup.make_input();
  SupervisorOutput out = sup.make_output();
  in.has_measured = true;
  in.measured_q = q0;
  in.obstacles = both;
  const std::vector<ObstacleInfo> one{{0.0, 0.0, true}};
  in.obstacle_info = one;
  for (int k = 0; k < 3; ++k) {
    in.t_s = 0.004 * k;
    (void)sup.update(in, out);
  }
  EXPECT_EQ(sup.state(), SupervisorState::kProtectiveStop);
  EXPECT_GT(sup.faults().invalid_input, 0);
}

// A low transit past a person's shins (the tool 0.22 m above the floor, the
// person's hands and torso far above it): the legs are what the arm meets.
const char* kLowTransit = R"(name: low_transit
robot: irb140
duration_s: 12
seed: 5
period_s: 0.004
start_q_deg: [-40, 60, -20, 0, 50, 0]
generator: {velocity_scale: 0.5}
supervisor: {df_sup: 42.0, df_inf: 30.0}
task:
  cycles: 2
  waypoints:
    - {name: a, q_deg: [40, 60, -20, 0, 50, 0], dwell_s: 0.5}
    - {name: b, q_deg: [-40, 60, -20, 0, 50, 0], dwell_s: 0.5}
person:
  start: [0.76, 0.0]
  heading_deg: 180
  tracker: {rate_hz: 30, latency_s: 0.05, noise_m: 0.005}
  timeline: []
)";

// With the legs modelled every controller keeps off them; the paper's
// person (no legs) lets the paper's controller sweep through the shins, and
// the truth (the whole body) counts every contact.
TEST(SafetyTruth, LegsAreSeenBesideALowTransit) {
  const Scenario full = parse_scenario(kLowTransit, "low_transit.yaml");
  Scenario paper = full;
  paper.body_parts = BodyParts::kPaper;
  for (const Controller c : {Controller::kDangerField, Controller::kSsm}) {
    const SimSummary s = run_quiet(with(full, c));
    EXPECT_EQ(s.contacts, 0) << to_string(c);
    EXPECT_EQ(s.true_contacts_moving, 0) << to_string(c);
    EXPECT_EQ(s.ssm_violation_s, 0.0) << to_string(c);
    EXPECT_EQ(s.true_ssm_violation_s, 0.0) << to_string(c);
    EXPECT_LT(s.min_clearance_m, 0.3) << to_string(c);  // the legs, the nearest part
  }
  const SimSummary blind = run_quiet(with(paper, Controller::kDangerField));
  std::printf(
      "the paper's person: %ld contact cycles, true S < S_p %.2f s (%.2f s within SSM's "
      "assumptions), least true S %.3f m\n",
      blind.true_contacts_moving, blind.true_ssm_violation_s,
      blind.true_ssm_violation_by_reason_s[2], blind.true_min_separation_m);
  EXPECT_GT(blind.true_contacts_moving, 0);
  EXPECT_LT(blind.min_clearance_m, 0.0);
  EXPECT_GT(blind.true_ssm_violation_by_reason_s[2], 0.0);  // the controller's, no excuse
  // SSM counts the paper's person's unmodelled legs as C: it keeps off them.
  const SimSummary careful = run_quiet(with(paper, Controller::kSsm));
  EXPECT_EQ(careful.true_contacts_moving, 0);
  EXPECT_EQ(careful.ssm_violation_s, 0.0);
}

// The arm's stop delay (ArmParams::stop_delay_s) against the simulated arm:
// driven at a steady speed, its reference braked at a constant deceleration
// to a stop, the arm travels past where it was, beyond an ideal stop's
// braking distance, this many seconds of its speed. The model's value is at
// least the measured one and within two control periods of it.
TEST(SafetyTruth, TheArmsStopDelayIsMeasuredOnTheSimulatedArm) {
  const RobotModel model = io::load_robot("irb140");
  const double period = 0.004;
  for (const double zeta : {0.5, 0.9, 1.2}) {
    for (const auto& [v0, a] : {std::pair{0.5, 5.0}, std::pair{1.0, 20.0}, std::pair{1.5, 100.0}}) {
      ArmParams p;
      p.damping_ratio = zeta;
      VecX q = VecX::Zero(6);
      q[0] = -2.0;
      SimulatedArm arm(model, p, period, q);
      // Steady at v0 on joint 1, then the stop command at q_ref = 0.
      VecX ref = q;
      double v = 0.0;
      for (int k = 0; k < 3000 && ref[0] < 0.0; ++k) {
        v = std::min(v0, v + a * period);
        ref[0] += v * period;
        arm.step(ref);
      }
      const double from = arm.q()[0];
      double peak = from;
      while (v > 0.0) {
        v = std::max(0.0, v - a * period);
        ref[0] += v * period;
        arm.step(ref);
        peak = std::max(peak, arm.q()[0]);
      }
      for (int k = 0; k < 500; ++k) {
        arm.step(ref);
        peak = std::max(peak, arm.q()[0]);
      }
      const double measured = (peak - from - v0 * v0 / (2.0 * a)) / v0;
      EXPECT_GE(p.stop_delay_s(), measured) << "zeta " << zeta << ", v0 " << v0 << ", a " << a;
      EXPECT_LE(p.stop_delay_s(), measured + 2.0 * period)
          << "zeta " << zeta << ", v0 " << v0 << ", a " << a;
    }
  }
  // A scenario that leaves ssm.stop_delay_s out follows its arm; a smaller
  // one is a warning.
  const Scenario sc = parse_scenario(kLowTransit, "low_transit.yaml");
  EXPECT_DOUBLE_EQ(sc.generator.ssm.stop_delay_s, sc.arm.stop_delay_s());
  EXPECT_NEAR(sc.arm.stop_delay_s(), 0.0478, 1e-3);
  EXPECT_TRUE(sc.warnings.empty());
  const Scenario quick =
      parse_scenario(std::string(kLowTransit) + "ssm: {stop_delay_s: 0.032}\n", "low_transit.yaml");
  ASSERT_EQ(quick.warnings.size(), 1u);
  EXPECT_NE(quick.warnings[0].find("stop delay"), std::string::npos) << quick.warnings[0];
}

// ISO 13855's approach speed, and the tracker's noise, are what S_p stands
// on: a smaller v_h or Z_d loads, with a warning that says so.
TEST(SafetyTruth, ASlowVhOrASmallZdIsAWarning) {
  const std::string base = kLowTransit;
  const Scenario slow = parse_scenario(base + "ssm: {human_speed: 1.2}\n", "a.yaml");
  ASSERT_EQ(slow.warnings.size(), 1u);
  EXPECT_NE(slow.warnings[0].find("ISO 13855"), std::string::npos) << slow.warnings[0];
  std::string noisy = base;
  noisy.replace(noisy.find("noise_m: 0.005"), 14, "noise_m: 0.03");
  const Scenario small = parse_scenario(noisy, "a.yaml");
  ASSERT_EQ(small.warnings.size(), 1u);
  EXPECT_NE(small.warnings[0].find("noise"), std::string::npos) << small.warnings[0];
  EXPECT_TRUE(parse_scenario(noisy + "ssm: {sensor_error_m: 0.1}\n", "a.yaml").warnings.empty());
}

// A recording file of `frames` in the scenarios directory (removed at the end).
struct Recording {
  std::filesystem::path path;
  explicit Recording(const std::string& name, const std::vector<TrackerFrame>& frames)
      : path(std::filesystem::path(DANGERFIELD_SOURCE_DIR) / "scenarios" / ("." + name)) {
    std::ofstream out(path);
    for (const TrackerFrame& f : frames)
      out << io::tracker_frame_line(f, SkeletonLayout::nite15()) << "\n";
  }
  ~Recording() { std::filesystem::remove(path); }
  std::string scenario(double duration_s, const std::string& extra = "") const {
    return "name: recorded\nrobot: irb140\nduration_s: " + std::to_string(duration_s) +
           "\nperiod_s: 0.004\nstart_q_deg: [-60, 20, -10, 0, 70, 0]\n"
           "supervisor: {df_sup: 42.0, df_inf: 30.0, max_obstacle_age_s: 0.2}\n" +
           extra +
           "task:\n  cycles: 2\n  waypoints:\n"
           "    - {name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0], dwell_s: 1.0}\n"
           "    - {name: above_place, q_deg: [70, 20, -10, 0, 70, 0], dwell_s: 1.0}\n"
           "person: {replay: " +
           path.filename().string() + "}\n";
  }
};

std::string scenario_file() {
  return (std::filesystem::path(DANGERFIELD_SOURCE_DIR) / "scenarios" / "recorded.yaml").string();
}

// A full-list recording says that a person left: person 1 is hidden for
// 2.5 s (listed, nothing usable: a stale stop), then no longer listed, and
// person 0 leaves later; the arm goes back to work and finishes. The same
// people as one-person frames cannot say it: the hidden person's data age
// for ever, and the arm stays stopped.
TEST(SafetyTruth, AFullListRecordingSaysWhoLeft) {
  std::vector<TrackerFrame> lists, singles;
  for (int k = 0; k < 30 * 12; ++k) {
    const double t = k / 30.0;
    TrackerFrame f{t, k, true, {}};
    if (t < 9.0) f.bodies.push_back(testing::standing_person(0, 2.5, 1.5));
    if (t < 3.0)
      f.bodies.push_back(testing::standing_person(1, 2.5, -1.5));
    else if (t < 5.5)
      f.bodies.push_back(
          testing::standing_person(1, 2.5, -1.5, 0.0));  // hidden (longer than max_blind_s)
    lists.push_back(f);
    for (Skeleton& b : f.bodies) {
      b.t_s = t;
      singles.push_back(TrackerFrame{t, k, false, {b}});
    }
  }
  const Recording full("who_left.jsonl", lists), one("who_left_singles.jsonl", singles);
  // The run ends with the recording (after it, nobody's data are fresh).
  const Scenario sc = parse_scenario(full.scenario(11.9), scenario_file());
  EXPECT_EQ(sc.replay.size(), lists.size());
  const SimSummary s = run_quiet(sc);
  int stale = 0;
  for (const Transition& t : s.transitions) stale += t.reason == TransitionReason::kStaleObstacles;
  EXPECT_EQ(stale, 1);
  EXPECT_TRUE(s.done);
  EXPECT_EQ(s.true_ssm_violation_by_reason_s[2], 0.0);  // the hidden person's is "unseen"
  const SimSummary forever = run_quiet(parse_scenario(one.scenario(11.9), scenario_file()));
  EXPECT_FALSE(forever.done);
  EXPECT_EQ(forever.transitions.back().to, SupervisorState::kProtectiveStop);
}

// A recording with more people in view at once than max_people is refused
// at load, at the line where they are too many, with the key to change.
TEST(SafetyTruth, ASevenPersonRecordingIsRefusedAtLoad) {
  std::vector<TrackerFrame> frames;
  for (int k = 0; k < 10; ++k) {
    TrackerFrame f{k / 30.0, k, true, {}};
    for (int i = 0; i < 7; ++i) f.bodies.push_back(testing::standing_person(i, 3.0, -3.0 + i));
    frames.push_back(f);
  }
  const Recording seven("seven.jsonl", frames);
  try {
    (void)parse_scenario(seven.scenario(5.0), scenario_file());
    FAIL() << "seven people in view loaded with max_people 6";
  } catch (const io::ConfigError& e) {
    EXPECT_EQ(e.key(), "max_people") << e.what();
    EXPECT_EQ(e.line(), 1) << e.what();
    EXPECT_NE(std::string(e.what()).find("7 people in view at once"), std::string::npos)
        << e.what();
  }
  const Scenario fits = parse_scenario(seven.scenario(5.0, "max_people: 7\n"), scenario_file());
  EXPECT_EQ(fits.max_people, 7);
  // One-person frames count as the tracks do: everyone named since the last full list.
  std::vector<TrackerFrame> singles;
  for (int i = 0; i < 7; ++i)
    singles.push_back(TrackerFrame{0.1 * i, i, false, {testing::standing_person(i, 3, i)}});
  const Recording one("seven_singles.jsonl", singles);
  EXPECT_THROW((void)parse_scenario(one.scenario(5.0), scenario_file()), io::ConfigError);
}

// A person first seen inside S_p (out of an occlusion) breaks any SSM: a
// recording where someone appears beside the moving arm. The arm makes a
// protective stop (kFirstSeenInside); the truth counts the time, put down to
// the person's being unseen, apart from the rest.
TEST(SafetyTruth, APersonFirstSeenInsideSpIsCountedApart) {
  std::vector<TrackerFrame> frames;
  for (int k = 0; k < 30 * 8; ++k) {
    const double t = k / 30.0;
    TrackerFrame f{t, k, true, {}};
    f.bodies.push_back(testing::standing_person(0, 3.0, 0.0));
    if (t >= 2.0)
      f.bodies.push_back(testing::standing_person(1, 0.75, 0.35));  // out of nowhere, by the arm
    frames.push_back(f);
  }
  const Recording rec("first_seen.jsonl", frames);
  const Scenario sc = with(parse_scenario(rec.scenario(6.0), scenario_file()), Controller::kSsm);
  const SimSummary s = run_quiet(sc);
  std::printf("first seen inside S_p: true S < S_p %.3f s (unseen %.3f s, within %.3f s)\n",
              s.true_ssm_violation_s, s.true_ssm_violation_by_reason_s[1],
              s.true_ssm_violation_by_reason_s[2]);
  EXPECT_GT(s.true_ssm_violation_s, 0.0);
  EXPECT_EQ(s.true_ssm_violation_by_reason_s[1], s.true_ssm_violation_s);
  EXPECT_EQ(s.true_ssm_violation_by_reason_s[2], 0.0);
  // No reachable set of an earlier frame accounted for them: a protective stop.
  int first_seen = 0;
  for (const Transition& t : s.transitions)
    first_seen += t.reason == TransitionReason::kFirstSeenInside ? 1 : 0;
  EXPECT_EQ(first_seen, 1);
}

// One tracker id, two bodies 2.9 m apart, alternating: two people to the
// tracks, each as fresh as its own frames; the jumps are counted. A single
// stray frame leaves the old body as a ghost, its data ageing, until it
// could have walked to where the id's body is.
TEST(SafetyTruth, AnIdentityJumpIsTwoBodies) {
  const PersonModel model(SkeletonLayout::nite15(), PrimitiveJoints::nite15(), BodyRadii{}, 0.5);
  PeopleTracks tracks(2);
  for (int k = 0; k < 20; ++k) {
    const double t = k / 30.0;
    tracks.see_frame(
        TrackerFrame{t, k, false, {testing::standing_person(3, k % 2 == 0 ? 1.0 : 3.9, 0.0)}},
        model, t);
  }
  EXPECT_EQ(tracks.count(), 2);
  EXPECT_EQ(tracks.obstacles().size(), 20u);
  EXPECT_EQ(tracks.identity_jumps(), 19);
  EXPECT_NEAR(tracks.age(19 / 30.0), 1 / 30.0, 1e-12);  // both bodies fresh
  for (int j = 0; j < 20; ++j) EXPECT_EQ(tracks.person_of(j), 3);
  // A stray frame: the ghost ages until the id's body could have come from it.
  PeopleTracks stray(2);
  stray.see_frame(TrackerFrame{0.0, 0, false, {testing::standing_person(5, 1.0, 0.0)}}, model, 0.0);
  stray.see_frame(TrackerFrame{0.1, 1, false, {testing::standing_person(5, 3.9, 0.0)}}, model, 0.1);
  EXPECT_EQ(stray.count(), 2);
  EXPECT_NEAR(stray.age(0.2), 0.2, 1e-12);  // the ghost's: the arm will stop on it
  double t = 0.1;
  while (stray.count() == 2 && t < 5.0) {
    t += 1 / 30.0;
    stray.see_frame(TrackerFrame{t, 2, false, {testing::standing_person(5, 3.9, 0.0)}}, model, t);
  }
  // 2.9 m at 2.0 m/s, less the tolerance: about 1.3 s.
  EXPECT_NEAR(t, (2.9 - PeopleTracks::kJumpToleranceM) / PeopleTracks::kJumpSpeedMps, 0.05);
  EXPECT_EQ(stray.count(), 1);
  EXPECT_EQ(stray.identity_jumps(), 1);
}

// The cell's rule for who guides: the person whose tracked hand is nearest
// the tool, within the distance; nobody's within it: no one.
TEST(SafetyTruth, TheNearestTrackedHandIsTheGuide) {
  const PersonModel model(SkeletonLayout::nite15(), PrimitiveJoints::nite15(), BodyRadii{}, 0.5);
  PeopleTracks tracks;
  TrackerFrame f{
      0.0, 0, true, {testing::standing_person(4, 1.0, 0.0), testing::standing_person(9, 1.0, 1.0)}};
  tracks.see_frame(f, model, 0.0);
  const Vec3 hand9 =
      f.bodies[1].position[static_cast<std::size_t>(SkeletonLayout::nite15().index("left_hand"))];
  EXPECT_EQ(tracks.nearest_hand(hand9 + Vec3(0.05, 0.0, 0.0), 0.3), 9);
  EXPECT_EQ(tracks.nearest_hand(hand9 + Vec3(0.0, 0.0, 1.0), 0.3), -1);
  const int ids[] = {9};
  const std::span<const ObstacleInfo> info = tracks.obstacle_info(0.0, ids);
  ASSERT_EQ(info.size(), 20u);
  for (std::size_t j = 0; j < info.size(); ++j) EXPECT_EQ(info[j].on_tool, j >= 10);
}

}  // namespace
}  // namespace dangerfield::sim
