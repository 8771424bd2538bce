// Campaigns: the file's checks, the draws (a function of seed and episode
// only), case files that replay their episode, resuming, shards that merge
// into the local run byte for byte, and the report's numbers.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "dangerfield/io/config_error.hpp"
#include "dangerfield/sim/campaign.hpp"
#include "test_util.hpp"

namespace dangerfield::sim {
namespace {

namespace fs = std::filesystem;
using testing::read_file;

// A short campaign on the machine-tending cell: 30 s episodes (one task
// cycle), two controllers.
std::string campaign_text(long episodes = 3, const std::string& extra = "") {
  return "name: test\n"
         "scenario: " +
         std::string(DANGERFIELD_SOURCE_DIR) +
         "/scenarios/machine_tending.yaml\n"
         "controllers: [danger_field+ssm, ssm]\n"
         "episodes: " +
         std::to_string(episodes) +
         "\n"
         "seed: 11\n"
         "duration_s: 30\n"
         "places: {pick: [0.31, -0.54], place: [0.23, 0.62]}\n"
         "people:\n"
         "  count: {choice: [1, 2]}\n"
         "  entry: {choice: [south, east]}\n"
         "  speed_mps: {uniform: [0.8, 1.6]}\n"
         "  goal: {choice: [pick, place, across, random], weights: [2, 2, 1, 1]}\n"
         "  goal_radius_m: {uniform: [0.6, 1.5]}\n"
         "  stop_distance_m: {uniform: [0.3, 1.0]}\n"
         "  reach: {choice: [none, right]}\n"
         "  stay_s: {uniform: [1, 4]}\n"
         "  visits: {choice: [1, 2]}\n"
         "  arrival_phase: {uniform: [0, 0.6]}\n"
         "  height_m: {normal: [1.75, 0.08], min: 1.5, max: 2.0}\n"
         "tracker:\n"
         "  rate_hz: {uniform: [15, 30]}\n"
         "  latency_s: {uniform: [0.03, 0.2]}\n"
         "  noise_m: {uniform: [0, 0.01]}\n"
         "  layout: {choice: [nite15, azure_kinect32]}\n" +
         extra;
}

// A fresh directory for one test.
std::string temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("dangerfield_campaign_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::string write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

std::string read(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<std::string> sorted_lines(const std::string& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  std::sort(lines.begin(), lines.end());
  return lines;
}

// The error's text for a campaign file, or "" if it loads.
std::string error_of(const std::string& text) {
  try {
    (void)parse_campaign(text, "/tmp/bad_campaign.yaml");
  } catch (const io::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Campaign, AFileWithAnErrorNamesItsLineAndKey) {
  EXPECT_EQ(error_of(campaign_text()), "");
  const std::string base = campaign_text();
  struct Case {
    std::string text, expected;
  } cases[] = {
      {base + "  rate_hz: {uniform: [30, 15]}\n", "tracker.rate_hz"},  // twice: duplicate key
      {campaign_text(0), "episodes"},
      {base + "  dropout: {uniform: [0.3, 0.9]}\n", "tracker.dropout"},
      {base + "  loss_s: {gamma: [1, 2]}\n", "tracker.loss_s"},
      {base + "  layout_s: 1\n", "layout_s"},
      {base + "  latency: {normal: [0.1, 0]}\n", "latency"},
      {base + "  low_confidence: {choice: [0.1, 0.2], weights: [1]}\n", "weights"},
      {campaign_text(3, "  loss_s: {normal: [0.5, 0.2], min: 0.9, max: 0.1}\n"),
       "tracker.loss_s.min"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.text);
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.expected << " in: " << e;
    EXPECT_NE(e.find("/tmp/bad_campaign.yaml:"), std::string::npos) << e;
  }
  // A name outside the vocabulary, at its line.
  std::string goal = base;
  goal.replace(goal.find("[pick, place, across") + 1, 4, "kitchen");
  EXPECT_NE(error_of(goal).find(
                ":12: people.goal.choice[0]: expected one of pick, place, across, random"),
            std::string::npos)
      << error_of(goal);
  std::string ctrl = base;
  ctrl.replace(ctrl.find("ssm]"), 3, "fast");
  EXPECT_NE(error_of(ctrl).find("controllers[1]: expected"), std::string::npos) << error_of(ctrl);
  std::string speed = base;
  speed.replace(speed.find("[0.8, 1.6]"), 10, "[0.8, 9]");
  EXPECT_NE(error_of(speed).find(
                ":11: people.speed_mps.uniform: expected [a, b] with a <= b within [0.1, 3] m/s"),
            std::string::npos)
      << error_of(speed);
}

TEST(Campaign, AnEpisodesDrawDependsOnlyOnTheSeedAndItsIndex) {
  const Campaign c = parse_campaign(campaign_text(), "/tmp/c.yaml");
  ASSERT_EQ(c.max_people, 2);
  ASSERT_EQ(c.dimension(), kEpisodeParams + 2 * kPersonParams);
  // Deterministic, and another episode is another draw.
  EXPECT_EQ(draw_episode(c, 5).x, draw_episode(c, 5).x);
  EXPECT_EQ(draw_episode(c, 5).seed, draw_episode(c, 5).seed);
  EXPECT_NE(draw_episode(c, 5).x, draw_episode(c, 6).x);
  // Changing one parameter's distribution moves only its own slots.
  std::string other = campaign_text();
  other.replace(other.find("[0.8, 1.6]"), 10, "[0.5, 2.0]");
  const Campaign c2 = parse_campaign(other, "/tmp/c.yaml");
  for (long k = 0; k < 20; ++k) {
    const auto a = draw_episode(c, k).x, b = draw_episode(c2, k).x;
    for (int slot = 0; slot < c.dimension(); ++slot) {
      const bool speed =
          slot >= kEpisodeParams && (slot - kEpisodeParams) % kPersonParams == kSpeedMps - kEntry;
      if (!speed) {
        EXPECT_EQ(a[static_cast<std::size_t>(slot)], b[static_cast<std::size_t>(slot)]);
      }
    }
  }
  // Every value inside its distribution's box; the choices' weights are kept.
  const int n = std::max(200, testing::test_count(4000));
  std::map<double, int> goals;
  double height_sum = 0.0, azure = 0.0;
  for (long k = 0; k < n; ++k) {
    const auto x = draw_episode(c, k).x;
    ASSERT_EQ(snap_draw(c, x), x) << "a draw is its own snap, episode " << k;
    for (int slot = 0; slot < c.dimension(); ++slot) {
      const int p = c.param_of_slot(slot);
      const double v = x[static_cast<std::size_t>(slot)];
      ASSERT_GE(v, c.dist[static_cast<std::size_t>(p)].lower()) << param_info(p).key;
      ASSERT_LE(v, c.dist[static_cast<std::size_t>(p)].upper()) << param_info(p).key;
    }
    ++goals[x[kEpisodeParams + kGoal - kEntry]];
    height_sum += x[kEpisodeParams + kHeightM - kEntry];
    azure += x[kLayout];
  }
  EXPECT_NEAR(azure / n, 0.5, 5.0 * 0.5 / std::sqrt(n));
  // pick, place, across, random with weights 2, 2, 1, 1: within 5 sigma.
  const double expected[] = {2.0 / 6, 2.0 / 6, 1.0 / 6, 1.0 / 6};
  for (int g = 0; g < 4; ++g) {
    const double share = goals[g] / static_cast<double>(n);
    EXPECT_NEAR(share, expected[g], 5.0 * std::sqrt(expected[g] * (1 - expected[g]) / n)) << g;
  }
  EXPECT_NEAR(height_sum / n, 1.75, 5.0 * 0.08 / std::sqrt(n));
}

// Work while they stay (docs/campaigns.md, "Work"): its draws come after
// every person's visit ones, so a campaign without work keys draws as
// before; each reach is in its place (own work or the shared area), hand
// after hand, each hand back before the next, all within the stay, at the
// height above the base scenario's floor; and the episode loads.
TEST(Campaign, WorkAtTheGoalIsReachHandAfterHandWithinTheStay) {
  const std::string work =
      "  reach_per_min: {uniform: [6, 20]}\n"
      "  reach_spread_m: 0.2\n"
      "  shared_share: 0.3\n"
      "  shared_depth_m: 0.4\n"
      "  reach_hold_s: {uniform: [1, 3]}\n";
  std::string text = campaign_text();
  const Campaign plain = parse_campaign(text, "/tmp/c.yaml");
  text.replace(text.find("  stay_s: {uniform: [1, 4]}\n"), 27, "  stay_s: {uniform: [20, 40]}\n");
  text.replace(text.find("  reach: {choice: [none, right]}\n"), 33,
               "  reach: {choice: [left, right]}\n");
  text.insert(text.find("tracker:\n"), work);
  const Campaign c = parse_campaign(text, "/tmp/c.yaml");
  EXPECT_FALSE(plain.work);
  ASSERT_TRUE(c.work);
  ASSERT_EQ(c.dimension(), kEpisodeParams + 2 * (kPersonParams + kWorkParams));
  for (long k = 0; k < 20; ++k) {
    const auto a = draw_episode(plain, k).x, b = draw_episode(c, k).x;
    for (int slot = 0; slot < plain.dimension(); ++slot) {
      const int param = plain.param_of_slot(slot);
      EXPECT_EQ(c.param_of_slot(slot), param);
      if (param != kStayS && param != kReach) {
        EXPECT_EQ(a[static_cast<std::size_t>(slot)], b[static_cast<std::size_t>(slot)]);
      }
    }
    for (int person = 0; person < 2; ++person)
      for (int param = kEntry; param < kParamCount; ++param)
        EXPECT_EQ(c.param_of_slot(c.slot_of(person, param)), param);
  }
  CampaignBaseline baseline;
  baseline.nominal_cycle_s = 20.0;
  long reaches = 0, shared = 0;
  for (long k = 0; k < 10; ++k) {
    const EpisodeDraw d = draw_episode(c, k);
    const std::string dir = std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios";
    const Scenario sc =
        parse_scenario(episode_scenario_yaml(c, baseline, d, "ssm", dir), dir + "/episode.yaml");
    ASSERT_EQ(static_cast<double>(sc.people.size()), d.x[kPeopleCount]);
    for (std::size_t i = 0; i < sc.people.size(); ++i) {
      const auto at = [&](int param) {
        return d.x[static_cast<std::size_t>(c.slot_of(static_cast<int>(i), param))];
      };
      const std::vector<PersonAction>& tl = sc.people[i].motion.timeline;
      // The goal point, as person_node places it.
      const std::string& goal = c.goals[static_cast<std::size_t>(at(kGoal))];
      Eigen::Vector2d target(0.0, 0.0);
      if (goal == "random") {
        const double g = at(kGoalAngleDeg) * M_PI / 180.0;
        target = at(kGoalRadiusM) * Eigen::Vector2d(std::cos(g), std::sin(g));
      } else if (goal != "across") {
        for (const auto& [name, xy] : c.places)
          if (name == goal) target = Eigen::Vector2d(xy[0], xy[1]);
      }
      const Eigen::Vector2d inward = -target.normalized();
      double lowered_until = -1.0;
      bool last_right = at(kReach) != 2.0;  // so that the first reach is the `reach` hand
      for (const PersonAction& e : tl) {
        if (e.kind == PersonAction::Kind::kWalkTo) {
          EXPECT_GE(e.at_s, lowered_until - 1e-9);  // leaves with the hand back
          last_right = at(kReach) != 2.0;
          continue;
        }
        if (e.kind == PersonAction::Kind::kLowerArm) {
          EXPECT_EQ(e.right_arm, last_right);
          lowered_until = e.at_s + e.duration_s;
          continue;
        }
        ASSERT_EQ(e.kind, PersonAction::Kind::kReach);
        EXPECT_NE(goal, "across");
        ++reaches;
        EXPECT_GE(e.at_s, lowered_until - 1e-9);  // the hand before is back
        EXPECT_NE(e.right_arm, last_right);       // hand after hand
        last_right = e.right_arm;
        EXPECT_NEAR(e.point.z(), sc.floor_z_m + at(kReachHeightM), 1e-4);
        const Eigen::Vector2d xy = e.point.head<2>();
        const bool own = (xy - target).norm() <= 0.2 + 1e-3;
        const bool in_shared = (xy - (target + 0.4 * inward)).norm() <= 0.1 + 1e-3;
        EXPECT_TRUE(own || in_shared) << xy.transpose() << " for a goal at " << target.transpose();
        shared += in_shared && !own;
      }
    }
  }
  std::printf("%ld work reaches, %ld into the shared area\n", reaches, shared);
  EXPECT_GT(reaches, 40);
  EXPECT_GT(shared, reaches / 10);
  EXPECT_LT(shared, reaches / 2);
}

// --set KEY=VALUE: a variant of the base scenario on the same people (the
// draws do not move), refused for what the campaign makes and for bad
// values, kept in the text so that a directory of other settings refuses to
// resume, and passed on to Slurm's tasks.
// Two scenarios the same in everything an episode's people and its
// scenario-level values make (the rest is the base's, shared or copied).
void expect_same_episode(const Scenario& a, const Scenario& b, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.robot, b.robot);
  EXPECT_EQ(a.model.get(), b.model.get());  // the base's, loaded once
  EXPECT_EQ(a.duration_s, b.duration_s);
  EXPECT_EQ(a.end_when_done, b.end_when_done);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.floor_z_m, b.floor_z_m);
  EXPECT_EQ(a.supervisor.controller, b.supervisor.controller);
  EXPECT_EQ(a.supervisor.max_obstacle_age_s, b.supervisor.max_obstacle_age_s);
  EXPECT_EQ(a.supervisor.df_sup, b.supervisor.df_sup);
  EXPECT_EQ(a.generator.ssm.stop_delay_s, b.generator.ssm.stop_delay_s);
  EXPECT_EQ(a.generator.period_s, b.generator.period_s);
  EXPECT_EQ(a.task.waypoints.size(), b.task.waypoints.size());
  EXPECT_EQ(a.start_q, b.start_q);
  EXPECT_EQ(a.max_people, b.max_people);
  EXPECT_EQ(a.body_parts, b.body_parts);
  EXPECT_EQ(a.surface_cloud_m, b.surface_cloud_m);
  EXPECT_EQ(a.warnings, b.warnings);
  EXPECT_EQ(a.statics.obstacles.size(), b.statics.obstacles.size());
  EXPECT_TRUE(a.replay.empty() && b.replay.empty());
  ASSERT_EQ(a.people.size(), b.people.size());
  for (std::size_t i = 0; i < a.people.size(); ++i) {
    const ScenarioPerson &p = a.people[i], &q = b.people[i];
    EXPECT_EQ(p.id, q.id);
    EXPECT_EQ(p.motion.start, q.motion.start);
    EXPECT_EQ(p.motion.heading_deg, q.motion.heading_deg);
    EXPECT_EQ(p.motion.height, q.motion.height);
    EXPECT_EQ(p.motion.floor_z, q.motion.floor_z);
    EXPECT_EQ(p.min_confidence, q.min_confidence);
    for (double BodyRadii::*r : {&BodyRadii::upper_arm, &BodyRadii::forearm, &BodyRadii::head,
                                 &BodyRadii::thigh, &BodyRadii::shank, &BodyRadii::leg_reach})
      EXPECT_EQ(p.radii.*r, q.radii.*r);
    const TrackerParams &t = p.tracker, &u = q.tracker;
    for (double TrackerParams::*m :
         {&TrackerParams::rate_hz, &TrackerParams::latency_s, &TrackerParams::noise_m,
          &TrackerParams::dropout, &TrackerParams::low_confidence, &TrackerParams::loss_per_min,
          &TrackerParams::loss_s})
      EXPECT_EQ(t.*m, u.*m);
    EXPECT_EQ(t.layout.name, u.layout.name);
    ASSERT_EQ(p.motion.timeline.size(), q.motion.timeline.size());
    for (std::size_t k = 0; k < p.motion.timeline.size(); ++k) {
      const PersonAction &e = p.motion.timeline[k], &f = q.motion.timeline[k];
      EXPECT_EQ(e.at_s, f.at_s) << "person " << i << " event " << k;
      EXPECT_EQ(e.kind, f.kind);
      EXPECT_EQ(e.point, f.point);
      EXPECT_EQ(e.speed, f.speed);
      EXPECT_EQ(e.face_deg, f.face_deg);
      EXPECT_EQ(e.right_arm, f.right_arm);
      EXPECT_EQ(e.duration_s, f.duration_s);
    }
  }
}

// An episode is built as a value; its case file, read as `sim` reads it, is
// the same scenario value for value (every number's text exact), on both
// shipped campaigns and one with work, several people and both layouts.
TEST(Campaign, AnEpisodeIsItsCaseFileValueForValue) {
  const std::string dir = temp_dir("value");
  std::string work = campaign_text();
  const auto replace = [&](const std::string& from, const std::string& to) {
    ASSERT_NE(work.find(from), std::string::npos) << from;
    work.replace(work.find(from), from.size(), to);
  };
  replace("  reach: {choice: [none, right]}\n",
          "  reach: {choice: [left, right]}\n"
          "  reach_per_min: {uniform: [6, 20]}\n  reach_spread_m: 0.2\n"
          "  shared_share: 0.3\n  shared_depth_m: 0.4\n  reach_hold_s: {uniform: [1, 3]}\n");
  replace("  count: {choice: [1, 2]}\n", "  count: {choice: [1, 2, 3]}\n");
  replace("  stay_s: {uniform: [1, 4]}\n", "  stay_s: {uniform: [10, 40]}\n");
  const std::vector<Campaign> campaigns = {
      load_campaign(std::string(DANGERFIELD_SOURCE_DIR) + "/campaigns/machine_tending.yaml"),
      load_campaign(std::string(DANGERFIELD_SOURCE_DIR) + "/campaigns/shared_bench.yaml"),
      parse_campaign(work, dir + "/work.yaml")};
  CampaignBaseline b;
  b.nominal_cycle_s = 21.5;
  const long n = testing::test_count(12);
  long people = 0, events = 0;
  for (const Campaign& c : campaigns)
    for (long k = 0; k < n; ++k) {
      const EpisodeDraw d = draw_episode(c, 7 * k + 3);
      for (const std::string& ctrl : c.controllers) {
        const std::string file = dir + "/" + case_file_name(d.episode, ctrl);
        const Scenario value = episode_scenario(c, b, d, ctrl, file);
        const Scenario read =
            parse_scenario(episode_scenario_yaml(c, b, d, ctrl, dir), file, c.base);
        expect_same_episode(value, read,
                            c.name + " episode " + std::to_string(d.episode) + " " + ctrl);
        people += static_cast<long>(value.people.size());
        for (const ScenarioPerson& p : value.people)
          events += static_cast<long>(p.motion.timeline.size());
      }
    }
  EXPECT_GT(people, 3 * n);
  EXPECT_GT(events, 10 * people);
  // And runs the same: a short run of each, record for record.
  RunOptions opts;
  for (const Campaign& c : campaigns) {
    const EpisodeDraw d = draw_episode(c, 1);
    const std::string& ctrl = c.controllers.front();
    Scenario value = episode_scenario(c, b, d, ctrl, dir + "/a.yaml");
    Scenario read =
        parse_scenario(episode_scenario_yaml(c, b, d, ctrl, dir), dir + "/a.yaml", c.base);
    value.duration_s = read.duration_s = 8.0;
    const SimResult x = run_scenario(value, opts), y = run_scenario(read, opts);
    ASSERT_EQ(x.records.size(), y.records.size());
    for (std::size_t i = 0; i < x.records.size(); ++i) {
      ASSERT_EQ(x.records[i].q_ref, y.records[i].q_ref) << c.name << " cycle " << i;
      ASSERT_EQ(x.records[i].separation, y.records[i].separation) << c.name << " cycle " << i;
    }
  }
  fs::remove_all(dir);
}

// with_people's refusals name the person and what was expected.
TEST(Campaign, WithPeopleRefusesWhatAFileWouldNot) {
  const Campaign c = parse_campaign(campaign_text(), "/tmp/c.yaml");
  CampaignBaseline b;
  b.nominal_cycle_s = 20.0;
  const Scenario sc = episode_scenario(c, b, draw_episode(c, 0), "ssm", "/tmp/ep.yaml");
  ASSERT_FALSE(sc.people.empty());
  const ScenarioPerson one = sc.people.front();
  const auto error_of = [&](std::vector<ScenarioPerson> people, int max_people = 6) {
    Scenario s = sc;
    s.max_people = max_people;
    try {
      (void)with_people(s, std::move(people));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of({one, one}), "");
  EXPECT_NE(error_of({one, one}, 1).find("at most max_people = 1"), std::string::npos);
  ScenarioPerson azure = one;
  azure.tracker.layout = SkeletonLayout::azure_kinect32();
  EXPECT_NE(error_of({one, azure}).find("people[1].tracker.layout"), std::string::npos);
  ScenarioPerson late = one;
  ASSERT_GE(late.motion.timeline.size(), 2u);
  std::swap(late.motion.timeline[0].at_s, late.motion.timeline[1].at_s);
  if (late.motion.timeline[0].at_s == late.motion.timeline[1].at_s)
    late.motion.timeline[1].at_s -= 1;
  EXPECT_NE(error_of({late}).find("people[0].timeline[1].at"), std::string::npos);
  // A tracker never fresh within the bound it sets cannot be: the bound follows it.
  ScenarioPerson slow = one;
  slow.tracker.rate_hz = 1.0;
  slow.tracker.latency_s = 1.9;
  const Scenario s = with_people(sc, {slow});
  EXPECT_GT(s.supervisor.max_obstacle_age_s, 2.9);
  EXPECT_EQ(s.people.front().id, 0);
  // The warnings are the new people's: a noisy tracker against the base's Z_d.
  ScenarioPerson noisy = one;
  noisy.tracker.noise_m = 1.0;
  const Scenario w = with_people(sc, {noisy});
  EXPECT_TRUE(std::any_of(w.warnings.begin(), w.warnings.end(), [](const std::string& x) {
    return x.find("noise") != std::string::npos;
  }));
}

TEST(Campaign, SetMakesAVariantOfTheBaseOnTheSamePeople) {
  const std::string dir = temp_dir("set");
  const Campaign c = load_campaign(write(dir + "/c.yaml", campaign_text()));
  Campaign v = c;
  apply_settings(v, {"generator.guard_alpha=0.5", "ssm.guard_margin_m=0.02"});
  EXPECT_EQ(v.base.generator.gains.guard_alpha, 0.5);
  EXPECT_EQ(v.base.generator.ssm.guard_margin_m, 0.02);
  EXPECT_EQ(c.base.generator.gains.guard_alpha, 0.0);
  EXPECT_NE(v.scenario_text, c.scenario_text);
  for (long k = 0; k < 5; ++k) EXPECT_EQ(draw_episode(v, k).x, draw_episode(c, k).x);
  const std::pair<const char*, const char*> bad[] = {
      {"task.cycles=2", "the campaign makes it"},  {"person.height=1.8", "the campaign makes it"},
      {"generator.guard_alpha=-1", "guard_alpha"}, {"generator.no_such_gain=1", "no_such_gain"},
      {"generator.guard_alpha", "KEY=VALUE"},      {"generator.guard_alpha=[1, 2]", "KEY=VALUE"},
      {"Generator.guard_alpha=1", "KEY=VALUE"}};
  for (const auto& [spec, what] : bad) {
    Campaign w = c;
    try {
      apply_settings(w, {spec});
      ADD_FAILURE() << spec << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--set"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << spec << ": " << e.what();
    }
  }
  prepare_campaign_dir(c, dir + "/out");
  EXPECT_THROW(prepare_campaign_dir(v, dir + "/out"), std::exception);  // not a resume of it
  SlurmOptions o;
  o.out_dir = dir + "/out";
  o.program = "/usr/bin/dangerfield";
  EXPECT_NE(slurm_script(v, o).find(" --set 'generator.guard_alpha=0.5' --set "
                                    "'ssm.guard_margin_m=0.02'"),
            std::string::npos)
      << slurm_script(v, o);
  fs::remove_all(dir);
}

TEST(Campaign, ACaseFileReplaysItsEpisode) {
  const std::string dir = temp_dir("case");
  const Campaign c = load_campaign(write(dir + "/c.yaml", campaign_text()));
  const CampaignBaseline b = run_baseline(c);
  EXPECT_GT(b.nominal_cycle_s, 5.0);
  fs::create_directories(dir + "/cases");
  // The first episode tracked by an Azure Kinect (its layout in the case too).
  long k = 1;
  while (draw_episode(c, k).x[kLayout] != 1.0) ++k;
  const EpisodeDraw d = draw_episode(c, k);
  const EpisodeOutcome o = run_episode(c, b, d, 0, dir + "/cases");
  // Deterministic: the same line again.
  EXPECT_EQ(run_episode(c, b, d, 0, dir + "/cases").line, o.line);
  // Not done in 30 s: a bad episode, and its case file.
  const nlohmann::json j = nlohmann::json::parse(o.line);
  ASSERT_TRUE(j["case"].is_string()) << o.line;
  // The line carries the truth beside what the controller saw.
  for (const char* key : {"true_contacts_moving", "true_min_separation_m", "true_ssm_violation_s",
                          "true_ssm_violation_by_reason_s", "identity_jumps"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_EQ(j["true_ssm_violation_s"].get<double>(), o.summary.true_ssm_violation_s);
  const std::string file = dir + "/" + j["case"].get<std::string>();
  ASSERT_TRUE(fs::exists(file));
  // `dangerfield sim CASE` reads it as an ordinary scenario and sees the same episode.
  const Scenario sc = load_scenario(file);
  EXPECT_EQ(sc.supervisor.controller, Controller::kDangerFieldSsm);
  EXPECT_EQ(static_cast<int>(sc.people.size()), j["people"].get<int>());
  for (const ScenarioPerson& p : sc.people) EXPECT_EQ(p.tracker.layout.name, "azure_kinect32");
  RunOptions quiet;
  quiet.keep_records = false;
  const SimSummary s = run_scenario(sc, quiet).summary;
  EXPECT_EQ(s.min_separation_m, o.summary.min_separation_m);
  EXPECT_EQ(s.ssm_violation_s, o.summary.ssm_violation_s);
  EXPECT_EQ(s.protective_stops, o.summary.protective_stops);
  EXPECT_EQ(s.cycles_completed, o.summary.cycles_completed);
  EXPECT_EQ(s.true_ssm_violation_s, o.summary.true_ssm_violation_s);
  // A done episode's case ends at DONE as the episode did: the same stops and throughput.
  std::string longer = campaign_text();
  longer.replace(longer.find("duration_s: 30"), 14, "duration_s: 90");
  const Campaign c90 = parse_campaign(longer, dir + "/c90.yaml");
  long done_k = 0;
  EpisodeOutcome done;
  for (; done_k < 10; ++done_k) {
    done = run_episode(c90, b, draw_episode(c90, done_k), 1, "");
    if (done.summary.done) break;
  }
  ASSERT_TRUE(done.summary.done);
  const std::string done_file = dir + "/cases/done.yaml";
  write(done_file, episode_scenario_yaml(c90, b, draw_episode(c90, done_k), "ssm", dir + "/cases"));
  const Scenario done_sc = load_scenario(done_file);
  EXPECT_TRUE(done_sc.end_when_done);
  const SimSummary ds = run_scenario(done_sc, quiet).summary;
  EXPECT_EQ(ds.duration_s, done.summary.duration_s);
  EXPECT_LT(ds.duration_s, done_sc.duration_s);
  EXPECT_EQ(ds.protective_stops, done.summary.protective_stops);
  EXPECT_EQ(ds.throughput_cycles_per_h, done.summary.throughput_cycles_per_h);
  fs::remove_all(dir);
}

TEST(Campaign, AStoppedCampaignResumesAndNeverRunsARunTwice) {
  const std::string dir = temp_dir("resume");
  const Campaign c = load_campaign(write(dir + "/c.yaml", campaign_text(3)));
  CampaignOptions o;
  o.out_dir = dir + "/out";
  o.jobs = 2;
  EXPECT_EQ(run_campaign(c, o), 6);
  const auto all = sorted_lines(o.out_dir + "/episodes.jsonl");
  ASSERT_EQ(all.size(), 6u);
  // Stopped after 3 runs, in the middle of writing the 4th.
  {
    std::ifstream in(o.out_dir + "/episodes.jsonl");
    std::string text, l;
    for (int i = 0; i < 3 && std::getline(in, l); ++i) text += l + "\n";
    std::getline(in, l);
    text += l.substr(0, l.size() / 2);
    std::ofstream(o.out_dir + "/episodes.jsonl") << text;
  }
  EXPECT_EQ(run_campaign(c, o), 3);
  EXPECT_EQ(sorted_lines(o.out_dir + "/episodes.jsonl"), all);
  EXPECT_EQ(run_campaign(c, o), 0);  // nothing left
  // A directory of another campaign is refused.
  const Campaign other = load_campaign(write(dir + "/c2.yaml", campaign_text(4)));
  try {
    run_campaign(other, o);
    ADD_FAILURE() << "another campaign's directory was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("another campaign file"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// A SIGKILL of the campaign's process ends its workers and frees the lock at
// once: the resume right after it is not refused, and runs nothing twice.
TEST(Campaign, AKilledCampaignResumesAtOnce) {
  const std::string dir = temp_dir("killed");
  const Campaign c = load_campaign(write(dir + "/c.yaml", campaign_text(3)));
  CampaignOptions o;
  o.out_dir = dir + "/out";
  o.jobs = 2;
  const std::string results = o.out_dir + "/episodes.jsonl";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    try {
      (void)run_campaign(c, o);
    } catch (...) {
    }
    ::_exit(0);
  }
  // Killed once its first run is written.
  for (int i = 0; i < 6000 && sorted_lines(results).empty(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the campaign ended before it was killed";
  const std::size_t before = sorted_lines(results).size();
  ASSERT_GT(before, 0u);
  ASSERT_LT(before, 6u);
  const int fd = ::open((results + ".lock").c_str(), O_RDWR);
  ASSERT_GE(fd, 0);
  EXPECT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0) << "a worker still holds the lock";
  ::close(fd);
  EXPECT_EQ(run_campaign(c, o), static_cast<long>(6 - before));
  std::vector<std::string> keys;
  for (const std::string& l : sorted_lines(results)) {
    const auto j = nlohmann::json::parse(l);
    keys.push_back(std::to_string(j["episode"].get<long>()) + j["controller"].get<std::string>());
  }
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(keys.size(), 6u);
  EXPECT_EQ(std::unique(keys.begin(), keys.end()), keys.end());
  fs::remove_all(dir);
}

TEST(Campaign, ShardsCollectedAreTheLocalRunByteForByte) {
  const std::string dir = temp_dir("shards");
  const Campaign c = load_campaign(write(dir + "/c.yaml", campaign_text(5)));
  CampaignOptions local;
  local.out_dir = dir + "/local";
  local.jobs = 2;
  run_campaign(c, local);
  CampaignOptions shard;
  shard.out_dir = dir + "/sharded";
  shard.jobs = 1;
  shard.shard_count = 3;
  for (int i = 0; i < 3; ++i) {
    shard.shard_index = i;
    run_campaign(c, shard);
  }
  EXPECT_EQ(collect_campaign(shard.out_dir), 10);
  const auto a = sorted_lines(local.out_dir + "/episodes.jsonl");
  EXPECT_EQ(a.size(), 10u);
  EXPECT_EQ(sorted_lines(shard.out_dir + "/episodes.jsonl"), a);
  // The same cases too.
  for (const auto& e : fs::directory_iterator(local.out_dir + "/cases"))
    EXPECT_EQ(read_file(e.path().string()),
              read_file(shard.out_dir + "/cases/" + e.path().filename().string()));
  fs::remove_all(dir);
}

TEST(Campaign, TheReportCountsWhatTheLinesSay) {
  const std::string dir = temp_dir("report");
  prepare_campaign_dir(load_campaign(write(dir + "/c.yaml", campaign_text(4))), dir + "/out");
  // Four episodes by hand: ssm's throughput 100, 110, 120, 130 cycles/h; the
  // other's 10 % more in each; one contact while moving, one at rest.
  std::string lines;
  const double ssm_thr[] = {100, 110, 120, 130};
  for (int k = 0; k < 4; ++k) {
    nlohmann::ordered_json a, s;
    for (auto* j : {&a, &s}) {
      (*j)["episode"] = k;
      (*j)["done"] = k != 3;
      (*j)["contacts_moving"] = 0;
      (*j)["contacts_standstill"] = 0;
      (*j)["ssm_violation_s"] = 0.0;
      (*j)["protective_stops"] = 0;
      (*j)["static_contacts"] = 0;
      (*j)["cycle_time_loss_s"] = 1.0 * k;
      (*j)["case"] = nullptr;
    }
    a["controller"] = "danger_field+ssm";
    s["controller"] = "ssm";
    a["throughput_cycles_per_h"] = 1.1 * ssm_thr[k];
    s["throughput_cycles_per_h"] = ssm_thr[k];
    a["min_separation_m"] = 0.1 * (k + 1);
    s["min_separation_m"] =
        k == 2 ? nlohmann::ordered_json() : nlohmann::ordered_json(0.05 * (k + 1));
    if (k == 1) a["contacts_moving"] = 3;
    if (k == 2) a["contacts_standstill"] = 2;
    if (k == 0) s["ssm_violation_s"] = 0.5;
    if (k == 3) s["protective_stops"] = 2;
    // The truth: a's episode 1 a contact; s's 0 faster than v_h, 2 unseen and within.
    a["true_contacts_moving"] = k == 1 ? 3 : 0;
    const double faster = k == 0 ? 0.2 : 0.0, unseen = k == 2 ? 0.1 : 0.0,
                 within = k == 2 ? 0.05 : 0.0;
    s["true_ssm_violation_s"] = faster + unseen + within;
    s["true_ssm_violation_by_reason_s"] = {
        {"faster_than_v_h", faster}, {"unseen", unseen}, {"within_assumptions", within}};
    // False stops: ssm's episodes 0 and 3, one each; a's time moving 10 s, dwelling 4 s.
    s["false_stops"] = k == 0 || k == 3 ? 1 : 0;
    a["state_s"] = {{"moving", 10.0},       {"dwelling", 4.0},        {"held", 0.0},
                    {"suspended", 1.0 * k}, {"protective_stop", 0.0}, {"other", 0.0}};
    a["dwell_lost_s"] = k == 2 ? 2.0 : 0.0;
    // The guard's mean sigma: a's 0.5 0.6 0.7 and one with none; ssm's lines without the key.
    a["mean_speed_scale"] = k == 3 ? nlohmann::json() : nlohmann::json(0.5 + 0.1 * k);
    // SSM's slowdown by link: a's wrist 4 s a line, its forearm 2 s in line 1 only; ssm's none.
    a["ssm_slowdown_by_link_s"] = {{"forearm", k == 1 ? 2.0 : 0.0}, {"wrist", 4.0}};
    lines += a.dump() + "\n" + s.dump() + "\n";
  }
  write(dir + "/out/episodes.jsonl", lines);
  const nlohmann::json r = nlohmann::json::parse(write_campaign_report(dir + "/out"));
  const auto& a = r["controllers"][0];
  const auto& s = r["controllers"][1];
  EXPECT_EQ(a["episodes"], 4);
  EXPECT_EQ(a["episodes_with_contact_moving"], 1);
  EXPECT_EQ(a["episodes_with_contact_standstill"], 1);
  EXPECT_EQ(a["episodes_not_done"], 1);
  EXPECT_DOUBLE_EQ(a["min_separation_m"]["p50"].get<double>(), 0.2);  // nearest rank of 4
  EXPECT_DOUBLE_EQ(a["min_separation_m"]["min"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(s["min_separation_m"]["min"].get<double>(), 0.05);  // nobody: left out
  EXPECT_EQ(s["ssm_violation_s"]["episodes_with_any"], 1);
  EXPECT_DOUBLE_EQ(s["ssm_violation_s"]["share_with_any"].get<double>(), 0.25);
  EXPECT_EQ(s["protective_stops"]["total"], 2);
  EXPECT_EQ(a["true_episodes_with_contact_moving"], 1);
  EXPECT_EQ(a["true_ssm_violation_s"]["episodes_with_any"], 0);  // no truth keys: 0
  EXPECT_EQ(s["true_ssm_violation_s"]["episodes_with_any"], 2);
  EXPECT_EQ(s["true_ssm_violation_s"]["episodes_faster_than_v_h"], 1);
  EXPECT_EQ(s["true_ssm_violation_s"]["episodes_unseen"], 1);
  EXPECT_EQ(s["true_ssm_violation_s"]["episodes_within_assumptions"], 1);
  EXPECT_DOUBLE_EQ(s["true_ssm_violation_s"]["max_within_assumptions"].get<double>(), 0.05);
  EXPECT_NEAR(s["true_ssm_violation_s"]["total"].get<double>(), 0.35, 1e-12);
  EXPECT_EQ(s["false_stops"]["episodes_with_any"], 2);
  EXPECT_EQ(a["false_stops"]["episodes_with_any"], 0);
  EXPECT_DOUBLE_EQ(a["state_s_per_episode"]["moving"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(a["state_s_per_episode"]["suspended"].get<double>(), 1.5);  // 0 1 2 3
  EXPECT_DOUBLE_EQ(a["dwell_lost_s_per_episode"].get<double>(), 0.5);
  EXPECT_NEAR(a["mean_speed_scale"].get<double>(), 0.6, 1e-12);  // over the lines that have one
  EXPECT_TRUE(s["mean_speed_scale"].is_null());
  EXPECT_DOUBLE_EQ(a["ssm_slowdown_by_link_s_per_episode"]["wrist"].get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(a["ssm_slowdown_by_link_s_per_episode"]["forearm"].get<double>(), 0.5);
  EXPECT_TRUE(s["ssm_slowdown_by_link_s_per_episode"].empty());  // lines without the key
  // Throughput: mean 115 with its 95 % interval (sd of 100..130 = 12.91).
  EXPECT_DOUBLE_EQ(s["throughput_cycles_per_h"]["mean"].get<double>(), 115.0);
  const double half = 1.96 * std::sqrt(500.0 / 3.0) / 2.0;
  EXPECT_NEAR(s["throughput_cycles_per_h"]["ci95"][1].get<double>(), 115.0 + half, 1e-9);
  // Paired: +10 % of ssm's, episode by episode.
  EXPECT_NEAR(a["paired_vs_ssm"]["throughput_relative"]["mean"].get<double>(), 0.10, 1e-12);
  EXPECT_NEAR(a["paired_vs_ssm"]["throughput_cycles_per_h"]["mean"].get<double>(), 11.5, 1e-9);
  EXPECT_NEAR(a["paired_vs_ssm"]["cycle_time_loss_s"]["mean"].get<double>(), 0.0, 1e-12);
  // The worst first: least separation.
  EXPECT_EQ(a["worst"][0]["episode"], 0);
  EXPECT_EQ(s["worst"][0]["episode"], 0);
  EXPECT_EQ(s["worst"].back()["episode"], 2);  // nobody seen: last
  const std::string html = read_file(dir + "/out/report.html");
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("danger_field+ssm"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);  // self-contained, nothing to load
  fs::remove_all(dir);
}

// A campaign file naming its scenario relative to itself (as the shipped one
// does): the report is built from the directory alone, and every one of the
// ten worst episodes links a case file, written for it if it was not bad.
TEST(Campaign, TheReportOfARelativeCampaignLinksEveryWorstEpisode) {
  const std::string dir = temp_dir("relative");
  std::string text = campaign_text(3);
  const std::string absolute =
      std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/machine_tending.yaml";
  text.replace(text.find(absolute), absolute.size(), fs::relative(absolute, dir).string());
  text.replace(text.find("duration_s: 30"), 14, "duration_s: 80");  // the task done: good runs
  const Campaign c = load_campaign(write(dir + "/c.yaml", text));
  CampaignOptions o;
  o.out_dir = dir + "/out";
  o.jobs = 2;
  run_campaign(c, o);
  const nlohmann::json r = nlohmann::json::parse(write_campaign_report(o.out_dir));
  for (const auto& k : r["controllers"])
    for (const auto& w : k["worst"]) {
      ASSERT_TRUE(w["case"].is_string()) << w.dump();
      EXPECT_TRUE(fs::exists(o.out_dir + "/" + w["case"].get<std::string>())) << w.dump();
    }
  EXPECT_EQ(r["controllers"][0]["worst"].size(), 3u);
  // Results moved without their cases/ (episodes.jsonl alone): the report
  // writes the worst episodes' case files again, the same text.
  std::map<std::string, std::string> before;
  for (const auto& f : fs::directory_iterator(o.out_dir + "/cases"))
    before[f.path().filename().string()] = read(f.path().string());
  ASSERT_FALSE(before.empty());
  fs::remove_all(o.out_dir + "/cases");
  fs::create_directories(o.out_dir + "/cases");
  const nlohmann::json again = nlohmann::json::parse(write_campaign_report(o.out_dir));
  EXPECT_EQ(again["controllers"], r["controllers"]);
  for (const auto& k : again["controllers"])
    for (const auto& w : k["worst"]) {
      const std::string name = fs::path(w["case"].get<std::string>()).filename().string();
      ASSERT_TRUE(fs::exists(o.out_dir + "/cases/" + name)) << w.dump();
      if (before.count(name) != 0) {
        EXPECT_EQ(read(o.out_dir + "/cases/" + name), before[name]);
      }
    }
  fs::remove_all(dir);
}

// The optimiser on a worst case known by construction: a narrow well at a
// hidden point of an 8-D box. Within its budget CRS2 comes much closer to it
// than the best of as many random points (expected ~0.4 for 400 points).
TEST(CampaignSearch, FindsAKnownWorstCaseThatRandomSamplingMisses) {
  const std::vector<double> lo(8, 0.0), hi(8, 1.0);
  const std::vector<double> hidden = {0.83, 0.12, 0.57, 0.91, 0.33, 0.05, 0.68, 0.44};
  long calls = 0;
  const auto f = [&](const std::vector<double>& x) {
    ++calls;
    double d = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) d += (x[i] - hidden[i]) * (x[i] - hidden[i]);
    return std::sqrt(d);
  };
  const long budget = 400;
  for (const char* algorithm : {"crs2", "isres"}) {
    calls = 0;
    const auto [x, best] = minimise_in_box(f, lo, hi, budget, algorithm, 7);
    EXPECT_EQ(calls, budget) << algorithm;
    EXPECT_DOUBLE_EQ(f(x), best);
    testing::Rng rng(7);
    double random = 1e9;
    for (long i = 0; i < budget; ++i) {
      std::vector<double> y(8);
      for (double& v : y) v = rng.uniform();
      random = std::min(random, f(y));
    }
    // CRS2 ~4x nearer than random (0.11 against 0.43), ISRES ~1.5x.
    EXPECT_LT(best, (std::string(algorithm) == "crs2" ? 0.5 : 0.9) * random)
        << algorithm << ": searched " << best << ", random " << random;
  }
  // With 5x the budget CRS2 finds the point itself.
  EXPECT_LT(minimise_in_box(f, lo, hi, 5 * budget, "crs2", 7).second, 0.01);
  EXPECT_THROW(minimise_in_box(f, lo, hi, budget, "simplex", 7), Error);
}

// The search on a campaign: each evaluation an episode of the box (fixed
// parameters held), the worst written as a scenario that replays it.
TEST(CampaignSearch, TheWorstEpisodeFoundIsACaseThatReplaysIt) {
  const std::string dir = temp_dir("search");
  const Campaign c = load_campaign(write(dir + "/c.yaml", campaign_text(2)));
  const CampaignBaseline b = run_baseline(c);
  SearchOptions o;
  o.objective = SearchObjective::kWorstSeparation;
  o.controller = 1;  // ssm
  o.budget = 12;
  o.out_dir = dir + "/out";
  const SearchResult r = search_worst(c, b, o);
  EXPECT_EQ(r.evaluations, 12);
  EXPECT_EQ(sorted_lines(dir + "/out/search-worst_separation-ssm.jsonl").size(), 12u);
  // Every point tried is a draw the campaign could make.
  EXPECT_EQ(snap_draw(c, r.best_x), r.best_x);
  ASSERT_EQ(r.best_case, "cases/search-worst_separation-ssm-best.yaml");
  RunOptions quiet;
  quiet.keep_records = false;
  quiet.stop_when_done = true;
  const SimSummary s = run_scenario(load_scenario(dir + "/out/" + r.best_case), quiet).summary;
  EXPECT_EQ(search_value(o.objective, s), r.best);
  fs::remove_all(dir);
}

// Tuning (docs/campaigns.md, "Tuning"): every evaluation is logged within
// the box, the best is the safe point of the highest paired throughput
// found (the start if none is higher), and both are checked on another seed.
TEST(CampaignTune, TheBestIsTheHighestSafePointAndIsCheckedOnAnotherSeed) {
  const std::string dir = temp_dir("tune");
  const Campaign c = load_campaign(write(dir + "/c.yaml", campaign_text(3)));
  TuneOptions o;
  o.params = {parse_tune_param("generator.guard_beta=0:20")};
  o.budget = 3;
  o.episodes = 2;
  o.check_episodes = 2;
  o.train_seed = 11;
  o.check_seed = 12;
  o.jobs = 2;
  o.out_dir = dir + "/tune";
  const TuneResult r = tune_campaign(c, o);
  EXPECT_EQ(r.evaluations, 3);
  ASSERT_EQ(r.start.size(), 1u);
  EXPECT_EQ(r.start[0], 0.0);  // the scenario's guard_beta
  EXPECT_TRUE(r.train_start.feasible());
  double best_logged = r.train_start.relative;
  long lines = 0;
  for (const std::string& l : sorted_lines(o.out_dir + "/tune.jsonl")) {
    const nlohmann::json j = nlohmann::json::parse(l);
    ++lines;
    const double v = j["values"]["generator.guard_beta"].get<double>();
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, 20.0);
    if (j["train"]["feasible"].get<bool>())
      best_logged = std::max(best_logged, j["train"]["throughput_relative"]["mean"].get<double>());
  }
  EXPECT_EQ(lines, 3);
  EXPECT_EQ(r.train_best.relative, best_logged);
  EXPECT_EQ(r.check_start.episodes, 2);
  EXPECT_EQ(r.check_best.episodes, 2);
  const auto j = nlohmann::json::parse(read(o.out_dir + "/tune.json"));
  EXPECT_EQ(j["check_seed"].get<int>(), 12);
  EXPECT_EQ(j["best"]["values"]["generator.guard_beta"].get<double>(), r.best[0]);
  // The same seed twice is refused.
  o.check_seed = o.train_seed;
  EXPECT_THROW((void)tune_campaign(c, o), Error);
  fs::remove_all(dir);
}

TEST(CampaignTune, ABadTuneSpecNamesWhatWasExpected) {
  const auto error_of_spec = [](const std::string& spec) -> std::string {
    try {
      (void)parse_tune_param(spec);
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error_of_spec("supervisor.df_sup=30:60"), "");
  EXPECT_NE(error_of_spec("supervisor.nope=0:1").find("generator.guard_beta"), std::string::npos);
  EXPECT_NE(error_of_spec("generator.beta=2:1").find("LO <= HI"), std::string::npos);
  EXPECT_NE(error_of_spec("generator.beta=a:1").find("finite number as LO"), std::string::npos);
  EXPECT_NE(error_of_spec("generator.beta=0:inf").find("finite number as HI"), std::string::npos);
  EXPECT_NE(error_of_spec("generator.beta").find("KEY=LO:HI"), std::string::npos);
  // The text's value reaches the scenario.
  const std::string file = std::string(DANGERFIELD_SOURCE_DIR) + "/scenarios/head_on.yaml";
  const std::string text = set_tuned_text(read(file), file, "ssm.guard_margin_m", 0.02);
  EXPECT_EQ(tuned_value(parse_scenario(text, file), "ssm.guard_margin_m"), 0.02);
}

}  // namespace
}  // namespace dangerfield::sim
