// Scenario files: strict YAML (unknown keys, wrong types, missing required
// keys are errors with the file, line and key). Keys: README, "Scenarios".
#include <cmath>
#include <filesystem>

#include "dangerfield/io/robot_loader.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "dangerfield/sim/simulator.hpp"
#include "io/yaml_map.hpp"

namespace dangerfield::sim {
namespace {

using io::ConfigError;
using io::YamlMap;

constexpr double kDeg = M_PI / 180.0;

// A setup-time check of a value read from `key` of `m`.
void check(bool ok, YamlMap& m, const std::string& key, const std::string& expected) {
  if (!ok) m.fail(key, "expected " + expected);
}

double positive(YamlMap& m, const std::string& key, double fallback) {
  const double v = m.get_double(key, fallback);
  check(std::isfinite(v) && v > 0.0, m, key, "a finite value > 0");
  return v;
}

double positive(YamlMap& m, const std::string& key) {
  const double v = m.get_double(key);
  check(std::isfinite(v) && v > 0.0, m, key, "a finite value > 0");
  return v;
}

double non_negative(YamlMap& m, const std::string& key, double fallback) {
  const double v = m.get_double(key, fallback);
  check(std::isfinite(v) && v >= 0.0, m, key, "a finite value >= 0");
  return v;
}

double probability(YamlMap& m, const std::string& key, double fallback) {
  const double v = m.get_double(key, fallback);
  check(v >= 0.0 && v <= 1.0, m, key, "a probability in [0, 1]");
  return v;
}

// Runs the library's own validation and reports its complaint ("NAME:
// expected ..., got ...") at the line of the key it names: one set of rules
// for the library and the files.
template <class Validate>
void validated(YamlMap& m, Validate&& validate) {
  try {
    validate();
  } catch (const std::invalid_argument& e) {
    const std::string msg = e.what();
    const auto colon = msg.find(": ");
    std::string name = colon == std::string::npos ? "" : msg.substr(0, colon);
    name = name.substr(name.find_last_of(' ') + 1);  // "waypoint 0 (a) dwell_s" -> "dwell_s"
    if (!name.empty() && m.node()[name]) m.fail(name, msg.substr(colon + 2));
    m.fail("", msg);
  }
}

void read_generator(YamlMap m, GeneratorParams& p) {
  GeneratorGains& g = p.gains;
  for (auto [key, value] :
       {std::pair{"k_p", &g.k_p}, std::pair{"k_o", &g.k_o}, std::pair{"k_d", &g.k_d},
        std::pair{"position_saturation", &g.position_saturation},
        std::pair{"orientation_saturation", &g.orientation_saturation},
        std::pair{"alpha", &g.alpha}, std::pair{"alpha_gradient", &g.alpha_gradient},
        std::pair{"beta", &g.beta}, std::pair{"beta_speed", &g.beta_speed},
        std::pair{"max_brake", &g.max_brake}, std::pair{"velocity_scale", &p.limits.velocity_scale},
        std::pair{"acceleration_scale", &p.limits.acceleration_scale},
        std::pair{"position_margin", &p.limits.position_margin},
        std::pair{"max_tracking_error", &p.max_tracking_error}})
    *value = m.get_double(key, *value);
  p.substeps = m.get_int("substeps", p.substeps);
  m.finish();
  validated(m, [&] { p.validate(); });
}

void read_field(YamlMap m, FieldParams& f) {
  for (auto [key, value] : {std::pair{"k1", &f.k1}, std::pair{"k2", &f.k2},
                            std::pair{"lambda1", &f.lambda1}, std::pair{"lambda2", &f.lambda2},
                            std::pair{"lambda3", &f.lambda3}, std::pair{"d_min", &f.d_min}})
    *value = m.get_double(key, *value);
  f.quadrature_order = m.get_int("quadrature_order", f.quadrature_order);
  m.finish();
  validated(m, [&] { f.validate(); });
}

void read_supervisor(YamlMap m, SupervisorParams& s) {
  s.df_sup = m.get_double("df_sup");  // required: no default
  s.df_inf = m.get_double("df_inf");
  for (auto [key, value] : {std::pair{"min_suspension_s", &s.min_suspension_s},
                            std::pair{"gamma_ramp_s", &s.gamma_ramp_s},
                            std::pair{"max_obstacle_age_s", &s.max_obstacle_age_s},
                            std::pair{"recovery_hold_s", &s.recovery_hold_s}})
    *value = m.get_double(key, *value);
  s.auto_recover = m.get_bool("auto_recover", s.auto_recover);
  m.finish();
  validated(m, [&] { s.validate(); });
}

Eigen::Isometry3d pose_from(const RobotModel& model, YamlMap& w) {
  const bool by_joints = w.has("q_deg");
  const bool by_pose = w.has("position");
  if (by_joints == by_pose)
    w.fail("", "expected either q_deg (joint angles) or position (+ rpy_deg)");
  if (by_joints) {
    const auto q = io::as_doubles(w.file(), w.optional("q_deg"), w.child("q_deg"), model.dof());
    VecX qr(model.dof());
    for (int k = 0; k < model.dof(); ++k) qr[k] = q[static_cast<std::size_t>(k)] * kDeg;
    RobotData data(model);
    forward_kinematics(model, data, qr);
    return tool_pose(model, data);
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = w.get_vec3("position");
  const Vec3 rpy = w.get_vec3("rpy_deg", Vec3::Zero()) * kDeg;
  pose.linear() =
      (Eigen::AngleAxisd(rpy.z(), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Vec3::UnitY()) *
       Eigen::AngleAxisd(rpy.x(), Vec3::UnitX()))
          .toRotationMatrix();
  return pose;
}

void read_task(YamlMap m, const RobotModel& model, Task& task) {
  task.cycles = m.get_int("cycles", 1);
  if (task.cycles < 1) m.fail("cycles", "expected an integer >= 1");
  const auto nodes = m.seq("waypoints");
  if (nodes.empty()) m.fail("waypoints", "expected at least one waypoint");
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    YamlMap w(m.file(), nodes[i], m.child("waypoints") + "[" + std::to_string(i) + "]");
    Waypoint wp;
    wp.name = w.get_string("name", "waypoint " + std::to_string(i));
    wp.pose = pose_from(model, w);
    wp.dwell_s = w.get_double("dwell_s", 0.0);
    wp.tolerance_m = w.get_double("tolerance_m", wp.tolerance_m);
    wp.tolerance_rad = w.get_double("tolerance_rad", wp.tolerance_rad);
    w.finish();
    validated(w, [&] { Task{{wp}, 1}.validate(); });
    task.waypoints.push_back(wp);
  }
  m.finish();
}

bool read_arm_side(YamlMap& e) {
  const std::string side = e.get_string("arm", "right");
  if (side != "left" && side != "right")
    e.fail("arm", "expected left or right, got '" + side + "'");
  return side == "right";
}

void read_body(YamlMap& m, Scenario& s) {
  if (m.has("radii")) {
    YamlMap r = m.map("radii");
    s.radii.upper_arm = non_negative(r, "upper_arm", s.radii.upper_arm);
    s.radii.forearm = non_negative(r, "forearm", s.radii.forearm);
    s.radii.head = non_negative(r, "head", s.radii.head);
    r.finish();
  }
  s.min_confidence = probability(m, "min_confidence", s.min_confidence);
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
  read_body(m, s);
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
  read_body(m, s);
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
  RobotModel model = [&] {
    try {
      return io::load_robot(s.robot);
    } catch (const std::exception& e) {
      root.fail("robot", e.what());
    }
  }();
  s.duration_s = positive(root, "duration_s");
  const int seed = root.get_int("seed", 1);
  check(seed >= 0, root, "seed", "an integer >= 0");
  s.seed = static_cast<std::uint64_t>(seed);
  s.generator.period_s = positive(root, "period_s", s.generator.period_s);
  const auto q0 = io::as_doubles(path, root.required("start_q_deg"), "start_q_deg", model.dof());
  s.start_q = VecX(model.dof());
  for (int k = 0; k < model.dof(); ++k) s.start_q[k] = q0[static_cast<std::size_t>(k)] * kDeg;
  if (root.has("generator")) read_generator(root.map("generator"), s.generator);
  if (root.has("field")) read_field(root.map("field"), s.generator.field);
  read_supervisor(root.map("supervisor"), s.supervisor);
  read_task(root.map("task"), model, s.task);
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
  root.finish();
  // The period and anything not in a map above.
  validated(root, [&] { s.generator.validate(); });
  const LimitCheck lc = check_limits(model, s.start_q, VecX::Zero(model.dof()), VecX());
  if (!lc.ok())
    throw ConfigError(path, io::line_of(root.node()["start_q_deg"]), "start_q_deg",
                      "joint " + std::to_string(lc.joint + 1) + " is outside its limits");
  return s;
}

}  // namespace dangerfield::sim
