// Scenario files: strict YAML (unknown keys, wrong types, missing required
// keys are errors with the file, line and key). Keys: docs/formats.md, "Scenario files".
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "dangerfield/io/text_file.hpp"
#include "dangerfield/sim/simulator.hpp"
#include "io/control_yaml.hpp"

namespace dangerfield::sim {
namespace {

using io::check;
using io::ConfigError;
using io::in_range;
using io::non_negative;
using io::positive;
using io::probability;
using io::validated;
using io::YamlMap;

// The sane ranges of a scenario (docs/formats.md).
constexpr double kMaxDuration = 1e6;    // s (11.6 days): the run streams its log
constexpr double kMaxDistance = 100.0;  // m from the base
constexpr std::size_t kMaxEvents = 10000;

// A person's surface cloud spacing: 0 (off) or 1 cm to 1 m.
double read_cloud_spacing(YamlMap& m) {
  const double v = in_range(m, "surface_cloud_m", 0.0, 0.0, 1.0, "m");
  check(v == 0.0 || v >= 0.01, m, "surface_cloud_m", "0 (off) or a spacing of at least 0.01 m");
  return v;
}

bool read_arm_side(YamlMap& e) {
  const std::string side = e.get_string("arm", "right");
  if (side != "left" && side != "right")
    e.fail("arm", "expected left or right, got " + io::excerpt(side));
  return side == "right";
}

// A recorded person: person: {replay: FILE, layout: nite15, latency_s: 0}.
void read_replay(YamlMap m, Scenario& s) {
  namespace fs = std::filesystem;
  fs::path file = m.get_string("replay");
  if (file.is_relative()) file = fs::path(m.file()).parent_path() / file;
  const YAML::Node layout = m.optional("layout");
  s.replay_layout =
      io::skeleton_layout(layout ? io::as_string(m.file(), layout, m.child("layout")) : "nite15",
                          m.file(), layout ? io::line_of(layout) : m.line());
  s.replay_latency_s = in_range(m, "latency_s", 0.0, 0.0, 2.0, "s");
  io::read_body(m, s.replay_radii, s.replay_min_confidence, &s.body_parts);
  s.surface_cloud_m = read_cloud_spacing(m);
  m.finish();
  s.replay = io::read_tracker_file(file.string(), s.replay_layout, s.max_people);
}

// One camera sees everyone: what is wrong with a person tracked in
// another layout than the first's, or "".
std::string other_layout(const ScenarioPerson& first, const ScenarioPerson& person) {
  if (person.tracker.layout.name == first.tracker.layout.name) return "";
  return "expected the first person's (" + first.tracker.layout.name + "), got " +
         person.tracker.layout.name + ": one camera sees everyone";
}

// One synthetic person (an entry of people:, or person:); `first` reads the
// cloud spacing every person shares, the others must repeat it or leave it out.
void read_person(YamlMap m, Scenario& s, bool first) {
  ScenarioPerson person;
  person.id = static_cast<int>(s.people.size());
  PersonParams& p = person.motion;
  const auto start = io::as_doubles(m.file(), m.required("start"), m.child("start"), 2);
  p.start = Vec3(start[0], start[1], 0.0);
  p.floor_z = s.floor_z_m;
  check(p.start.norm() <= kMaxDistance, m, "start", "a point within 100 m of the base (m)");
  p.heading_deg = in_range(m, "heading_deg", p.heading_deg, -360.0, 360.0, "deg");
  p.height = positive(m, "height", p.height);
  check(p.height > 1.0 && p.height < 2.3, m, "height", "a standing height in (1, 2.3) m");
  BodyParts parts = BodyParts::kFull;
  io::read_body(m, person.radii, person.min_confidence, &parts);
  if (first)
    s.body_parts = parts;
  else if (parts != s.body_parts)
    m.fail("parts", std::string("the first person's (") + to_string(s.body_parts) +
                        "): everyone is tracked with one body model");
  if (first) {
    s.surface_cloud_m = read_cloud_spacing(m);
  } else if (m.has("surface_cloud_m") && read_cloud_spacing(m) != s.surface_cloud_m) {
    m.fail("surface_cloud_m", "the first person's spacing (" + std::to_string(s.surface_cloud_m) +
                                  " m): the people's cloud is sampled at one spacing");
  }
  if (m.has("tracker")) {
    YamlMap t = m.map("tracker");
    TrackerParams& tr = person.tracker;
    tr.rate_hz = in_range(t, "rate_hz", tr.rate_hz, 1.0, 1000.0, "Hz");
    tr.latency_s = in_range(t, "latency_s", tr.latency_s, 0.0, 2.0, "s");
    tr.noise_m = in_range(t, "noise_m", tr.noise_m, 0.0, 0.5, "m");
    tr.dropout = probability(t, "dropout", tr.dropout);
    tr.low_confidence = probability(t, "low_confidence", tr.low_confidence);
    tr.loss_per_min = in_range(t, "loss_per_min", tr.loss_per_min, 0.0, 600.0, "per minute");
    tr.loss_s = in_range(t, "loss_s", tr.loss_s, 0.0, 60.0, "s");
    if (const YAML::Node layout = t.optional("layout"))
      tr.layout = io::skeleton_layout(io::as_string(t.file(), layout, t.child("layout")), t.file(),
                                      io::line_of(layout));
    t.finish();
  }
  if (!first)
    if (const std::string why = other_layout(s.people.front(), person); !why.empty())
      m.fail("tracker.layout", why);
  const char* kinds[] = {"walk_to", "reach", "lower_arm", "guide_to", "release"};
  double last = -1e300;
  const std::vector<YAML::Node> events = m.seq("timeline");
  if (events.size() > kMaxEvents)
    m.fail("timeline", "at most " + std::to_string(kMaxEvents) + " events, got " +
                           std::to_string(events.size()));
  for (const YAML::Node& n : events) {
    YamlMap e(m.file(), n, m.child("timeline") + "[" + std::to_string(p.timeline.size()) + "]");
    PersonAction a;
    a.at_s = in_range(e, "at", 0.0, kMaxDuration, "s");
    check(a.at_s >= last, e, "at", "a time (s) not before the previous event's");
    last = a.at_s;
    int found = 0;
    for (const char* k : kinds) found += e.has(k) ? 1 : 0;
    if (found != 1)
      e.fail("", "expected exactly one action: walk_to, reach, lower_arm, guide_to or release");
    if (e.has("walk_to")) {
      a.kind = PersonAction::Kind::kWalkTo;
      const auto xy = io::as_doubles(e.file(), e.optional("walk_to"), e.child("walk_to"), 2);
      a.point = Vec3(xy[0], xy[1], 0.0);
      check(a.point.norm() <= kMaxDistance, e, "walk_to", "a point within 100 m of the base (m)");
      a.speed = positive(e, "speed", 1.2);
      check(a.speed <= 3.0, e, "speed", "a walking speed <= 3 m/s");
      if (e.has("face_deg")) a.face_deg = in_range(e, "face_deg", -360.0, 360.0, "deg");
    } else if (e.has("reach")) {
      a.kind = PersonAction::Kind::kReach;
      a.point = e.get_vec3("reach");
      check(a.point.norm() <= kMaxDistance, e, "reach", "a point within 100 m of the base (m)");
      a.right_arm = read_arm_side(e);
      a.duration_s = in_range(e, "duration_s", 1.0, 1e-3, 3600.0, "s");
    } else if (e.has("guide_to")) {
      a.kind = PersonAction::Kind::kGuide;
      a.point = e.get_vec3("guide_to");
      check(a.point.norm() <= kMaxDistance, e, "guide_to", "a point within 100 m of the base (m)");
      a.right_arm = read_arm_side(e);
      a.duration_s = in_range(e, "duration_s", 2.0, 1e-3, 3600.0, "s");
    } else {
      const bool lower = e.has("lower_arm");
      a.kind = lower ? PersonAction::Kind::kLowerArm : PersonAction::Kind::kRelease;
      const std::string key = lower ? "lower_arm" : "release";
      const std::string side = io::as_string(e.file(), e.optional(key), e.child(key));
      if (side != "left" && side != "right")
        e.fail(key, "expected left or right, got " + io::excerpt(side));
      a.right_arm = side == "right";
      a.duration_s = in_range(e, "duration_s", 1.0, 1e-3, 3600.0, "s");
    }
    e.finish();
    p.timeline.push_back(a);
  }
  m.finish();
  s.people.push_back(std::move(person));
}

// person: (one, synthetic or a replay) or people: (a list of synthetic ones).
void read_people(YamlMap& root, Scenario& s) {
  if (root.has("max_people")) {
    s.max_people = root.get_int("max_people");
    check(s.max_people >= 1 && s.max_people <= PeopleTracks::kMaxPeople, root, "max_people",
          "an integer in [1, " + std::to_string(PeopleTracks::kMaxPeople) + "]");
  }
  if (root.has("person") && root.has("people"))
    root.fail("people", "not with person: give one person as person: or several as people:");
  if (root.has("person")) {
    YamlMap m = root.map("person");
    if (m.has("replay")) {
      for (const char* k : {"start", "timeline", "tracker", "heading_deg", "height"})
        if (m.node()[k]) m.fail(k, "not with replay: a recorded person has no timeline or tracker");
      read_replay(m, s);
    } else {
      read_person(m, s, true);
    }
    return;
  }
  if (!root.has("people")) return;
  const std::vector<YAML::Node> list = root.seq("people");
  if (list.empty() || list.size() > static_cast<std::size_t>(s.max_people))
    root.fail("people", "a list of 1 to max_people = " + std::to_string(s.max_people) +
                            " people, got " + std::to_string(list.size()));
  for (std::size_t i = 0; i < list.size(); ++i) {
    YamlMap m(root.file(), list[i], "people[" + std::to_string(i) + "]");
    if (m.has("replay"))
      m.fail("replay", "a recording goes in person: (it may hold several people)");
    read_person(m, s, i == 0);
  }
}

// The stale-data bound from the trackers (a file that leaves it out): the
// largest of the people's, else the recording's at its median frame interval.
void follow_trackers(Scenario& s) {
  const double period = s.generator.period_s;
  if (!s.people.empty()) {
    double bound = 0.0;
    for (const ScenarioPerson& p : s.people)
      bound = std::max(bound, stale_bound_s(p.tracker.latency_s, p.tracker.rate_hz, period));
    s.supervisor.max_obstacle_age_s = bound;
  }
  if (s.replay.size() > 1) {
    // A recording's rate: its median frame interval (the frames of one capture
    // share a time and are one frame).
    std::vector<double> dt;
    for (std::size_t i = 1; i < s.replay.size(); ++i)
      if (s.replay[i].t_s > s.replay[i - 1].t_s)
        dt.push_back(s.replay[i].t_s - s.replay[i - 1].t_s);
    if (!dt.empty()) {
      std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
      s.supervisor.max_obstacle_age_s =
          stale_bound_s(s.replay_latency_s, 1.0 / dt[dt.size() / 2], period);
    }
  }
}

// A tracker whose data are always older than the stale bound (the arm would
// stop for ever): the key of the first such person (people[i] when `listed`,
// else person) and what to change; an empty key if none.
std::pair<std::string, std::string> never_fresh(const Scenario& s, bool listed) {
  const double max_age = s.supervisor.max_obstacle_age_s;
  for (const ScenarioPerson& p : s.people) {
    const double fresh = p.tracker.latency_s + 1.0 / p.tracker.rate_hz;
    const std::string key = listed ? "people[" + std::to_string(p.id) + "]" : std::string("person");
    if (fresh >= max_age)
      return {key, "the tracker's data is never fresh: " + key +
                       ".tracker.latency_s + 1 / rate_hz = " + std::to_string(fresh) +
                       " s, not below supervisor.max_obstacle_age_s = " + std::to_string(max_age) +
                       " s; leave max_obstacle_age_s out (it then follows the tracker), raise it "
                       "(docs: choosing it) or use a faster tracker"};
  }
  if (!s.replay.empty() && s.replay_latency_s >= max_age)
    return {"person", "the replay's latency_s (" + std::to_string(s.replay_latency_s) +
                          " s) is not below supervisor.max_obstacle_age_s (" +
                          std::to_string(max_age) + " s): its data is never fresh"};
  return {};
}

void check_trackers(YamlMap& root, Scenario& s, bool age_given) {
  if (!age_given) follow_trackers(s);
  if (const auto [key, why] = never_fresh(s, root.has("people")); !key.empty()) root.fail(key, why);
}

// ssm.stop_delay_s follows the simulated arm when the file leaves it out
// (ArmParams::stop_delay_s(): its delay, lag and coast).
void read_stop_delay(YamlMap& root, Scenario& s) {
  const YAML::Node ssm = root.node()["ssm"];
  if (!(ssm && ssm.IsMap() && ssm["stop_delay_s"]))
    s.generator.ssm.stop_delay_s = s.arm.stop_delay_s();
}

// What the values allow but a careful user should know: a stop delay below
// the arm's (the check would assume a quicker stop than the arm makes), a
// human speed below ISO 13855's, a sensor error below the trackers' noise.
std::vector<std::string> scenario_warnings(const Scenario& s) {
  std::vector<std::string> out;
  const SsmParams& p = s.generator.ssm;
  const double arm = s.arm.stop_delay_s();
  if (p.stop_delay_s < arm - 1e-9)
    out.push_back("ssm.stop_delay_s = " + std::to_string(p.stop_delay_s) +
                  " s is below the simulated arm's stop delay (arm: " + std::to_string(arm) +
                  " s, its delay, lag and coast): S_p assumes a quicker stop than the arm "
                  "makes; leave stop_delay_s out to follow the arm");
  if (p.human_speed < 1.6)
    out.push_back("ssm.human_speed = " + std::to_string(p.human_speed) +
                  " m/s is below ISO 13855's approach speed of 1.6 m/s: S_p holds only "
                  "for people slower than that");
  double noise = 0.0;
  for (const ScenarioPerson& person : s.people) noise = std::max(noise, person.tracker.noise_m);
  // Three standard deviations of the noise along the separation.
  if (p.sensor_error_m < 3.0 * noise)
    out.push_back("ssm.sensor_error_m (Z_d) = " + std::to_string(p.sensor_error_m) +
                  " m is below the tracker's noise (3 x noise_m = " + std::to_string(3.0 * noise) +
                  " m): a frame's error may exceed what S_p allows for");
  return out;
}

}  // namespace

Scenario load_scenario(const std::string& path) {
  return parse_scenario(io::read_text_file(path, io::kMaxYamlBytes), path);
}

Scenario parse_scenario(const std::string& text, const std::string& path) {
  return parse_scenario(text, path, Scenario{});
}

Scenario parse_scenario(const std::string& text, const std::string& path, const Scenario& like) {
  Scenario s;
  s.file = path;
  YamlMap root(path, io::load_yaml_text(text, path), "");
  s.name = root.get_string("name", std::filesystem::path(path).stem().string());
  // The name titles the figures and the replay: short, printable.
  check(!s.name.empty() && s.name.size() <= 200 &&
            std::all_of(s.name.begin(), s.name.end(),
                        [](char c) { return static_cast<unsigned char>(c) >= 0x20 && c != 0x7f; }),
        root, "name", "1 to 200 printable characters, got " + io::excerpt(s.name));
  s.robot = root.get_string("robot");
  s.model = like.model != nullptr && like.robot == s.robot
                ? like.model
                : std::make_shared<const RobotModel>(io::read_robot(root, "robot"));
  const RobotModel& model = *s.model;
  s.duration_s = in_range(root, "duration_s", 1e-3, kMaxDuration, "s");
  s.end_when_done = root.get_bool("end_when_done", false);
  const int seed = root.get_int("seed", 1);
  check(seed >= 0, root, "seed", "an integer >= 0");
  s.seed = static_cast<std::uint64_t>(seed);
  s.start_q = io::read_joints_deg(root, model, "start_q_deg");
  // A robot on a bench or a pedestal: the floor below its base (before the people stand on it).
  s.floor_z_m =
      in_range(root, "floor_z_m", 0.0, -5.0, 1.0, "m (the floor's height in the base frame)");
  bool age_given = false;
  io::read_control(root, model, s.generator, s.supervisor, s.task, &s.start_q, &age_given);
  if (root.has("arm")) {
    YamlMap a = root.map("arm");
    s.arm.delay_s = in_range(a, "delay_s", s.arm.delay_s, 0.0, 1.0, "s");
    // The lag is integrated in 4 substeps a period: w h <= 0.5 keeps it stable and accurate.
    const double f_max = 1.0 / (M_PI * s.generator.period_s);
    s.arm.natural_frequency_hz =
        in_range(a, "natural_frequency_hz", s.arm.natural_frequency_hz, 0.1, std::min(50.0, f_max),
                 "Hz (at most 50 and 1 / (pi period_s))");
    s.arm.damping_ratio = in_range(a, "damping_ratio", s.arm.damping_ratio, 0.05, 10.0, "");
    a.finish();
  }
  if (root.has("hand")) {
    YamlMap h = root.map("hand");
    s.hand.stiffness = in_range(h, "stiffness", s.hand.stiffness, 1.0, 1e5, "N/m");
    s.hand.damping = in_range(h, "damping", s.hand.damping, 0.0, 1e4, "N s/m");
    s.hand.max_force = in_range(h, "max_force", s.hand.max_force, 1.0, 1000.0, "N");
    h.finish();
  }
  read_people(root, s);
  check_trackers(root, s, age_given);
  read_stop_delay(root, s);
  s.warnings = scenario_warnings(s);
  io::read_static_obstacles(root, s.statics, s.generator);
  root.finish();
  // The period and anything not in a map above.
  validated(root, [&] { s.generator.validate(); });
  return s;
}

Scenario with_people(Scenario s, std::vector<ScenarioPerson> people) {
  const auto fail = [&](const std::string& key, const std::string& why) {
    throw Error(s.file, 0, key, why);
  };
  if (people.size() > static_cast<std::size_t>(s.max_people))
    fail("people", "at most max_people = " + std::to_string(s.max_people) + " people, got " +
                       std::to_string(people.size()));
  for (std::size_t i = 0; i < people.size(); ++i) {
    const std::string key = "people[" + std::to_string(i) + "]";
    people[i].id = static_cast<int>(i);
    if (const std::string why = other_layout(people.front(), people[i]); !why.empty())
      fail(key + ".tracker.layout", why);
    const std::vector<PersonAction>& tl = people[i].motion.timeline;
    if (tl.size() > kMaxEvents)
      fail(key + ".timeline",
           "at most " + std::to_string(kMaxEvents) + " events, got " + std::to_string(tl.size()));
    for (std::size_t k = 1; k < tl.size(); ++k)
      if (!(tl[k].at_s >= tl[k - 1].at_s))
        fail(key + ".timeline[" + std::to_string(k) + "].at",
             "a time (s) not before the previous event's, got " + std::to_string(tl[k].at_s));
  }
  s.people = std::move(people);
  s.replay.clear();
  // As a file without max_obstacle_age_s: the bound follows the trackers.
  s.supervisor.max_obstacle_age_s = SupervisorParams{}.max_obstacle_age_s;
  follow_trackers(s);
  if (const auto [key, why] = never_fresh(s, true); !key.empty()) fail(key, why);
  s.warnings = scenario_warnings(s);
  return s;
}

}  // namespace dangerfield::sim
