// The controllers a user compares (docs/ssm.md): the path controllers stay on
// their nominal path, zone_stop stops and slows in its zones, ssm keeps
// S >= S_p for random people no faster than v_h, and the controller key is
// read and checked.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "dangerfield/io/config_error.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/motion_controller.hpp"
#include "dangerfield/path.hpp"
#include "dangerfield/sim/simulator.hpp"
#include "test_util.hpp"

namespace dangerfield::sim {
namespace {

using testing::Rng;
using testing::test_count;

// The registry: one entry per controller, its name the files', its index
// the Controller's, every name read back to the same controller.
TEST(MotionControllerRegistry, NamesEachControllerOnceAtItsIndex) {
  const auto registry = controller_registry();
  ASSERT_EQ(registry.size(), 4u);
  EXPECT_EQ(controller_names(),
            (std::vector<std::string>{"danger_field", "danger_field+ssm", "ssm", "zone_stop"}));
  const RobotModel model = io::load_robot("irb140");
  for (std::size_t i = 0; i < registry.size(); ++i) {
    const Controller c = Controller::at(static_cast<int>(i));
    EXPECT_STREQ(to_string(c), registry[i].name);
    Controller back = Controller::kZoneStop;
    if (i == 3) back = Controller::kDangerField;
    ASSERT_TRUE(controller_from_string(registry[i].name, back));
    EXPECT_EQ(back, c);
    EXPECT_STREQ(make_motion_controller(c, model)->name(), registry[i].name);
    EXPECT_STREQ(motion_controller(c).name(), registry[i].name);
  }
  Controller unchanged = Controller::kSsm;
  EXPECT_FALSE(controller_from_string("danger-field", unchanged));
  EXPECT_EQ(unchanged, Controller::kSsm);
}

// What each of the four asks of the supervisor (docs/ssm.md's table).
TEST(MotionControllerRegistry, TheFourControllersProperties) {
  struct Expected {
    Controller c;
    bool joint_goals, suspends, guard, monitor, guards_with_ssm;
    double growth;
    int periods;
  };
  for (const Expected& e :
       {Expected{Controller::kDangerField, false, true, false, false, false, 1.6, 1},
        Expected{Controller::kDangerFieldSsm, false, true, true, true, true, 0.0, 1},
        Expected{Controller::kSsm, true, false, false, true, false, 0.0, 2},
        Expected{Controller::kZoneStop, true, false, false, false, false, 0.0, 2}}) {
    const MotionController& m = motion_controller(e.c);
    SCOPED_TRACE(m.name());
    EXPECT_EQ(m.needs_joint_goals(), e.joint_goals);
    EXPECT_EQ(m.suspends_on_field(), e.suspends);
    GeneratorParams p;
    p.ssm_guard = !e.guard;
    EXPECT_EQ(m.generator_params(p).ssm_guard, e.guard);
    EXPECT_EQ(m.uses_ssm_monitor(), e.monitor);
    EXPECT_EQ(m.guards_with_ssm(), e.guards_with_ssm);
    EXPECT_EQ(m.auto_growth_speed_mps(), e.growth);
    EXPECT_EQ(m.reaction_periods(), e.periods);
    EXPECT_EQ(m.zone(), Zone::kClear);
    SupervisorParams s;
    s.controller = e.c;
    EXPECT_EQ(s.growth_speed(), e.growth);
  }
}

// Degenerate: an index past the registry has no name and makes nothing.
TEST(MotionControllerRegistry, AnIndexOutsideTheRegistryIsAnError) {
  const RobotModel model = io::load_robot("irb140");
  for (const int i : {-1, 4, 1000}) {
    EXPECT_STREQ(to_string(Controller::at(i)), "?");
    EXPECT_THROW((void)make_motion_controller(Controller::at(i), model), Error);
    EXPECT_THROW((void)motion_controller(Controller::at(i)), Error);
  }
}

Scenario head_on(Controller c) {
  Scenario sc = load_scenario(std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/head_on.yaml");
  sc.supervisor.controller = c;
  // The simulated arm's reaction (its delay and its lag's time constant) is
  // the robot's part of T_s, as a real robot's would be (docs/ssm.md).
  sc.generator.ssm.stop_delay_s = sc.arm.delay_s + 1.0 / (2.0 * M_PI * sc.arm.natural_frequency_hz);
  return sc;
}

// Distance of x from the segment a -> b in joint space.
double distance_to_segment(const VecX& x, const VecX& a, const VecX& b) {
  const VecX d = b - a;
  const double len2 = d.squaredNorm();
  const double s = len2 > 0.0 ? std::clamp((x - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return (x - (a + s * d)).norm();
}

// The reference of ssm and zone_stop lies on the line from where the move to
// a waypoint began to the waypoint, through every slowdown and stop.
TEST(Controllers, PathControllersNeverLeaveTheNominalPath) {
  for (Controller c : {Controller::kSsm, Controller::kZoneStop}) {
    const Scenario sc = head_on(c);
    const SimResult r = run_scenario(sc);
    ASSERT_EQ(r.summary.protective_stops, 0) << to_string(c);
    ASSERT_TRUE(r.summary.done) << to_string(c);
    VecX from = sc.start_q;
    int waypoint = -1;
    double worst = 0.0, slowest_scale = 1.0;
    for (std::size_t k = 0; k < r.records.size(); ++k) {
      const CycleRecord& rec = r.records[k];
      if (rec.state != SupervisorState::kRunning) continue;
      if (rec.waypoint != waypoint) {
        // A new move starts where the cycle that reached the last one left
        // the reference.
        if (waypoint >= 0) from = rec.q_ref;
        waypoint = rec.waypoint;
      }
      const VecX& goal = sc.task.waypoints[static_cast<std::size_t>(waypoint)].q;
      const double off = distance_to_segment(rec.q_ref, from, goal);
      worst = std::max(worst, off);
      slowest_scale = std::min(slowest_scale, rec.speed_scale);
    }
    std::printf("%s: reference at most %.2e rad off its path; slowest scale %.3f\n", to_string(c),
                worst, slowest_scale);
    EXPECT_LE(worst, 1e-9) << to_string(c);
    EXPECT_EQ(slowest_scale, 0.0) << to_string(c) << ": the person in the way stopped it";
  }
}

// zone_stop: at standstill while the person has been in the protective zone
// for longer than the arm needs to stop, the tool at the reduced speed while
// they are in the warning zone, and at full speed with nobody near.
// The nominal path speed stops its bisection once the midpoint rounds to an
// end (nothing changes after that) and the controller passes it to the
// acceleration once: both bit for bit the full 60 halvings, and the speed
// never carries the step and its braking past the line's end.
TEST(Controllers, TheNominalPathSpeedIsTheFullBisectionsBitForBit) {
  const auto braking = [](double v, double a, double h) {
    if (!(v > 0.0)) return 0.0;
    const double n = std::max(std::ceil(v / (a * h) - 1e-12) - 1.0, 0.0);
    return h * (n * v - a * h * n * (n + 1.0) / 2.0);
  };
  const auto reference = [&](double s, double length, double speed, double a, double h) {
    const double left = std::max(length - s, 0.0);
    const auto fits = [&](double v) { return h * v + braking(v, a, h) <= left; };
    if (fits(speed)) return speed;
    double lo = 0.0, hi = speed;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (fits(mid) ? lo : hi) = mid;
    }
    return lo;
  };
  Rng rng(4242);
  for (int k = 0; k < test_count(20000); ++k) {
    const double length = rng.chance(0.1) ? 0.0 : std::pow(10.0, rng.uniform(-6.0, 1.0));
    const double s = rng.uniform(0.0, 1.05) * length;
    const double speed = std::pow(10.0, rng.uniform(-3.0, 1.0));
    const double a = std::pow(10.0, rng.uniform(-2.0, 2.0));
    const double h = rng.chance(0.5) ? 0.004 : rng.uniform(5e-4, 0.05);
    const double v = nominal_path_speed(s, length, speed, a, h);
    ASSERT_EQ(v, reference(s, length, speed, a, h)) << s << " " << length << " " << speed;
    EXPECT_LE(h * v + braking(v, a, h), std::max(length - s, 0.0) + 1e-15) << k;
    const double sdot = rng.uniform(-1.0, 1.0) * speed, sigma = rng.uniform(-0.2, 1.2);
    EXPECT_EQ(path_acceleration(s, sdot, length, speed, a, sigma, h),
              path_acceleration_at(v, sdot, a, sigma, h));
  }
}

TEST(Controllers, ZoneStopStopsInsideItsZoneAndSlowsInTheWarningZone) {
  const Scenario sc = head_on(Controller::kZoneStop);
  const RobotModel model = io::load_robot(sc.robot);
  RobotData data(model);
  double protective_since = -1.0, warning_since = -1.0;
  int stopped_checks = 0, slowed_checks = 0;
  double worst_stopped = 0.0, worst_warning_speed = 0.0, fastest_clear = 0.0;
  RunOptions options;
  options.on_cycle = [&](const CycleView& v) {
    const double t = v.record.t;
    const SupervisorOutput& out = v.output;
    if (out.state != SupervisorState::kRunning) return;
    protective_since =
        out.zone == Zone::kProtective ? (protective_since < 0 ? t : protective_since) : -1.0;
    warning_since = out.zone == Zone::kWarning ? (warning_since < 0 ? t : warning_since) : -1.0;
    forward_kinematics(model, data, out.generator.q);
    compute_tool_jacobian(model, data);
    const double tool_speed = (data.tool_jacobian.topRows<3>() * out.generator.qd).norm();
    if (protective_since >= 0.0 && t - protective_since > 0.5) {
      worst_stopped = std::max(worst_stopped, out.generator.qd.cwiseAbs().maxCoeff());
      ++stopped_checks;
    }
    if (warning_since >= 0.0 && t - warning_since > 0.5) {
      worst_warning_speed = std::max(worst_warning_speed, tool_speed);
      ++slowed_checks;
    }
    if (out.zone == Zone::kClear) fastest_clear = std::max(fastest_clear, tool_speed);
  };
  options.keep_records = false;
  const SimResult r = run_scenario(sc, options);
  std::printf(
      "zone_stop: %d cycles in the protective zone (fastest joint %.2e rad/s), %d in the "
      "warning zone (tool at most %.3f m/s), fastest clear %.2f m/s\n",
      stopped_checks, worst_stopped, slowed_checks, worst_warning_speed, fastest_clear);
  EXPECT_GT(stopped_checks, 1000);  // the person stands in the way for 10 s
  EXPECT_EQ(worst_stopped, 0.0);
  EXPECT_GT(slowed_checks, 50);
  EXPECT_LE(worst_warning_speed, sc.supervisor.zone.reduced_speed * (1.0 + 1e-9));
  EXPECT_GT(fastest_clear, 2.0 * sc.supervisor.zone.reduced_speed);
  EXPECT_TRUE(r.summary.done);
}

// ssm: people walking at random toward the arm, no faster than v_h, on a
// tracker whose data is never older than max_obstacle_age_s: no cycle with
// S < S_p while the arm moves. The shortened cell of head_on, 6 s per run.
TEST(Controllers, SsmKeepsTheSeparationForRandomPeople) {
  Scenario base = head_on(Controller::kSsm);
  base.duration_s = 6.0;
  base.task.cycles = 3;
  Rng rng(15066);
  const int runs = test_count(200);
  int slowed = 0, near = 0, stopped = 0, truth_faster = 0;
  double least_margin_moving = 1e300, truth_least = 1e300;
  for (int r = 0; r < runs; ++r) {
    Scenario sc = base;
    sc.seed = static_cast<std::uint64_t>(r + 1);
    PersonParams p;
    const double bearing = rng.uniform(-M_PI, M_PI), range = rng.uniform(1.5, 3.0);
    p.start = Vec3(range * std::cos(bearing), range * std::sin(bearing), 0.0);
    p.heading_deg = rng.uniform(-180.0, 180.0);
    for (double at = rng.uniform(0.0, 1.0); at < sc.duration_s; at += rng.uniform(0.8, 2.5)) {
      PersonAction a;
      a.at_s = at;
      const double b = rng.uniform(-M_PI, M_PI), d = rng.uniform(0.35, 2.0);
      a.point = Vec3(d * std::cos(b), d * std::sin(b), 0.0);
      a.speed = rng.uniform(0.3, 1.0);  // with the arm swing, below v_h = 1.6 m/s
      p.timeline.push_back(a);
    }
    ScenarioPerson person;
    person.motion = p;
    TrackerParams& tracker = person.tracker;
    tracker.latency_s = rng.uniform(0.0, 0.1);
    tracker.rate_hz = rng.uniform(15.0, 60.0);
    tracker.dropout = 0.0;
    sc.supervisor.max_obstacle_age_s = tracker.latency_s + 1.0 / tracker.rate_hz + 0.02;
    sc.people = {person};
    RunOptions options;
    options.keep_records = false;
    double least = 1e300, least_scale = 1.0;
    options.on_cycle = [&](const CycleView& v) {
      const bool moving =
          v.output.generator.qd.cwiseAbs().maxCoeff() > sc.supervisor.standstill_speed;
      if (moving && std::isfinite(v.record.ssm_margin))
        least = std::min(least, v.record.ssm_margin);
      least_scale = std::min(least_scale, v.record.speed_scale);
    };
    const SimResult res = run_scenario(sc, options);
    EXPECT_EQ(res.summary.ssm_violation_s, 0.0) << "run " << r << ": " << res.summary.ssm_violations
                                                << " violations, least margin " << least << " m";
    EXPECT_EQ(res.summary.limit_violations, 0) << "run " << r;
    // The truth: no contact while moving, and no S < S_p_true within SSM's
    // assumptions (a hand swung toward the arm faster than v_h is not one).
    EXPECT_EQ(res.summary.true_contacts_moving, 0) << "run " << r;
    EXPECT_EQ(res.summary.true_ssm_violation_by_reason_s[2], 0.0) << "run " << r;
    truth_faster += res.summary.true_ssm_violation_by_reason_s[0] > 0.0;
    truth_least = std::min(truth_least, res.summary.true_min_ssm_margin_m);
    least_margin_moving = std::min(least_margin_moving, least);
    slowed += least_scale < 1.0;
    near += least < 0.1;
    stopped += res.summary.ssm_violation_standstill_s > 0.0;
  }
  std::printf(
      "ssm: %d runs, %d slowed for the person, %d came within 0.1 m of S_p while moving, "
      "%d had a person inside S_p at standstill; least margin while moving %.4f m; the truth: "
      "least margin %.4f m, %d runs with a part faster than v_h\n",
      runs, slowed, near, stopped, least_margin_moving, truth_least, truth_faster);
  EXPECT_GT(slowed, runs / 3);  // the people came close enough to matter
  EXPECT_GT(near, runs / 20);   // and some to the edge of S_p
}

// danger_field+ssm's keys (docs/formats.md): the suspension's rule and the
// field's gains under the guard read, a wrong value is refused at its key.
TEST(Controllers, TheGuardsSuspensionAndGainsAreReadAndChecked) {
  const std::string file = std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/head_on.yaml";
  const std::string text = testing::read_file(file);
  const auto with = [&](const std::string& sup, const std::string& gen) {
    std::string t = text;
    t.replace(t.find("\nsupervisor:\n"), 13, "\nsupervisor:\n" + sup);
    t.replace(t.find("\ngenerator:\n"), 12, "\ngenerator:\n" + gen);
    return parse_scenario(t, file);
  };
  const Scenario defaults = with("", "");
  EXPECT_EQ(defaults.supervisor.ssm_suspend, SsmSuspend::kPush);
  EXPECT_TRUE(defaults.supervisor.ssm_resume);
  EXPECT_EQ(defaults.generator.gains.guard_alpha, 0.0);
  EXPECT_EQ(defaults.generator.gains.guard_beta, 0.0);
  EXPECT_TRUE(defaults.generator.gains.null_space_evasion);
  const Scenario set = with("  ssm_suspend: field\n  ssm_resume: false\n",
                            "  guard_alpha: 1.5\n  guard_beta: 2.0\n  null_space_evasion: false\n"
                            "  null_space_damping: 0.05\n  null_space_gain: 2\n");
  EXPECT_EQ(set.supervisor.ssm_suspend, SsmSuspend::kField);
  EXPECT_FALSE(set.supervisor.ssm_resume);
  EXPECT_EQ(set.generator.gains.guard_alpha, 1.5);
  EXPECT_EQ(set.generator.gains.guard_beta, 2.0);
  EXPECT_FALSE(set.generator.gains.null_space_evasion);
  EXPECT_EQ(set.generator.gains.null_space_damping, 0.05);
  EXPECT_EQ(set.generator.gains.null_space_gain, 2.0);
  const std::pair<std::string, std::string> bad[] = {
      {"  ssm_suspend: sometimes\n", ""}, {"", "  guard_alpha: -1\n"},
      {"", "  guard_beta: .nan\n"},       {"", "  null_space_damping: 0\n"},
      {"", "  null_space_gain: 1e9\n"},   {"", "  null_space_evasion: maybe\n"}};
  const char* keys[] = {"ssm_suspend",        "guard_alpha",     "guard_beta",
                        "null_space_damping", "null_space_gain", "null_space_evasion"};
  for (int i = 0; i < 6; ++i) {
    try {
      (void)with(bad[i].first, bad[i].second);
      ADD_FAILURE() << keys[i] << " loaded a wrong value";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(keys[i]), std::string::npos) << e.what();
    }
  }
}

// The controller key: every name reads, an unknown one is refused at its
// line, and a path controller with a Cartesian waypoint says which.
TEST(Controllers, TheControllerKeyIsReadAndChecked) {
  const std::string file = std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/head_on.yaml";
  std::string text = testing::read_file(file);
  ASSERT_EQ(text.find("ssm: {"), std::string::npos);  // the ssm: section below is the only one
  for (const char* name : {"danger_field", "danger_field+ssm", "ssm", "zone_stop"}) {
    const Scenario sc = parse_scenario(text + "controller: " + name + "\n", file);
    EXPECT_STREQ(to_string(sc.supervisor.controller), name);
  }
  try {
    (void)parse_scenario(text + "controller: iso\n", file);
    FAIL() << "an unknown controller loaded";
  } catch (const Error& e) {
    EXPECT_EQ(e.key(), "controller");
    EXPECT_NE(std::string(e.what()).find("danger_field+ssm"), std::string::npos) << e.what();
  }
  const Scenario ssm = parse_scenario(
      text +
          "controller: ssm\nssm: {human_speed: 1.8, human_speed_near: 2.2, stop_delay_s: 0.03}\n"
          "zone: {protective_radius_m: 1.0, warning_radius_m: 1.5}\n",
      file);
  EXPECT_EQ(ssm.generator.ssm.human_speed, 1.8);
  EXPECT_EQ(ssm.generator.ssm.stop_delay_s, 0.03);
  EXPECT_EQ(ssm.supervisor.zone.warning_radius_m, 1.5);
  try {
    (void)parse_scenario(text + "ssm: {human_speed: 2.5}\n", file);  // above human_speed_near
    FAIL() << "a near speed below the far one loaded";
  } catch (const Error& e) {
    EXPECT_EQ(e.key(), "ssm") << e.what();  // the mapping's line: the key is not in it
    EXPECT_NE(std::string(e.what()).find("human_speed_near: expected"), std::string::npos);
  }
  try {
    (void)parse_scenario(text + "zone: {warning_radius_m: 0.5}\n", file);
    FAIL() << "a warning zone inside the protective one loaded";
  } catch (const Error& e) {
    EXPECT_EQ(e.key(), "zone.warning_radius_m") << e.what();
  }
  // A Cartesian waypoint: one message from the file, the library and the
  // command line (controller_task_problem).
  std::string cartesian = text;
  const std::string wp = "{name: above_place, q_deg: [70, 20, -10, 0, 70, 0]";
  cartesian.replace(cartesian.find(wp), wp.size(),
                    "{name: above_place, attraction: cartesian, position: [-0.2, 0.5, 0.7], "
                    "rpy_deg: [180, 0, 0]");
  const std::string expected =
      "controller zone_stop follows straight lines in joint space: expected joint goals, but "
      "waypoint 1 (above_place) is kept Cartesian (attraction: cartesian)";
  try {
    (void)parse_scenario(cartesian + "controller: zone_stop\n", file);
    FAIL() << "a Cartesian waypoint loaded for zone_stop";
  } catch (const Error& e) {
    EXPECT_EQ(e.key(), "controller");
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
  Scenario sc = parse_scenario(cartesian, file);
  sc.supervisor.controller = Controller::kZoneStop;
  EXPECT_EQ(controller_task_problem(sc.supervisor.controller, sc.task), expected);
  try {
    Supervisor sup(io::load_robot("irb140"), sc.generator, sc.supervisor, sc.task);
    FAIL() << "the supervisor took a Cartesian waypoint for zone_stop";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
}

// docs/ssm.md's fast walker (2 m/s straight at the pick-up while the arm
// heads there): as the controllers saw the person, the SSM guard under the
// paper's generator and the ssm controller keep S >= S_p while they move
// the arm, and the truth never sees S < S_p_true within SSM's assumptions;
// nobody is touched. Where the cell assumes slower people, the truth
// sees S < S_p_true and puts it down to the person's speed.
TEST(Controllers, AFastWalkerIsKeptOutsideSpOnlyWithSsm) {
  Scenario sc = load_scenario(std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/fast_walker.yaml");
  sc.duration_s = 20.0;  // the walk, the stand and the leaving
  double violation[3] = {}, truth[3] = {}, within[3] = {};
  const Controller controllers[3] = {Controller::kDangerField, Controller::kDangerFieldSsm,
                                     Controller::kSsm};
  for (int i = 0; i < 3; ++i) {
    sc.supervisor.controller = controllers[i];
    RunOptions quiet;
    quiet.keep_records = false;
    const SimSummary s = run_scenario(sc, quiet).summary;
    violation[i] = s.ssm_violation_s;
    truth[i] = s.true_ssm_violation_s;
    within[i] = s.true_ssm_violation_by_reason_s[2];
    EXPECT_EQ(s.contacts, 0) << to_string(controllers[i]);
    EXPECT_EQ(s.true_contacts_moving, 0) << to_string(controllers[i]);
    EXPECT_EQ(s.limit_violations, 0) << to_string(controllers[i]);
    EXPECT_EQ(s.protective_stops, 0) << to_string(controllers[i]);
  }
  std::printf(
      "fast walker, S < S_p while moving (as seen / true): danger_field %.3f / %.3f s, "
      "danger_field+ssm %.3f / %.3f s, ssm %.3f / %.3f s\n",
      violation[0], truth[0], violation[1], truth[1], violation[2], truth[2]);
  EXPECT_EQ(violation[1], 0.0);
  EXPECT_EQ(violation[2], 0.0);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(within[i], 0.0) << to_string(controllers[i]);
  // A cell that assumes people no faster than 1.2 m/s (a warning at load):
  // the walker breaks it, and the truth says so.
  sc.generator.ssm.human_speed = 1.0;
  sc.generator.ssm.human_speed_near = 1.2;
  sc.supervisor.controller = Controller::kSsm;
  RunOptions quiet;
  quiet.keep_records = false;
  const SimSummary slow = run_scenario(sc, quiet).summary;
  std::printf("v_h 1.0-1.2 m/s: true S < S_p %.3f s, %.3f s of it faster than v_h\n",
              slow.true_ssm_violation_s, slow.true_ssm_violation_by_reason_s[0]);
  EXPECT_GT(slow.true_ssm_violation_s, 0.0);
  EXPECT_EQ(slow.true_ssm_violation_by_reason_s[0], slow.true_ssm_violation_s);
}

// `dangerfield sim --controller`: the summary names it and has the SSM keys
// and the loss against nobody; an unknown name is refused.
TEST(Controllers, TheSimCommandRunsAnyController) {
  const auto dir = std::filesystem::temp_directory_path() / "dangerfield_test_controller_cli";
  std::filesystem::remove_all(dir);
  const std::string scenario = testing::data_path("scenarios/machine_tending_short.yaml");
  const auto r = testing::run_cli(
      "sim " + scenario + " --controller ssm --no-replay --no-figures " + "--out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("controller                   ssm"), std::string::npos) << r.out;
  const auto summary = nlohmann::json::parse(testing::read_file((dir / "summary.json").string()));
  EXPECT_EQ(summary["controller"], "ssm");
  for (const char* key : {"min_separation_m", "ssm_violation_s", "ssm_violations",
                          "ssm_violation_standstill_s", "throughput_cycles_per_h"})
    EXPECT_TRUE(summary.contains(key)) << key;
  EXPECT_TRUE(summary["cycle_time_loss_s"].is_number()) << summary["cycle_time_loss_s"];
  const std::string header = testing::read_file((dir / "log.csv").string()).substr(0, 2000);
  EXPECT_NE(header.find("separation,ssm_required,ssm_margin,speed_scale,nearest_person,ssm_person,"
                        "true_separation,true_ssm_required,true_ssm_margin\n"),
            std::string::npos);
  std::filesystem::remove_all(dir);
  const auto bad = testing::run_cli("sim " + scenario + " --controller iso");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--controller"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace dangerfield::sim
