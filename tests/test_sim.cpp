// The simulator: scenario files, the person and tracker models, the arm model,
// and the acceptance of every shipped scenario on a shortened copy.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_util.hpp"
#include "config_edits.hpp"
#include "dangerfield/cell/cell.hpp"
#include "dangerfield/inverse_kinematics.hpp"
#include "dangerfield/io/config_error.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/sim/replay.hpp"
#include "dangerfield/sim/simulator.hpp"
#include "test_util.hpp"

namespace dangerfield::sim {
namespace {

std::string scenario_path(const std::string& name) {
  return std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/" + name + ".yaml";
}
std::string short_path(const std::string& name) {
  return testing::data_path("scenarios/" + name + ".yaml");
}
using testing::read_file;

// Mean tool speed over [a, b) of time since the start of `waypoint` (1-based)
// in `cycle` (1-based), until `until` (absolute time).
double mean_speed_in_leg(const SimResult& r, int cycle, int waypoint, double a, double b,
                         double until) {
  double t0 = -1.0, sum = 0.0;
  int n = 0;
  for (const CycleRecord& c : r.records) {
    if (c.cycle + 1 != cycle || c.waypoint + 1 != waypoint) continue;
    if (t0 < 0.0) t0 = c.t;
    const double phase = c.t - t0;
    if (phase >= a && phase < b && c.t < until) {
      sum += c.tool_speed;
      ++n;
    }
  }
  return n > 0 ? sum / n : -1.0;
}

TEST(Sim, MachineTendingShortenedMeetsThePapersOutcome) {
  const Scenario sc = load_scenario(short_path("machine_tending_short"));
  const SimResult r = run_scenario(sc);
  const SimSummary& s = r.summary;
  ASSERT_TRUE(s.done);
  EXPECT_EQ(s.cycles_completed, 3);
  ASSERT_EQ(s.cycle_times_s.size(), 3u);
  // Suspended during each visit (cycles 2 and 3), never in cycle 1.
  ASSERT_EQ(s.suspensions.size(), 2u);
  const double end1 = s.cycle_times_s[0], end2 = end1 + s.cycle_times_s[1];
  const double end3 = end2 + s.cycle_times_s[2];
  EXPECT_GT(s.suspensions[0].first, end1);
  EXPECT_LT(s.suspensions[0].second, end2);
  EXPECT_GT(s.suspensions[1].first, end2);
  EXPECT_LT(s.suspensions[1].second, end3);
  // Visits start at 13 s and 33 s (walk-in) and end by 28 s and 48 s.
  EXPECT_GT(s.suspensions[0].first, 13.0);
  EXPECT_LT(s.suspensions[0].second, 28.0);
  EXPECT_GT(s.suspensions[1].first, 33.0);
  EXPECT_LT(s.suspensions[1].second, 48.0);
  EXPECT_GT(s.min_clearance_m, 0.10);
  EXPECT_EQ(s.contacts, 0);
  EXPECT_EQ(s.limit_violations, 0);
  EXPECT_EQ(s.protective_stops, 0);
  // It slows before it suspends: the leg to the pick-up in cycle 2 (person
  // approaching) against the same phase of cycle 1 (no one there).
  const double t_susp = s.suspensions[0].first;
  double first_leg_start = -1.0;
  for (const CycleRecord& c : r.records)
    if (c.cycle == 1 && c.waypoint == 1) {
      first_leg_start = c.t;
      break;
    }
  ASSERT_GT(first_leg_start, 0.0);
  const double window_end = t_susp - first_leg_start;
  ASSERT_GT(window_end, 1.0) << "suspended before the leg got going";
  const double v1 = mean_speed_in_leg(r, 1, 2, 0.9, window_end, 1e9);
  const double v2 = mean_speed_in_leg(r, 2, 2, 0.9, window_end, t_susp);
  std::printf(
      "leg to the pick-up, %.2f..%.2f s into it: mean tool speed %.3f m/s in cycle 1, "
      "%.3f m/s in cycle 2 with the person approaching (%.0f %%)\n",
      0.9, window_end, v1, v2, 100.0 * v2 / v1);
  EXPECT_LT(v2, 0.9 * v1);
  // And it resumes once the person has left.
  for (const Transition& t : s.transitions) {
    if (t.from == SupervisorState::kSuspended) {
      EXPECT_EQ(t.reason, TransitionReason::kFieldBelowInf);
    }
  }
}

TEST(Sim, NoPersonNeverSuspendsAndReportsCycleTimes) {
  Scenario sc = load_scenario(scenario_path("no_person"));
  sc.task.cycles = 1;
  sc.duration_s = 35.0;
  const SimResult r = run_scenario(sc);
  EXPECT_TRUE(r.summary.done);
  EXPECT_TRUE(r.summary.suspensions.empty());
  ASSERT_EQ(r.summary.cycle_times_s.size(), 1u);
  EXPECT_GT(r.summary.cycle_times_s[0], 5.0);
  EXPECT_EQ(r.summary.max_df, 0.0);
  EXPECT_FALSE(std::isfinite(r.summary.min_clearance_m));
  EXPECT_EQ(r.summary.limit_violations, 0);
  // The cell's fixed obstacles: worked next to, never touched.
  EXPECT_EQ(sc.statics.names,
            (std::vector<std::string>{"storage_station", "loading_table", "machine"}));
  EXPECT_EQ(r.summary.static_contacts, 0);
  EXPECT_GT(r.summary.min_static_clearance_m, 0.04);
  EXPECT_LT(r.summary.min_static_clearance_m, 0.10);
}

// Why the static obstacles are kept out of the DF the supervisor compares with
// df_sup: at the pick-up their field alone exceeds it, so the task would stop
// there for ever, with nobody in the cell.
TEST(Sim, CellObstaclesAloneWouldExceedDfSupAtThePickUp) {
  const Scenario sc = load_scenario(scenario_path("no_person"));
  const RobotModel model = io::load_robot(sc.robot);
  RobotData data(model);
  const DangerField field(model, sc.generator.field, static_cast<int>(sc.statics.obstacles.size()));
  FieldResult f = field.make_result();
  const Waypoint& pick = sc.task.waypoints[2];
  ASSERT_EQ(pick.name, "pick");
  VecX q(6);
  q << -60, 38, -8, 0, 60, 0;  // the q_deg of `pick` in the scenario
  q *= M_PI / 180.0;
  forward_kinematics(model, data, q);
  compute_link_jacobians(model, data);
  ASSERT_LT((tool_pose(model, data).translation() - pick.pose.translation()).norm(), 1e-9);
  ASSERT_EQ(field.evaluate(data, VecX::Zero(model.dof()), sc.statics.obstacles, f),
            FieldStatus::kOk);
  std::printf("static DF at the pick-up: %.1f (df_sup %.1f)\n", f.df, sc.supervisor.df_sup);
  // Over half of df_sup: with a person's own field beside it, anyone near
  // the station would hold the task suspended.
  EXPECT_GT(f.df, 0.5 * sc.supervisor.df_sup);
}

// A box across the transit between the stations: as a static obstacle it
// deflects the arm (more clearance than the same run blind to it) without
// suspending the task or costing much time.
TEST(Sim, StaticObstacleOnThePathDeflectsTheArm) {
  Scenario sc = load_scenario(scenario_path("no_person"));
  sc.task.cycles = 1;
  sc.duration_s = 32.0;
  const Box box{{0.55, 0.0, 0.24}, Eigen::Matrix3d::Identity(), {0.15, 0.15, 0.24}};
  const RobotModel model = io::load_robot(sc.robot);
  RobotData data(model);
  const auto min_clearance_to_box = [&](const SimResult& r) {
    double best = std::numeric_limits<double>::infinity();
    for (const CycleRecord& c : r.records) {
      forward_kinematics(model, data, c.q);
      for (std::size_t l = 0; l < data.link_segments.size(); ++l)
        best = std::min(
            best, closest_points(data.link_segments[l], box).distance - model.links()[l].radius);
    }
    return best;
  };
  sc.statics.obstacles = {box};
  sc.generator.max_static_obstacles = 1;
  const SimResult with = run_scenario(sc);
  sc.statics.obstacles.clear();
  const SimResult blind = run_scenario(sc);
  const double c_with = min_clearance_to_box(with), c_blind = min_clearance_to_box(blind);
  std::printf("clearance to the box: %.3f m seen, %.3f m blind; cycle %.2f s vs %.2f s\n", c_with,
              c_blind, with.summary.cycle_times_s.at(0), blind.summary.cycle_times_s.at(0));
  EXPECT_TRUE(with.summary.done);
  EXPECT_TRUE(with.summary.suspensions.empty());
  EXPECT_EQ(with.summary.static_contacts, 0);
  EXPECT_GT(c_with, c_blind + 0.01);
}

TEST(Sim, HandGuidingMovesTheToolWhereThePersonPutsIt) {
  Scenario sc = load_scenario(scenario_path("hand_guiding"));
  sc.task.cycles = 1;
  sc.duration_s = 35.0;
  const SimResult r = run_scenario(sc);
  const SimSummary& s = r.summary;
  ASSERT_EQ(s.suspensions.size(), 1u);
  // The timeline: guide from 10 s (hand on the tool at 10.5 s) to 14 s, release at 17 s.
  const auto at = [&](double t) -> const CycleRecord& {
    return r.records[static_cast<std::size_t>(std::lround(t / sc.generator.period_s))];
  };
  const Vec3 before = at(10.0).tool, released = at(17.5).tool;
  const Vec3 target(0.45, 0.45, 1.0);
  std::printf(
      "tool before guiding (%.3f, %.3f, %.3f), after release (%.3f, %.3f, %.3f), "
      "the hand's target (%.2f, %.2f, %.2f)\n",
      before.x(), before.y(), before.z(), released.x(), released.y(), released.z(), target.x(),
      target.y(), target.z());
  EXPECT_GT((released - before).norm(), 0.12);                          // it really moved
  EXPECT_LT((released - target).norm(), (before - target).norm() / 2);  // towards the hand
  // Suspended, it stays where it was let go until the task resumes.
  const double resume = s.suspensions[0].second;
  ASSERT_GT(resume, 18.0);
  EXPECT_LT((at(resume - 0.05).tool - released).norm(), 0.003);
  EXPECT_EQ(at(resume - 0.05).state, SupervisorState::kSuspended);
  EXPECT_GT(s.guided_contact_cycles, 0);
  EXPECT_EQ(s.contacts, 0);
  EXPECT_TRUE(s.done);  // then the task resumed and completed
  EXPECT_EQ(s.limit_violations, 0);
}

// A hand pushes the tool only while it holds it, within the person's reach:
// whenever there is a force, the tool is within kLoseGrip of the person's
// body (the hand); a tool out of reach is never grabbed, and one that slips
// out of the hand is pulled no more.
TEST(Sim, HandPushesOnlyWhileItHoldsTheToolWithinReach) {
  Scenario base = load_scenario(scenario_path("hand_guiding"));
  base.task.cycles = 1;
  base.duration_s = 25.0;
  // The largest distance from the tool to the person's body in a cycle with a
  // hand force, and the last time there was a force.
  const auto run = [](const Scenario& sc, double* worst_gap, double* last_force_t) {
    *worst_gap = 0.0;
    *last_force_t = -1.0;
    return run_scenario(sc, nullptr, nullptr, [&](const CycleView& c) {
      if (c.record.force.norm() == 0.0) return;
      double gap = std::numeric_limits<double>::infinity();
      for (const Obstacle& o : c.truth)
        gap = std::min(gap, closest_points(Segment{c.record.tool, c.record.tool}, o).distance);
      *worst_gap = std::max(*worst_gap, gap);
      *last_force_t = c.record.t;
    });
  };
  const auto walk_to = [](Scenario& sc, double at, const Vec3& point) {
    for (PersonAction& a : sc.people.at(0).motion.timeline)
      if (a.kind == PersonAction::Kind::kWalkTo && a.at_s == at) a.point = point;
  };
  double gap = 0.0, last = 0.0;
  // As shipped: grabbed, pulled, released at 17 s.
  const SimResult held = run(base, &gap, &last);
  EXPECT_EQ(held.summary.missed_grabs, 0);
  EXPECT_EQ(held.summary.lost_grips, 0);
  EXPECT_GT(held.summary.hand_on_tool_cycles, 1000);
  EXPECT_GT(held.summary.max_hand_force_n, 20.0);
  EXPECT_LE(gap, SyntheticPerson::kLoseGrip);
  EXPECT_LT(last, 17.0 + 1e-9);
  // The person stops 1.4 m from the base: the tool is out of reach.
  Scenario far = base;
  walk_to(far, 6.0, Vec3(1.4, 0.0, 0.0));
  const SimResult missed = run(far, &gap, &last);
  EXPECT_EQ(missed.summary.missed_grabs, 1);
  EXPECT_EQ(missed.summary.max_hand_force_n, 0.0);
  EXPECT_EQ(missed.summary.hand_on_tool_cycles, 0);
  EXPECT_EQ(last, -1.0);
  // The person walks off at 12 s, holding on: the tool slips out of the hand.
  Scenario off = base;
  off.people.at(0).motion.timeline.push_back({});
  off.people.at(0).motion.timeline.back().at_s = 12.0;
  off.people.at(0).motion.timeline.back().point = Vec3(2.5, 0.0, 0.0);
  std::stable_sort(off.people.at(0).motion.timeline.begin(), off.people.at(0).motion.timeline.end(),
                   [](const PersonAction& a, const PersonAction& b) { return a.at_s < b.at_s; });
  const SimResult slipped = run(off, &gap, &last);
  EXPECT_EQ(slipped.summary.lost_grips, 1);
  EXPECT_LE(gap, SyntheticPerson::kLoseGrip);
  EXPECT_GT(last, 12.0);
  EXPECT_LT(last, 13.5);  // within a step or two
  EXPECT_EQ(slipped.summary.contacts, 0);
}

// Guided into a fixed wall, the arm makes a protective stop at contact (a
// few millimetres deep, where it went 17 cm into the station before); the
// hand cannot push it further in, and guides it out: clear for
// recovery_hold_s, it is suspended again, and the task resumes and completes.
TEST(Sim, GuidedIntoAFixedObstacleStopsAndIsGuidedOut) {
  Scenario sc = load_scenario(scenario_path("hand_guiding"));
  sc.task.cycles = 1;
  sc.duration_s = 40.0;
  // A wall beside the tool where the hand pulls it (+y), 8 cm away.
  sc.statics.obstacles.push_back(
      Box{Vec3(0.45, 0.43, 0.95), Eigen::Matrix3d::Identity(), Vec3(0.25, 0.10, 0.45)});
  sc.statics.names.push_back("wall");
  sc.generator.max_static_obstacles = 1;
  // The person pulls into it from 10 s, then back out from 13.5 s.
  PersonAction out;
  out.at_s = 13.5;
  out.kind = PersonAction::Kind::kGuide;
  out.point = Vec3(0.45, 0.15, 1.0);
  out.duration_s = 2.0;
  sc.people.at(0).motion.timeline.push_back(out);
  std::stable_sort(sc.people.at(0).motion.timeline.begin(), sc.people.at(0).motion.timeline.end(),
                   [](const PersonAction& a, const PersonAction& b) { return a.at_s < b.at_s; });
  const SimResult r = run_scenario(sc);
  const SimSummary& s = r.summary;
  std::vector<Transition> stops, cleared;
  for (const Transition& t : s.transitions) {
    if (t.reason == TransitionReason::kStaticContact) stops.push_back(t);
    if (t.reason == TransitionReason::kClearOfStatic) cleared.push_back(t);
  }
  ASSERT_EQ(stops.size(), 1u);
  ASSERT_EQ(cleared.size(), 1u);
  EXPECT_EQ(stops[0].from, SupervisorState::kSuspended);
  EXPECT_GT(stops[0].t_s, 10.5);
  EXPECT_LT(stops[0].t_s, 13.5);
  EXPECT_EQ(cleared[0].to, SupervisorState::kSuspended);
  EXPECT_GT(cleared[0].t_s, 13.5 + sc.supervisor.recovery_hold_s);
  // Shallow: the stop comes at contact, and the hand cannot push deeper.
  std::printf("wall: stop at %.2f s, clear at %.2f s, deepest %.4f m, %ld contact cycles\n",
              stops[0].t_s, cleared[0].t_s, s.min_static_clearance_m, s.static_contacts);
  EXPECT_LT(s.min_static_clearance_m, 0.0);
  EXPECT_GT(s.min_static_clearance_m, -0.01);
  for (const CycleRecord& c : r.records) {
    if (c.t > stops[0].t_s + 0.1 && c.t < 13.5) {
      ASSERT_GT(c.static_clearance, -0.01) << c.t;
    }
  }
  EXPECT_TRUE(s.done);  // resumed by the field's rule once the person left
  EXPECT_EQ(s.contacts, 0);
  EXPECT_EQ(s.limit_violations, 0);
}

TEST(Sim, HeadOnWaitsWithoutContact) {
  Scenario sc = load_scenario(scenario_path("head_on"));
  sc.task.cycles = 1;
  sc.duration_s = 32.0;
  const SimResult r = run_scenario(sc);
  const SimSummary& s = r.summary;
  std::printf("head on: %zu suspension(s)", s.suspensions.size());
  for (const auto& [a, b] : s.suspensions) std::printf(" [%.2f, %.2f] s", a, b);
  std::printf(", min clearance %.3f m, task %s at %.1f s\n", s.min_clearance_m,
              s.done ? "done" : "not done", s.cycle_times_s.empty() ? -1.0 : s.cycle_times_s[0]);
  EXPECT_EQ(s.contacts, 0);
  EXPECT_GT(s.min_clearance_m, 0.10);
  ASSERT_GE(s.suspensions.size(), 1u);
  EXPECT_GT(s.suspensions[0].second, 18.0);  // waits while the person stands in the way
  EXPECT_TRUE(s.done);
  EXPECT_EQ(s.limit_violations, 0);
}

// The shared bench (scenarios/shared_bench.yaml, 2 of its 4 cycles): the
// iiwa on a bench, a person working at the bench's front for the whole run.
// SSM's guard keeps every controller that has it clear of the true person,
// and danger_field+ssm finishes before ssm (docs/generator.md, "A shared
// bench": 12 % more throughput on average over six timelines).
TEST(Sim, TheSharedBenchIsSafeAndTheGuardedFieldIsFaster) {
  Scenario sc = load_scenario(scenario_path("shared_bench"));
  sc.task.cycles = 2;
  sc.duration_s = 200.0;
  EXPECT_EQ(sc.floor_z_m, -1.0);
  ASSERT_EQ(sc.people.size(), 1u);
  EXPECT_EQ(sc.people[0].motion.floor_z, -1.0);
  {  // the redundant arm's evasion: alpha x null_space_gain <= 1, refused at load beyond
    std::string text = read_file(scenario_path("shared_bench"));
    text.replace(text.find("  guard_beta: 0.0\n"), 17, "  guard_beta: 0.0\n  null_space_gain: 2\n");
    try {
      (void)parse_scenario(text, scenario_path("shared_bench"));
      ADD_FAILURE() << "null_space_gain 2 with guard_alpha 1 was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("generator.null_space_gain: expected alpha and"),
                std::string::npos)
          << e.what();
    }
  }
  RunOptions opt;
  opt.keep_records = false;
  opt.stop_when_done = true;
  double done_at[2] = {0.0, 0.0};
  int i = 0;
  for (const char* c : {"ssm", "danger_field+ssm"}) {
    const SimSummary s = run_scenario(with_controller(sc, c), opt).summary;
    std::printf(
        "shared bench, %s: done at %.1f s, true least separation %.3f m, %.3f s of "
        "true S < S_p within the assumptions\n",
        c, s.done_at_s, s.true_min_separation_m, s.true_ssm_violation_by_reason_s[2]);
    ASSERT_TRUE(s.done) << c;
    // What SSM's rule cost, by link: every held period whole, the slowed ones in part.
    double slowdown = 0.0;
    ASSERT_EQ(s.ssm_slowdown_by_link_s.size(), 4u);
    for (const auto& [link, seconds] : s.ssm_slowdown_by_link_s) {
      std::printf("  %s %.1f s", link.c_str(), seconds);
      slowdown += seconds;
    }
    std::printf("\n");
    EXPECT_GE(slowdown, s.held_s - 1e-6) << c;
    EXPECT_LE(slowdown, s.held_s + s.moving_s + 1e-6) << c;
    EXPECT_EQ(s.ssm_slowdown_by_link_s[3].first, "wrist");
    EXPECT_GT(s.ssm_slowdown_by_link_s[3].second, 0.5 * slowdown) << c;  // the tool's link
    EXPECT_EQ(s.true_contacts_moving, 0) << c;
    EXPECT_EQ(s.true_ssm_violation_by_reason_s[2], 0.0) << c;  // within_assumptions
    EXPECT_EQ(s.protective_stops, 0) << c;
    EXPECT_EQ(s.static_contacts, 0) << c;
    EXPECT_EQ(s.limit_violations, 0) << c;
    done_at[i++] = s.done_at_s;
  }
  EXPECT_LT(done_at[1], done_at[0]);
}

// Episode 7012 of the shared-bench campaign under danger_field: suspended at
// the pick 6 mm above the bench with a hand 0.33 m away, the brake's uncapped
// step chattered and crept the tool into the bench at 78.5 s (docs/generator.md,
// "Its step is capped"). Capped, it waits at rest above the bench.
TEST(Sim, ASuspendedArmDoesNotCreepIntoTheBench) {
  // The campaign's own case file, as committed with its results.
  Scenario sc = load_scenario(std::string(DANGERFIELD_SOURCE_DIR) +
                              "/docs/campaigns/shared_bench_35/cases/ep007012-danger_field.yaml");
  sc.duration_s = 90.0;
  RunOptions opt;
  opt.keep_records = false;
  const SimSummary s = run_scenario(sc, opt).summary;
  std::printf(
      "episode 7012 to 90 s: %zu suspension(s), max DF %.1f, least static clearance %.4f m\n",
      s.suspensions.size(), s.max_df, s.min_static_clearance_m);
  ASSERT_FALSE(s.suspensions.empty());
  EXPECT_GT(s.max_df, sc.supervisor.df_sup);
  EXPECT_EQ(s.static_contacts, 0);
  EXPECT_EQ(s.protective_stops, 0);
  EXPECT_GT(s.min_static_clearance_m, 0.005);
  EXPECT_EQ(s.contacts, 0);
}

TEST(Sim, SameSeedSameLogDifferentSeedDifferentLog) {
  Scenario sc = load_scenario(scenario_path("head_on"));
  sc.duration_s = 10.0;
  const RobotModel model = io::load_robot(sc.robot);
  const auto dir = std::filesystem::temp_directory_path() / "dangerfield_test_sim_seed";
  std::filesystem::create_directories(dir);
  const auto log = [&](std::uint64_t seed, const char* name) {
    Scenario s = sc;
    s.seed = seed;
    const std::string path = (dir / name).string();
    write_log_csv(path, model, run_scenario(s));
    return read_file(path);
  };
  const std::string a = log(5, "a.csv"), b = log(5, "b.csv"), c = log(6, "c.csv");
  EXPECT_GT(a.size(), 1000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);  // the tracker's noise differs
  std::filesystem::remove_all(dir);
}

// Edits of head_on.yaml, loaded as a scenario.
const testing::ConfigEdits kScenarioEdits{
    scenario_path("head_on"), "dangerfield_bad_scenario.yaml",
    [](const std::string& path) { (void)load_scenario(path); }};

// "position: [x, y, z], rpy_deg: [r, p, y]" of the IRB 140's tool at q (deg).
std::string pose_yaml(const std::vector<double>& q_deg) {
  const RobotModel model = io::load_robot("irb140");
  VecX q(6);
  for (int k = 0; k < 6; ++k) q[k] = q_deg[static_cast<std::size_t>(k)] * M_PI / 180.0;
  RobotData data(model);
  forward_kinematics(model, data, q);
  const Eigen::Isometry3d t = tool_pose(model, data);
  const Vec3 ypr = t.linear().eulerAngles(2, 1, 0) * 180.0 / M_PI;  // R = Rz Ry Rx
  char buf[256];
  std::snprintf(buf, sizeof buf, "position: [%.12f, %.12f, %.12f], rpy_deg: [%.12f, %.12f, %.12f]",
                t.translation().x(), t.translation().y(), t.translation().z(), ypr[2], ypr[1],
                ypr[0]);
  return buf;
}

// A waypoint taught as a pose becomes the joint goal of the branch of the
// waypoint before it (or the one it names), keeping whole turns closest to it.
TEST(Sim, PoseWaypointsBecomeJointGoalsInTheBranchBeforeThem) {
  const std::string text = read_file(scenario_path("head_on"));
  const std::string taught = "{name: above_place, q_deg: [70, 20, -10, 0, 70, 0]";
  ASSERT_NE(text.find(taught), std::string::npos);
  const auto load_with = [&](const std::string& waypoint) {
    std::string t = text;
    t.replace(t.find(taught), taught.size(), waypoint);
    const std::string path = scenario_path(".pose_waypoints");
    std::ofstream(path) << t;
    const Scenario sc = load_scenario(path);
    std::filesystem::remove(path);
    return sc;
  };
  const RobotModel model = io::load_robot("irb140");
  const std::string pose = pose_yaml({70, 20, -10, 0, 70, 0});
  // Inherited: the taught configuration again.
  const Scenario same = load_with("{name: above_place, " + pose);
  const Waypoint& w = same.task.waypoints[1];
  ASSERT_TRUE(w.by_joints());
  const VecX q_deg = w.q * 180.0 / M_PI;
  const Eigen::Matrix<double, 6, 1> expected(70, 20, -10, 0, 70, 0);
  EXPECT_LT((q_deg - VecX(expected)).cwiseAbs().maxCoeff(), 1e-6) << q_deg.transpose();
  EXPECT_EQ(describe(model, branch_of(model, w.q)), "shoulder front, elbow up, wrist noflip");
  // Named: the flipped wrist, the same pose.
  const Scenario flipped = load_with("{name: above_place, branch: {wrist: flip}, " + pose);
  const Waypoint& f = flipped.task.waypoints[1];
  EXPECT_EQ(describe(model, branch_of(model, f.q)), "shoulder front, elbow up, wrist flip");
  RobotData data(model);
  forward_kinematics(model, data, f.q);
  EXPECT_LT((tool_pose(model, data).translation() - w.pose.translation()).norm(), 1e-9);
  // Kept Cartesian on request.
  const Scenario cartesian = load_with("{name: above_place, attraction: cartesian, " + pose);
  EXPECT_FALSE(cartesian.task.waypoints[1].by_joints());
  // And its run reaches every waypoint.
  Scenario sc = same;
  sc.people.clear();
  const SimResult r = run_scenario(sc);
  EXPECT_TRUE(r.summary.done);
  EXPECT_EQ(r.summary.stalls, 0);
}

// A joint goal inside generator.position_margin of a limit is an error at its
// line: the references keep clear of that band, so it could not be reached.
TEST(Sim, JointGoalsKeepClearOfThePositionMargin) {
  std::string t = read_file(scenario_path("head_on"));
  t.replace(t.find("  beta: 10.0"), 11, "  beta: 10.0\n  position_margin: 0.1");
  const std::string first = "{name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0]";
  t.replace(t.find(first), first.size(), "{name: above_pick, q_deg: [-60, 20, -10, 0, 113, 0]");
  const std::string path = scenario_path(".margin");
  std::ofstream(path) << t;
  std::string message;
  try {
    (void)load_scenario(path);
  } catch (const io::ConfigError& e) {
    message = e.what();
  }
  std::filesystem::remove(path);
  EXPECT_NE(message.find(":27: task.waypoints[0].q_deg: expected joint 5 (joint_5) at least "
                         "5.729577951 deg (generator.position_margin) inside its limits, got 113 "
                         "deg"),
            std::string::npos)
      << message;
}

// A Cartesian goal that stalls on joint 1's limit: the summary says so.
TEST(Sim, AStallIsReportedInTheSummary) {
  const std::string text = read_file(scenario_path("head_on"));
  std::string t = text;
  const std::string start = "start_q_deg: [-60, 20, -10, 0, 70, 0]";
  ASSERT_NE(t.find(start), std::string::npos);
  t.replace(t.find(start), start.size(), "start_q_deg: [170, 20, -10, 0, 70, 0]");
  const std::string first = "{name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0]";
  t.replace(t.find(first), first.size(),
            "{name: above_pick, attraction: cartesian, " + pose_yaml({-170, 20, -10, 0, 70, 0}));
  const std::string path = scenario_path(".stall");
  std::ofstream(path) << t;
  Scenario sc = load_scenario(path);
  std::filesystem::remove(path);
  sc.people.clear();
  sc.duration_s = 15.0;
  const SimResult r = run_scenario(sc);
  EXPECT_FALSE(r.summary.done);
  EXPECT_EQ(r.summary.stalls, 1);
  EXPECT_NE(r.summary.goal_not_reached.find("joint_1 at its upper limit"), std::string::npos)
      << r.summary.goal_not_reached;
  EXPECT_GT(r.summary.goal_not_reached_at_s, 3.0);
}

TEST(Sim, ScenarioErrorsNameFileLineAndKey) {
  EXPECT_EQ(kScenarioEdits.error_of("seed: 5", "seed: 5"), "no error");
  const auto expect = [](const std::string& from, const std::string& to, const std::string& what) {
    kScenarioEdits.expect(from, to, what);
  };
  expect("seed: 5", "seed: 5\nspeed_up: 2", ":7: speed_up: unknown key");
  expect("duration_s: 35", "duration_s: long", ":5: duration_s: expected a number");
  expect("duration_s: 35\n", "", "duration_s: required key is missing");
  expect("  df_sup: 42.0\n", "", "supervisor.df_sup: required key is missing");
  expect("  df_inf: 30.0", "  df_inf: 42.0",
         "supervisor.df_sup: expected a finite value > df_inf = 42");
  expect("dwell_s: 1.0}", "dwell_s: -1}",
         "task.waypoints[0].dwell_s: expected a finite value >= 0");
  expect("{name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0]",
         "{name: above_pick, q_deg: [-60, 20, -10, 0, 70]",
         ":26: task.waypoints[0].q_deg: expected a list of 6 numbers");
  expect("{at: 4, walk_to: [0.75, 0.05]", "{at: 4, reach: [0, 0, 1], walk_to: [0.75, 0.05]",
         "person.timeline[0]: expected exactly one action");
  expect("{at: 18, walk_to", "{at: 2, walk_to",
         "person.timeline[1].at: expected a time (s) not before");
  expect("dropout: 0.02", "dropout: 2", "person.tracker.dropout: expected a probability in [0, 1]");
  expect("robot: irb140", "robot: irb999", "robot:");
  expect("start_q_deg: [-60, 20, -10, 0, 70, 0]", "start_q_deg: [-60, 200, -10, 0, 70, 0]",
         "start_q_deg: joint 2 is outside its limits");
  expect("  beta: 10.0", "  beta: ten", "generator.beta: expected a number");
  expect("  df_inf: 30.0", "  df_inf: 30.0\n  stall_time_s: 0",
         "supervisor.stall_time_s: expected a value > 0 (s; inf for never), got 0");
  expect("  beta: 10.0", "  beta: 10.0\n  joint_damping_ratio: 0.5",
         "generator.joint_damping_ratio: expected a finite value >= 0.75, got 0.5");
  // Pose waypoints: a branch the robot names, reachable in it.
  const std::string pose = "position: [0.5, 0.2, 0.6], rpy_deg: [0, 180, 0]";
  expect("{name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0]",
         "{name: above_pick, branch: {wrist: sideways}, " + pose,
         "task.waypoints[0].branch.wrist: expected noflip or flip, got 'sideways'");
  expect("{name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0]",
         "{name: above_pick, branch: {knee: up}, " + pose,
         "task.waypoints[0].branch.knee: unknown key");
  expect("{name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0]",
         "{name: above_pick, tolerance_deg: 0, q_deg: [-60, 20, -10, 0, 70, 0]",
         ":26: task.waypoints[0].tolerance_deg: expected a finite value > 0");
  expect("{name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0]",
         "{name: above_pick, attraction: magnetic, " + pose,
         "task.waypoints[0].attraction: expected joint or cartesian");
  // Right above the base, pointing up: reachable only with the shoulder on
  // its singularity (the wrist centre on axis 1), in neither named side.
  expect("{name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0]",
         "{name: above_pick, position: [0.0, 0.0, 1.05], rpy_deg: [0, 0, 0]",
         "task.waypoints[0].position: expected a pose reachable in the branch shoulder front, "
         "elbow up, wrist noflip within the joint limits; it is reachable only in: shoulder "
         "(either: singular)");
  // Within the chain's length but beyond the joint limits (under the base, inside the
  // column): no configuration reaches it, so a Cartesian goal could only stall.
  expect("{name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0]",
         "{name: above_pick, attraction: cartesian, position: [0, 0, -0.6], rpy_deg: [0, 0, 0]",
         "task.waypoints[0].position: expected a pose the robot reaches within its joint limits");
  expect("  beta: 10.0", "  beta: 10.0\n  k_d: -1",
         ":13: generator.k_d: expected a finite value > 0 (K_D positive definite), got -1");
  // The cell's static obstacles.
  const auto cell = [](const std::string& list) { return "seed: 5\nstatic_obstacles:\n" + list; };
  const std::string box = "  - {name: t, type: box, center: [1, 0, 0], size: [1, 1, 1]}\n";
  expect("seed: 5", cell("  - {name: t, type: cone, size: [1, 1, 1]}"),
         ":8: static_obstacles[0].type: unknown obstacle type 'cone'; expected point, segment, "
         "triangle, sphere, capsule, box or mesh");
  expect("seed: 5", cell("  - {name: t, type: box, center: [1, 0, 0], size: [1, -1, 1]}"),
         "static_obstacles[0].size: expected edge lengths >= 0 (m)");
  expect("seed: 5", cell("  - {name: t, type: box, size: [1, 1, 1]}"),
         "static_obstacles[0].center: required key is missing");
  expect("seed: 5", cell(box + box), ":9: static_obstacles[1].name: expected a name not used");
  expect("seed: 5", cell("  - {name: t, type: box, center: [1, 0, 0], size: [1, 1, 1], c: 1}"),
         "static_obstacles[0].c: unknown key");
  expect("seed: 5", cell("  - {name: m, type: mesh, file: /nonexistent/machine.stl}"),
         "static_obstacles[0].file: /nonexistent/machine.stl: no such mesh file");
  expect("seed: 5",
         cell("  - {name: m, type: mesh, file: " + std::string(DANGERFIELD_SOURCE_DIR) +
              "/scenarios/cell/machine.obj, scale: 0}"),
         "static_obstacles[0].scale: expected a scale > 0 (0.001 for a file in mm)");
  expect("seed: 5", "seed: 5\nstatic_obstacles: /nonexistent/cell.yaml",
         "static_obstacles: expected a list of obstacles or a YAML file with one");
}

// Hostile and mistaken values: every one refused at load, never a crash, a
// hang, a silent default or an allocation that fails.
// Its own copy of the file: ctest runs the tests in parallel.
const testing::ConfigEdits kRangeEdits{scenario_path("head_on"),
                                       "dangerfield_bad_scenario_ranges.yaml",
                                       [](const std::string& path) { (void)load_scenario(path); }};

// yaml-cpp 0.7's LoadAll loops for ever, allocating, on a stray ","
// (jbeder/yaml-cpp#1040; found by fuzz_config): the readers stop and say where.
TEST(Sim, StrayCommaIsASyntaxErrorNotAnEndlessLoop) {
  const std::string file = scenario_path("stray_comma");
  for (const std::string text : {",", "\n,\n", ", , ,", "# comment\n  ,"}) {
    for (const bool cell : {false, true}) {
      try {
        if (cell)
          (void)cell::parse_cell_config(text, file);
        else
          (void)parse_scenario(text, file);
        ADD_FAILURE() << "accepted " << text;
      } catch (const io::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("YAML syntax: cannot parse from ',"),
                  std::string::npos)
            << e.what();
      }
    }
  }
  // Two real documents are still "a second YAML document", on its line.
  try {
    (void)parse_scenario("robot: irb140\n---\nrobot: irb140\n", file);
    ADD_FAILURE() << "accepted";
  } catch (const io::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(":2: a second YAML document"), std::string::npos)
        << e.what();
  }
}

TEST(Sim, ScenarioValuesOutsideTheirRangesAreErrors) {
  const auto expect = [](const std::string& from, const std::string& to, const std::string& what) {
    kRangeEdits.expect(from, to, what);
  };
  // Strictness: duplicate keys, a second document.
  expect("seed: 5", "seed: 5\nseed: 6", ":7: seed: duplicate key (first at line 6)");
  expect("  beta: 10.0", "  beta: 10.0\n  beta: 1e9",
         ":13: generator.beta: duplicate key (first at line 12)");
  expect("seed: 5", "seed: 5\n---\nseed: 6", "a second YAML document");
  // The task's size: 10 000 waypoints, 1 000 of them poses (each solved at load).
  {
    const std::string first =
        "    - {name: above_pick, q_deg: [-60, 20, -10, 0, 70, 0], dwell_s: 1.0}\n";
    std::string many;
    for (int i = 0; i < 10000; ++i) many += "    - {q_deg: [-60, 20, -10, 0, 70, 0]}\n";
    expect(first, many, "task.waypoints: at most 10000 waypoints, got 10001");
    std::string poses;
    for (int i = 0; i < 1001; ++i)
      poses += "    - {position: [0.3, -0.5, 0.6], rpy_deg: [0, 180, 0]}\n";
    expect(first, poses,
           ":1026: task.waypoints[1000].position: at most 1000 waypoints given as a pose");
  }
  // Aliases of aliases ("billion laughs": 9^9 nodes from 400 bytes) are
  // refused after 2^22 nodes, not walked for ever.
  {
    std::string laughs = "x0: &x0 [1, 1, 1, 1, 1, 1, 1, 1, 1]\n";
    for (int i = 1; i < 9; ++i) {
      // Appends only: GCC 12 at -O3 warns falsely (-Wrestrict) on chains of operator+.
      laughs.append("x").append(std::to_string(i)).append(": &x").append(std::to_string(i));
      laughs.append(" [");
      for (int k = 0; k < 9; ++k) laughs.append(k ? ", *x" : "*x").append(std::to_string(i - 1));
      laughs += "]\n";
    }
    expect("seed: 5", "seed: 5\n" + laughs,
           "more than 4194304 nodes once aliases are expanded; expected a smaller file");
  }
  // An alias inside its own anchor's node is a cycle (found by fuzzing: the
  // key check walked it 64 levels deep, 9 ways at each, out of memory).
  expect("seed: 5", "seed: 5\nx0: &x0 [1, *x0]", ":7: an alias inside the node its anchor names");
  expect("seed: 5", "seed: 5\nx0: &x0 {a: 1, b: [2, {c: *x0}]}",
         ":7: an alias inside the node its anchor names");
  expect("seed: 5", "seed: 5\nx0: &x0 [1]\nx1: [*x0, *x0]\nx2: &x2 [*x0]\nx3: *x2",
         ":7: x0: unknown key");
  // Ranges of the numbers that size the run (a 28-hour soak is a valid run).
  for (const char* d : {"1e7", "1e9", "1e300"})
    expect("duration_s: 35", std::string("duration_s: ") + d,
           ":5: duration_s: expected a value in [0.001, 1000000] s");
  expect("period_s: 0.004", "period_s: 1e-9", ":7: period_s: expected a value in [0.0005, 0.05] s");
  expect("period_s: 0.004", "period_s: 10", "period_s: expected a value in [0.0005, 0.05] s");
  expect("rate_hz: 30", "rate_hz: 1e9", "person.tracker.rate_hz: expected a value in [1, 1000] Hz");
  expect("start_q_deg", "arm: {delay_s: 1e9}\nstart_q_deg",
         "arm.delay_s: expected a value in [0, 1] s");
  expect("start_q_deg", "arm: {natural_frequency_hz: 1e9}\nstart_q_deg",
         "arm.natural_frequency_hz: expected a value in [0.1, 50] Hz");
  expect("start_q_deg", "floor_z_m: -6\nstart_q_deg",
         "floor_z_m: expected a value in [-5, 1] m (the floor's height in the base frame)");
  expect("start: [3.0, 0.5]", "start: [1e300, 0.5]",
         "person.start: expected a point within 100 m of the base");
  // Waypoints nobody can reach, or outside the joint limits (never wrapped).
  expect("{name: above_place, q_deg: [70, 20, -10, 0, 70, 0]",
         "{name: above_place, position: [5, 5, 5]",
         "task.waypoints[1].position: out of the robot's reach");
  expect("{name: above_place, q_deg: [70, 20, -10, 0, 70, 0]",
         "{name: above_place, q_deg: [-300, 20, -10, 0, 70, 0]",
         "task.waypoints[1].q_deg: joint 1 is outside its limits");
  // A tracker whose data is never fresh for the supervisor.
  expect("latency_s: 0.05", "latency_s: 0.25",
         "person: the tracker's data is never fresh: person.tracker.latency_s + 1 / rate_hz");
  expect("rate_hz: 30", "rate_hz: 4",
         "leave max_obstacle_age_s out (it then follows the tracker), raise it");
  // Names for figures, quoted short.
  expect("name: head_on", "name: " + std::string(300, 'x'),
         "name: expected 1 to 200 printable characters, got 'xxxx");
  const std::string e = kRangeEdits.error_of("name: head_on", "name: " + std::string(20000, 'y'));
  EXPECT_LT(e.size(), 500u) << e.size();
  // A static obstacles file that names itself (or any other file).
  const std::string self = std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/.self_cell.yaml";
  std::ofstream(self) << "static_obstacles: .self_cell.yaml\n";
  const std::string loop =
      kRangeEdits.error_of("seed: 5", "seed: 5\nstatic_obstacles: .self_cell.yaml");
  EXPECT_NE(loop.find(".self_cell.yaml:1: static_obstacles: a static obstacles file must hold the "
                      "list itself"),
            std::string::npos)
      << loop;
  std::filesystem::remove(self);
}

// The summary has every documented key; joints.png draws the limits from it.
TEST(Sim, SummaryHasTheGuidedCyclesAndTheJointLimits) {
  const Scenario sc = load_scenario(short_path("machine_tending_short"));
  Scenario shorter = sc;
  shorter.duration_s = 1.0;
  const RobotModel model = io::load_robot(sc.robot);
  const SimResult r = run_scenario(shorter);
  const auto path = std::filesystem::temp_directory_path() / "dangerfield_summary_keys.json";
  write_summary_json(path.string(), model, shorter, r);
  const auto doc = nlohmann::json::parse(read_file(path.string()));
  for (const char* key : {"guided_contact_cycles", "hand_on_tool_cycles", "joint_limits"})
    EXPECT_TRUE(doc.contains(key)) << key;
  ASSERT_EQ(doc["joint_limits"].size(), 6u);
  EXPECT_DOUBLE_EQ(doc["joint_limits"][0]["upper"].get<double>(), model.joints()[0].limits.upper);
  std::filesystem::remove(path);
}

TEST(Sim, CommandWritesTheLogTheSummaryAndTheFigures) {
  const auto dir = std::filesystem::temp_directory_path() / "dangerfield_test_sim_cli";
  std::filesystem::remove_all(dir);
  const auto r = testing::run_cli("sim " + short_path("machine_tending_short") + " --out " +
                                  dir.string() + " --no-replay");  // the replay has its own tests
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("cycles completed             3 of 3"), std::string::npos) << r.out;
  for (const char* f : {"log.csv", "summary.json"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  // Figures need matplotlib; without it the command says so and still succeeds.
  if (r.err.find("figures skipped") == std::string::npos) {
    for (const char* f :
         {"danger_field.png", "clearance.png", "separation.png", "joints.png", "speed.png"}) {
      EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
    }
  }
  const std::string header = read_file((dir / "log.csv").string()).substr(0, 200);
  EXPECT_EQ(header.rfind("t,state,gamma,cycle,waypoint,q1,", 0), 0u) << header;
  std::filesystem::remove_all(dir);
  const auto bad = testing::run_cli("sim /nonexistent.yaml");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("/nonexistent.yaml"), std::string::npos) << bad.err;
}

// A replay scenario (head_on_replay's cell and task) over a recording made
// here: `frames(t)` gives the line of the frame at t, or "" for none.
Scenario replay_of(const std::string& name, double duration_s,
                   const std::function<std::string(double, int)>& frame) {
  const auto dir = std::filesystem::temp_directory_path() / ("dangerfield_replay_" + name);
  std::filesystem::create_directories(dir);
  {
    std::ofstream rec(dir / "person.jsonl");
    for (int k = 0; k < static_cast<int>(duration_s * 30.0); ++k) {
      const std::string line = frame(k / 30.0, k);
      if (!line.empty()) rec << line << "\n";
    }
  }
  std::string yaml = read_file(scenario_path("head_on_replay"));
  const std::string from = "replay: recordings/head_on_person.jsonl";
  yaml.replace(yaml.find(from), from.size(), "replay: person.jsonl");
  std::ofstream(dir / "scenario.yaml") << yaml;
  Scenario sc = load_scenario((dir / "scenario.yaml").string());
  sc.duration_s = duration_s;
  return sc;
}

// "Nobody in view" frames are an empty cell, as in `run`: fresh, no obstacles,
// no protective stop.
TEST(Replay, NobodyInViewFramesAreAnEmptyCellNotAnUnknownPerson) {
  const Scenario sc = replay_of("nobody", 4.0, [](double t, int k) {
    char line[128];
    std::snprintf(line, sizeof line,
                  R"({"t":%.4f,"frame":%d,"person":-1,"layout":"nite15","joints":{}})", t, k);
    return std::string(line);
  });
  const SimResult r = run_scenario(sc);
  EXPECT_EQ(r.summary.protective_stops, 0);
  EXPECT_EQ(r.summary.max_df, 0.0);
  EXPECT_FALSE(std::isfinite(r.summary.min_clearance_m));
  EXPECT_GT(r.records.back().tool_speed + r.summary.cycles_completed, 0.0);  // the task ran
}

// Before the tracker's first frame the person is unknown: a protective stop,
// and no placeholder obstacles in the field, the clearance or the summary.
TEST(Replay, BeforeTheFirstFrameNoPlaceholderObstaclesAreUsed) {
  const std::string far =
      read_file(std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/recordings/head_on_person.jsonl")
          .substr(0, 10000);
  const std::string first = far.substr(0, far.find('\n'));  // a person 3 m away
  const Scenario sc = replay_of("late", 3.0, [&](double t, int k) {
    if (t < 1.5) return std::string();
    std::string line = first;
    const auto comma = line.find(',');
    char head[64];
    std::snprintf(head, sizeof head, R"({"t":%.4f,"frame":%d)", t, k);
    return std::string(head) + line.substr(line.find(',', comma + 1));
  });
  const SimResult r = run_scenario(sc);
  for (const CycleRecord& c : r.records) {
    if (c.t >= 1.5) break;
    EXPECT_EQ(c.df, 0.0) << c.t;
    EXPECT_FALSE(std::isfinite(c.tracked_clearance)) << c.t;
  }
  EXPECT_LT(r.summary.max_df,
            20.0);  // the person 3 m away (8); the placeholders at the base gave 103
  EXPECT_GE(r.summary.protective_stops, 1);
}

std::vector<std::uint8_t> from_base64(const std::string& text) {
  const std::string abc = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<std::uint8_t> out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (const char c : text) {
    if (c == '=') break;
    acc = (acc << 6) | static_cast<std::uint32_t>(abc.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>(acc >> bits));
    }
  }
  return out;
}

// The person as a sampled surface cloud reaches the generator and the
// supervisor: the arm keeps clear, the field sees the person.
TEST(Sim, PersonAsASurfaceCloudIsKeptClearOf) {
  Scenario sc = load_scenario(short_path("machine_tending_short"));
  sc.surface_cloud_m = 0.05;  // coarse: the sanitizer build runs this too
  const SimResult r = run_scenario(sc);
  const SimSummary& s = r.summary;
  std::printf("surface cloud: max DF %.1f, min clearance %.3f m, %d cycles, %d stops\n", s.max_df,
              s.min_clearance_m, s.cycles_completed, s.protective_stops);
  EXPECT_EQ(s.contacts, 0);
  EXPECT_EQ(s.protective_stops, 0);  // never too many points, never invalid
  EXPECT_EQ(s.cycles_completed, 3);
  EXPECT_GT(s.min_clearance_m, 0.1);  // legs included: the pick-up is low
  sc.people.clear();                  // the same cell without anybody
  EXPECT_GT(s.max_df, run_scenario(sc).summary.max_df + 5.0);
}

// The data of a replay page written from a minimal template (files named
// by `tag`, removed after).
nlohmann::json replay_page_data(const ReplayRecorder& replay, const SimSummary& summary,
                                const std::string& tag) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string tmpl = (dir / ("dangerfield_test_template_" + tag + ".html")).string();
  const std::string page = (dir / ("dangerfield_test_replay_" + tag + ".html")).string();
  std::ofstream(tmpl) << "<html><script>/*@@REPLAY_DATA@@*/</script></html>";
  replay.write_html(page, tmpl, summary);
  const std::string html = read_file(page);
  std::filesystem::remove(tmpl);
  std::filesystem::remove(page);
  const std::string prefix = "<html><script>window.DANGERFIELD_REPLAY = ";
  EXPECT_EQ(html.rfind(prefix, 0), 0u);
  return nlohmann::json::parse(
      html.substr(prefix.size(), html.rfind(";</script>") - prefix.size()));
}

// The replay's data, decoded here independently of the viewer, against the run.
TEST(Replay, PageHoldsTheRunDecimatedAndItsArraysDecodeToTheArmsPose) {
  Scenario sc = load_scenario(short_path("machine_tending_short"));
  sc.duration_s = 30.0;  // through the first suspension, [19.3, 26.4] s
  const RobotModel model = io::load_robot(sc.robot);
  ReplayParams coarse;  // few slices: the sanitizer build runs this too
  coarse.slice_dt_s = 2.0;
  coarse.slice_nx = coarse.slice_ny = 12;
  ReplayRecorder replay(model, sc, coarse);
  const SimResult result =
      run_scenario(sc, nullptr, nullptr, [&](const CycleView& c) { replay.observe(c); });
  const auto dir = std::filesystem::temp_directory_path();
  const std::string tmpl = (dir / "dangerfield_test_template.html").string();
  const std::string page = (dir / "dangerfield_test_replay.html").string();
  std::ofstream(tmpl) << "<html><script>/*@@REPLAY_DATA@@*/</script></html>";
  replay.write_html(page, tmpl, result.summary);
  const std::string html = read_file(page);
  const std::string prefix = "<html><script>window.DANGERFIELD_REPLAY = ";
  ASSERT_EQ(html.rfind(prefix, 0), 0u);
  const std::string body = html.substr(prefix.size(), html.rfind(";</script>") - prefix.size());
  const auto j = nlohmann::json::parse(body);
  const long frames = j["frames"];
  EXPECT_NEAR(static_cast<double>(frames), sc.duration_s / 0.04, 2.0);
  const int L = static_cast<int>(model.links().size());
  const auto raw = [&](const char* name) {
    return from_base64(j["arrays"][name]["data"].get<std::string>());
  };
  const auto t_bytes = raw("t");
  const auto link_bytes = raw("links_mm");
  ASSERT_EQ(t_bytes.size(), static_cast<std::size_t>(frames) * 4);
  ASSERT_EQ(link_bytes.size(), static_cast<std::size_t>(frames * L * 6) * 2);
  EXPECT_EQ(raw("share").size(), static_cast<std::size_t>(frames * L));
  EXPECT_EQ(raw("person_mm").size(), static_cast<std::size_t>(frames * 60) * 2);  // 20 points
  EXPECT_EQ(raw("slices").size(),
            static_cast<std::size_t>(j["slice"]["count"].get<long>() * 12 * 12));
  EXPECT_EQ(j["slice"]["count"], 15);
  // Frame k's links are the arm's at that time, to the millimetre.
  RobotData data(model);
  for (const long k : {0L, frames / 3, frames - 1}) {
    float t = 0.0f;
    std::memcpy(&t, &t_bytes[static_cast<std::size_t>(k) * 4], 4);
    const auto& rec = result.records[static_cast<std::size_t>(std::lround(t / 0.004))];
    ASSERT_NEAR(rec.t, t, 1e-4);
    forward_kinematics(model, data, rec.q);
    for (int l = 0; l < L; ++l)
      for (int e = 0; e < 6; ++e) {
        std::int16_t v = 0;
        std::memcpy(&v, &link_bytes[static_cast<std::size_t>(((k * L + l) * 6 + e) * 2)], 2);
        const Segment& s = data.link_segments[static_cast<std::size_t>(l)];
        const double want = e < 3 ? s.a[e] : s.b[e - 3];
        EXPECT_NEAR(v / 1000.0, want, 0.0006) << "frame " << k << " link " << l;
      }
  }
  // The cell: every static triangle, to the millimetre (the station's first).
  EXPECT_EQ(j["cell"]["names"].size(), 3u);
  const auto cell_bytes = raw("cell_mm");
  ASSERT_EQ(j["cell"]["triangles"].get<std::size_t>(), 132u);
  ASSERT_EQ(cell_bytes.size(), 132u * 9 * 2);
  const auto station = box_triangles(std::get<Box>(sc.statics.obstacles.at(0)));
  for (std::size_t v = 0; v < 36; ++v) {
    std::int16_t mm = 0;
    std::memcpy(&mm, &cell_bytes[v * 2], 2);
    const Triangle& tri = station[v / 9];
    const Vec3& corner = (v % 9) < 3 ? tri.a : (v % 9) < 6 ? tri.b : tri.c;
    EXPECT_NEAR(mm / 1000.0, corner[static_cast<int>(v % 3)], 0.0006) << v;
  }
  // The suspensions are the bands.
  int suspended = 0;
  for (const auto& b : j["bands"]) suspended += b["kind"] == "SUSPENDED";
  EXPECT_EQ(suspended, static_cast<int>(result.summary.suspensions.size()));
  EXPECT_GT(suspended, 0);
  // A missing template is named.
  try {
    replay.write_html(page, "/nonexistent/template.html", result.summary);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/template.html"), std::string::npos);
  }
  std::filesystem::remove(tmpl);
  std::filesystem::remove(page);
}

// Past max_frames (max_slices) the replay drops every other frame (slice) and
// doubles the interval: the page keeps the whole run, evenly spaced, at a
// lower rate, and each kept frame is still the arm's pose at its time.
TEST(Replay, LongRunIsKeptWholeAtALowerRate) {
  Scenario sc = load_scenario(short_path("machine_tending_short"));
  sc.duration_s = 30.0;
  const RobotModel model = io::load_robot(sc.robot);
  ReplayParams small;
  small.max_frames = 100;  // full at 4 s, 8 s and 16 s: 0.04 s -> 0.32 s apart
  small.max_slices = 4;    // full at 8 s and 16 s: 2 s -> 8 s apart
  small.slice_dt_s = 2.0;
  small.slice_nx = small.slice_ny = 4;
  ReplayRecorder replay(model, sc, small);
  const SimResult result =
      run_scenario(sc, nullptr, nullptr, [&](const CycleView& c) { replay.observe(c); });
  EXPECT_DOUBLE_EQ(replay.frame_dt_s(), 0.32);
  EXPECT_EQ(replay.frames(), 94u);  // 0, 0.32, ..., 29.76 s
  EXPECT_DOUBLE_EQ(replay.slice_dt_s(), 8.0);
  EXPECT_EQ(replay.slices(), 4u);  // 0, 8, 16, 24 s
  const auto j = replay_page_data(replay, result.summary, "long");
  EXPECT_EQ(j["frames"], 94);
  EXPECT_DOUBLE_EQ(j["slice"]["dt"].get<double>(), 8.0);
  const auto t_bytes = from_base64(j["arrays"]["t"]["data"].get<std::string>());
  const auto link_bytes = from_base64(j["arrays"]["links_mm"]["data"].get<std::string>());
  ASSERT_EQ(t_bytes.size(), 94u * 4);
  EXPECT_EQ(from_base64(j["arrays"]["slices"]["data"].get<std::string>()).size(), 4u * 16);
  const int L = static_cast<int>(model.links().size());
  RobotData data(model);
  for (std::size_t k = 0; k < 94; ++k) {
    float t = 0.0f;
    std::memcpy(&t, &t_bytes[k * 4], 4);
    ASSERT_NEAR(t, 0.32 * static_cast<double>(k), 1e-4) << k;
    const auto& rec = result.records[static_cast<std::size_t>(std::lround(t / 0.004))];
    forward_kinematics(model, data, rec.q);
    std::int16_t v = 0;  // the tool end of the last link
    std::memcpy(&v, &link_bytes[((k * L + (L - 1)) * 6 + 3) * 2], 2);
    EXPECT_NEAR(v / 1000.0, data.link_segments.back().b.x(), 0.0006) << k;
  }
  EXPECT_THROW(ReplayRecorder(model, sc,
                              [] {
                                ReplayParams odd;
                                odd.max_frames = 99;
                                return odd;
                              }()),
               std::invalid_argument);
}

// A memory line of /proc/self/status in MB: "VmRSS" now, "VmHWM" the peak
// since the last reset_peak_rss().
double status_mb(const std::string& key) {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind(key + ":", 0) == 0) return std::stod(line.substr(key.size() + 1)) / 1024.0;
  return -1.0;
}
double peak_rss_mb() { return status_mb("VmHWM"); }
double rss_mb() { return status_mb("VmRSS"); }
bool reset_peak_rss() { return static_cast<bool>(std::ofstream("/proc/self/clear_refs") << "5"); }

// A run of 10^6 cycles (4000 s) streams its log and keeps its summary and
// replay in bounded memory: kept in memory, the records alone would take
// 4.2 GB. The peak is measured around the run, as `dangerfield sim` does it
// (streamed log.csv, the replay recorder, no records kept).
TEST(Sim, MillionCycleRunStreamsItsLogInBoundedMemory) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "the sanitizer's allocator keeps freed memory: RSS is not the run's";
#endif
  Scenario sc = load_scenario(scenario_path("no_person"));
  sc.duration_s = 4000.0;
  sc.task.cycles = 1000;  // keep the arm moving all along
  const RobotModel model = io::load_robot(sc.robot);
  const auto log_path = std::filesystem::temp_directory_path() / "dangerfield_million_log.csv";
  ReplayParams coarse;  // a coarse slice: the field at 2304 points 4 times a second is most
  coarse.slice_nx = coarse.slice_ny = 12;  // of the run's time, not of its memory
  ReplayRecorder replay(model, sc, coarse);
  LogWriter log(log_path.string(), model);
  long logged = 0;
  RunOptions run;
  run.keep_records = false;
  run.on_cycle = [&](const CycleView& c) {
    if (logged++ % 100 == 0) log.write(c.record);  // `--log-every 100`: 35 MB, not 3.5 GB
    replay.observe(c);
  };
  const double before = rss_mb();
  ASSERT_TRUE(reset_peak_rss()) << "/proc/self/clear_refs cannot be written";
  const SimResult r = run_scenario(sc, run);
  log.close();
  const double grew = peak_rss_mb() - before;
  std::printf("10^6 cycles: RSS %.1f MB before, peak %.1f MB (+%.1f MB); %ld log rows\n", before,
              peak_rss_mb(), grew, log.rows());
  EXPECT_TRUE(r.records.empty());
  EXPECT_EQ(logged, 1000000);
  EXPECT_EQ(log.rows(), 10000);
  EXPECT_LT(grew, 64.0);  // the replay's cap (about 20 MB) and the summary
  EXPECT_LE(replay.frames(), ReplayParams{}.max_frames);
  EXPECT_DOUBLE_EQ(replay.frame_dt_s(), 0.08);
  // The summary over all of it, in bounded lists with exact totals.
  EXPECT_GT(r.summary.cycles_completed, 100);
  EXPECT_EQ(static_cast<int>(r.summary.cycle_times_s.size()), r.summary.cycles_completed);
  EXPECT_LT(r.summary.cycle_time_mean_s, 4000.0 / r.summary.cycles_completed);
  EXPECT_GT(r.summary.cycle_time_mean_s * (r.summary.cycles_completed + 1), 4000.0);
  EXPECT_LE(r.summary.compute_median_us, r.summary.compute_p99_us);
  EXPECT_LE(r.summary.compute_p99_us, r.summary.compute_max_us);
  EXPECT_EQ(r.summary.contacts, 0);
  EXPECT_EQ(r.summary.limit_violations, 0);
  std::filesystem::remove(log_path);
}

// ---- the stepper and the model read once ------------------------------------------------

// Two runs of a scenario are the same run: every record equal, bit for bit
// (the compute time apart).
void expect_same_records(const std::vector<CycleRecord>& a, const std::vector<CycleRecord>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    SCOPED_TRACE("cycle " + std::to_string(k));
    EXPECT_EQ(a[k].t, b[k].t);
    EXPECT_EQ(a[k].state, b[k].state);
    EXPECT_EQ(a[k].waypoint, b[k].waypoint);
    EXPECT_EQ(a[k].q, b[k].q);
    EXPECT_EQ(a[k].q_ref, b[k].q_ref);
    EXPECT_EQ(a[k].df, b[k].df);
    EXPECT_EQ(a[k].separation, b[k].separation);
    EXPECT_EQ(a[k].true_separation, b[k].true_separation);
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(Simulation, SteppedByHandIsTheRunOfRunScenario) {
  Scenario sc = load_scenario(short_path("machine_tending_short"));
  sc.duration_s = 20.0;  // the first visit's approach and suspension
  const SimResult whole = run_scenario(sc);
  std::vector<CycleRecord> seen;
  RunOptions options;
  options.on_cycle = [&](const CycleView& v) { seen.push_back(v.record); };
  Simulation sim(sc, options);
  EXPECT_EQ(sim.steps(), 0);
  EXPECT_EQ(sim.t_s(), 0.0);
  EXPECT_THROW((void)sim.last(), std::logic_error);
  EXPECT_EQ(&sim.model(), sc.model.get());
  long steps = 0;
  while (sim.step()) {
    ++steps;
    // The parts as they are after the step: the record says the same.
    const CycleRecord& r = sim.last();
    ASSERT_EQ(r.t, static_cast<double>(steps - 1) * sc.generator.period_s);
    ASSERT_EQ(r.q, sim.arm().q());
    ASSERT_EQ(r.state, sim.supervisor().state());
    ASSERT_EQ(r.separation, sim.commanded_ssm().min_separation);
    ASSERT_EQ(sim.t_s(), static_cast<double>(steps) * sc.generator.period_s);
  }
  EXPECT_TRUE(sim.finished());
  EXPECT_FALSE(sim.step());  // over: nothing more
  EXPECT_EQ(sim.steps(), steps);
  EXPECT_EQ(steps, static_cast<long>(whole.records.size()));
  EXPECT_FALSE(sim.people().empty());  // the person is in the cell at 20 s
  const SimResult stepped = sim.finish();
  expect_same_records(whole.records, stepped.records);
  expect_same_records(whole.records, seen);
  EXPECT_EQ(stepped.summary.suspensions_total, whole.summary.suspensions_total);
  EXPECT_GE(stepped.summary.suspensions_total, 1);
  EXPECT_EQ(stepped.summary.min_clearance_m, whole.summary.min_clearance_m);
  EXPECT_EQ(stepped.summary.duration_s, whole.summary.duration_s);
}

// A campaign's episode (field_only_for_max_df): a path controller's field is
// exact only where it may raise max_df, and the summary is the same, bit for
// bit, as that of the exact field in every cycle (the compute times and the
// transitions' DF apart: a transition's is its cycle's field, then a bound);
// the field controllers, which move by the field, never see a bound.
TEST(Simulation, ThePathControllersFieldOnlyForMaxDfLeavesTheSummaryAsItWas) {
  Scenario sc = load_scenario(short_path("machine_tending_short"));
  sc.duration_s = 40.0;
  for (const char* controller : {"ssm", "zone_stop", "danger_field+ssm"}) {
    ASSERT_TRUE(controller_from_string(controller, sc.supervisor.controller));
    const auto summary_of = [&](bool only_for_max, long* bounded) {
      RunOptions options;
      options.keep_records = false;
      options.field_only_for_max_df = only_for_max;
      options.on_cycle = [bounded](const CycleView& v) {
        if (v.output.generator.field.bounded) ++*bounded;
      };
      const SimResult r = run_scenario(sc, options);
      nlohmann::json j = summary_json(*sc.model, sc, r);
      j.erase("compute_us");
      // A transition's DF is the cycle's field: a bound in such a cycle.
      for (auto& t : j["transitions"]) t.erase("df");
      return j;
    };
    long exact_bounded = 0, cut_bounded = 0;
    const nlohmann::json exact = summary_of(false, &exact_bounded);
    const nlohmann::json cut = summary_of(true, &cut_bounded);
    EXPECT_EQ(exact.dump(), cut.dump()) << controller;
    EXPECT_EQ(exact_bounded, 0) << controller;
    EXPECT_GT(exact["max_df"].get<double>(), 0.0) << controller;
    if (std::string(controller) == "danger_field+ssm") {
      EXPECT_EQ(cut_bounded, 0) << controller;
    } else {
      EXPECT_GT(cut_bounded, 1000) << controller << ": most cycles need no exact field";
    }
  }
}

TEST(Simulation, EndsInTheCycleTheTaskIsDoneWhenAskedTo) {
  Scenario sc = load_scenario(short_path("machine_tending_short"));
  sc.people.clear();
  RunOptions options;
  options.stop_when_done = true;
  Simulation sim(sc, options);
  while (sim.step()) {
  }
  EXPECT_EQ(sim.last().state, SupervisorState::kDone);
  const SimResult r = sim.finish();
  EXPECT_TRUE(r.summary.done);
  EXPECT_LT(r.summary.duration_s, sc.duration_s);
  EXPECT_DOUBLE_EQ(r.summary.duration_s, r.summary.done_at_s + sc.generator.period_s);
}

TEST(Simulation, RefusesNoModelAndAModelOfAnotherRobot) {
  const Scenario sc = load_scenario(short_path("machine_tending_short"));
  EXPECT_THROW(Simulation(nullptr, sc), std::invalid_argument);
  const auto iiwa = std::make_shared<const RobotModel>(io::load_robot("iiwa14"));
  try {
    Simulation sim(iiwa, sc);
    FAIL() << "a 7-joint model for a 6-joint scenario was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("7 joints"), std::string::npos) << e.what();
  }
  Scenario unread;  // not from a reader: no model
  unread.start_q = sc.start_q;
  EXPECT_THROW(Simulation{unread}, std::invalid_argument);
}

// The robot is read once, by the scenario's reader: with its files gone
// afterwards, the run, its baseline, another controller and the episodes of
// a campaign (parse_scenario with `like`) still have it.
TEST(Simulation, TheRobotIsReadOnceByTheScenariosReader) {
  namespace fs = std::filesystem;
  // The robot key may be a path to its side file: a copy, removed after reading.
  const fs::path dir = fs::temp_directory_path() / ("df_model_once_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* f : {"irb140.yaml", "irb140.urdf"})
    fs::copy_file(fs::path(DANGERFIELD_SOURCE_DIR) / "robots/irb140" / f, dir / f);
  std::string text = read_file(short_path("machine_tending_short"));
  const std::string robot = (dir / "irb140.yaml").string();
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto pos = text.find(from);
    ASSERT_NE(pos, std::string::npos) << from;
    text.replace(pos, from.size(), to);
  };
  replace("robot: irb140", "robot: " + robot);
  replace("duration_s: 70", "duration_s: 8");
  const std::string file = short_path("machine_tending_short");  // anchors its relative files
  const Scenario sc = parse_scenario(text, file);
  ASSERT_NE(sc.model, nullptr);
  fs::remove(dir / "irb140.urdf");
  fs::remove(dir / "irb140.yaml");
  SimResult r = run_scenario(sc);
  EXPECT_EQ(r.records.size(), 2000u);
  add_cycle_time_loss(sc, r.summary);
  EXPECT_TRUE(std::isfinite(r.summary.cycle_time_loss_s) || r.summary.cycles_completed == 0);
  const Scenario ssm = with_controller(sc, "ssm");
  EXPECT_EQ(ssm.model, sc.model);
  EXPECT_NO_THROW((void)run_scenario(ssm, RunOptions{}));
  // An episode names the same robot: it shares the model; another robot is read.
  const Scenario episode = parse_scenario(text, file, sc);
  EXPECT_EQ(episode.model, sc.model);
  EXPECT_THROW((void)parse_scenario(text, file), io::ConfigError);
  fs::remove_all(dir);
}

// fake-person's frames without the robot: where nobody reacts to the tool
// they are a run's frames exactly (to the run's end); where someone reaches
// for it, the same people and trackers with the tool held at the start.
TEST(Sim, PeopleFramesAreARunsFramesWithoutTheRobot) {
  const auto same = [](const TrackerFrame& a, const TrackerFrame& b) {
    if (a.t_s != b.t_s || a.frame != b.frame || a.bodies.size() != b.bodies.size()) return false;
    for (std::size_t i = 0; i < a.bodies.size(); ++i) {
      const Skeleton &x = a.bodies[i], &y = b.bodies[i];
      if (x.t_s != y.t_s || x.frame != y.frame || x.person != y.person ||
          x.position != y.position || x.confidence != y.confidence)
        return false;
    }
    return a.lists_everyone == b.lists_everyone;
  };
  int compared = 0;
  for (const char* name : {"head_on", "machine_tending", "two_people", "bystander"}) {
    const std::string path = scenario_path(name);
    if (!std::filesystem::exists(path)) continue;
    Scenario sc = load_scenario(path);
    sc.duration_s = std::min(sc.duration_s, 12.0);  // before anyone reaches the arm's tool
    std::vector<TrackerFrame> run;
    (void)run_scenario(sc, nullptr, [&](const TrackerFrame& f) { run.push_back(f); });
    std::stable_sort(run.begin(), run.end(),
                     [](const TrackerFrame& a, const TrackerFrame& b) { return a.t_s < b.t_s; });
    const std::vector<TrackerFrame> alone = people_frames(sc);
    ASSERT_EQ(alone.size(), run.size()) << name;
    for (std::size_t k = 0; k < run.size(); ++k)
      ASSERT_TRUE(same(alone[k], run[k])) << name << " frame " << k << " t " << run[k].t_s;
    EXPECT_LT(alone.front().t_s, 0.0) << "the second before the start is watched";
    ++compared;
  }
  EXPECT_GE(compared, 2);
  // No synthetic people: no frames.
  Scenario empty = load_scenario(scenario_path("head_on"));
  empty.people.clear();
  EXPECT_TRUE(people_frames(empty).empty());
}

}  // namespace
}  // namespace dangerfield::sim
