// Scenario files: strict YAML (unknown keys, wrong types, missing required
// keys are errors with the file, line and key). Keys: README, "Scenarios".
#include <cmath>
#include <filesystem>

#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "dangerfield/sim/simulator.hpp"
#include "io/control_yaml.hpp"

namespace dangerfield::sim {
namespace {

using io::check;
using io::ConfigError;
using io::non_negative;
using io::positive;
using io::probability;
using io::validated;
using io::YamlMap;

bool read_arm_side(YamlMap& e) {
  const std::string side = e.get_string("arm", "right");
  if (side != "left" && side != "right")
    e.fail("arm", "expected left or right, got '" + side + "'");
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
  s.replay_latency_s = non_negative(m, "latency_s", 0.0);
  io::read_body(m, s.radii, s.min_confidence);
  s.surface_cloud_m = non_negative(m, "surface_cloud_m", 0.0);
  m.finish();
  s.replay = io::read_skeleton_file(file.string(), s.replay_layout);
}

void read_person(YamlMap m, Scenario& s) {
  if (m.has("replay")) {
    for (const char* k : {"start", "timeline", "tracker", "heading_deg", "height"})
      if (m.node()[k]) m.fail(k, "not with replay: a recorded person has no timeline or tracker");
    read_replay(m, s);
    return;
  }
  PersonParams p;
  const auto start = io::as_doubles(m.file(), m.required("start"), m.child("start"), 2);
  p.start = Vec3(start[0], start[1], 0.0);
  p.heading_deg = m.get_double("heading_deg", p.heading_deg);
  p.height = positive(m, "height", p.height);
  check(p.height > 1.0 && p.height < 2.3, m, "height", "a standing height in (1, 2.3) m");
  io::read_body(m, s.radii, s.min_confidence);
  s.surface_cloud_m = non_negative(m, "surface_cloud_m", 0.0);
  if (m.has("tracker")) {
    YamlMap t = m.map("tracker");
    s.tracker.rate_hz = positive(t, "rate_hz", s.tracker.rate_hz);
    s.tracker.latency_s = non_negative(t, "latency_s", s.tracker.latency_s);
    s.tracker.noise_m = non_negative(t, "noise_m", s.tracker.noise_m);
    s.tracker.dropout = probability(t, "dropout", s.tracker.dropout);
    s.tracker.low_confidence = probability(t, "low_confidence", s.tracker.low_confidence);
    t.finish();
  }
  const char* kinds[] = {"walk_to", "reach", "lower_arm", "guide_to", "release"};
  double last = -1e300;
  for (const YAML::Node& n : m.seq("timeline")) {
    YamlMap e(m.file(), n, m.child("timeline") + "[" + std::to_string(p.timeline.size()) + "]");
    PersonAction a;
    a.at_s = e.get_double("at");
    check(std::isfinite(a.at_s) && a.at_s >= last, e, "at",
          "a time (s) not before the previous event's");
    last = a.at_s;
    int found = 0;
    for (const char* k : kinds) found += e.has(k) ? 1 : 0;
    if (found != 1)
      e.fail("", "expected exactly one action: walk_to, reach, lower_arm, guide_to or release");
    if (e.has("walk_to")) {
      a.kind = PersonAction::Kind::kWalkTo;
      const auto xy = io::as_doubles(e.file(), e.optional("walk_to"), e.child("walk_to"), 2);
      a.point = Vec3(xy[0], xy[1], 0.0);
      a.speed = positive(e, "speed", 1.2);
      check(a.speed <= 3.0, e, "speed", "a walking speed <= 3 m/s");
      if (e.has("face_deg")) a.face_deg = e.get_double("face_deg");
    } else if (e.has("reach")) {
      a.kind = PersonAction::Kind::kReach;
      a.point = e.get_vec3("reach");
      a.right_arm = read_arm_side(e);
      a.duration_s = positive(e, "duration_s", 1.0);
    } else if (e.has("guide_to")) {
      a.kind = PersonAction::Kind::kGuide;
      a.point = e.get_vec3("guide_to");
      a.right_arm = read_arm_side(e);
      a.duration_s = positive(e, "duration_s", 2.0);
    } else {
      const bool lower = e.has("lower_arm");
      a.kind = lower ? PersonAction::Kind::kLowerArm : PersonAction::Kind::kRelease;
      const std::string key = lower ? "lower_arm" : "release";
      const std::string side = io::as_string(e.file(), e.optional(key), e.child(key));
      if (side != "left" && side != "right")
        e.fail(key, "expected left or right, got '" + side + "'");
      a.right_arm = side == "right";
      a.duration_s = positive(e, "duration_s", 1.0);
    }
    e.finish();
    p.timeline.push_back(a);
  }
  m.finish();
  s.person = p;
}

}  // namespace

Scenario load_scenario(const std::string& path) {
  Scenario s;
  s.file = path;
  YamlMap root(path, io::load_yaml_file(path), "");
  s.name = root.get_string("name", std::filesystem::path(path).stem().string());
  s.robot = root.get_string("robot");
  const RobotModel model = io::read_robot(root, "robot");
  s.duration_s = positive(root, "duration_s");
  const int seed = root.get_int("seed", 1);
  check(seed >= 0, root, "seed", "an integer >= 0");
  s.seed = static_cast<std::uint64_t>(seed);
  s.generator.period_s = positive(root, "period_s", s.generator.period_s);
  s.start_q = io::read_joints_deg(root, model, "start_q_deg");
  if (root.has("generator")) io::read_generator(root.map("generator"), s.generator);
  if (root.has("field")) io::read_field(root.map("field"), s.generator.field);
  io::read_supervisor(root.map("supervisor"), s.supervisor);
  io::read_task(root.map("task"), model, s.task);
  if (root.has("arm")) {
    YamlMap a = root.map("arm");
    s.arm.delay_s = non_negative(a, "delay_s", s.arm.delay_s);
    s.arm.natural_frequency_hz = positive(a, "natural_frequency_hz", s.arm.natural_frequency_hz);
    s.arm.damping_ratio = positive(a, "damping_ratio", s.arm.damping_ratio);
    a.finish();
  }
  if (root.has("hand")) {
    YamlMap h = root.map("hand");
    s.hand.stiffness = positive(h, "stiffness", s.hand.stiffness);
    s.hand.damping = non_negative(h, "damping", s.hand.damping);
    s.hand.max_force = positive(h, "max_force", s.hand.max_force);
    h.finish();
  }
  if (root.has("person")) read_person(root.map("person"), s);
  io::read_static_obstacles(root, s.statics, s.generator);
  root.finish();
  // The period and anything not in a map above.
  validated(root, [&] { s.generator.validate(); });
  return s;
}

}  // namespace dangerfield::sim
