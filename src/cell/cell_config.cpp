// Cell files (`dangerfield run --config CELL.yaml`): strict YAML, the same
// generator/field/supervisor/task sections as scenarios, plus the devices.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include "dangerfield/cell/cell.hpp"
#include "dangerfield/cell/robot_link.hpp"
#include "dangerfield/io/skeleton_json.hpp"
#include "dangerfield/io/text_file.hpp"
#include "io/control_yaml.hpp"

namespace dangerfield::cell {
namespace {

using io::check;
using io::non_negative;
using io::positive;
using io::YamlMap;

constexpr double kDeg = M_PI / 180.0;

drivers::UdpEndpoint endpoint(YamlMap& m, const std::string& key,
                              const drivers::UdpEndpoint& fallback) {
  if (!m.has(key)) return fallback;
  try {
    return drivers::parse_endpoint(m.get_string(key));
  } catch (const Error& e) {
    m.fail(key, e.what());
  }
}

drivers::UdpEndpoint endpoint(YamlMap& m, const std::string& key) {
  if (!m.has(key)) m.fail(key, "missing; expected ADDRESS:PORT");
  return endpoint(m, key, {});
}

// An allowlist: "ADDRESS:PORT" entries, or "ADDRESS" for any port of it.
std::vector<std::string> peers(YamlMap& m, const std::string& key) {
  std::vector<std::string> out;
  for (const YAML::Node& n : m.seq(key)) {
    out.push_back(io::as_string(m.file(), n, m.child(key)));
    try {
      drivers::parse_peer(out.back());
    } catch (const Error& e) {
      throw io::ConfigError(m.file(), io::line_of(n), m.child(key), e.what());
    }
  }
  if (out.empty()) m.fail(key, "expected at least one ADDRESS:PORT or ADDRESS");
  return out;
}

Eigen::Isometry3d pose(YamlMap m) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = m.get_vec3("position", Vec3::Zero());
  p.linear() = io::rotation_rpy_deg(m, "rpy_deg");
  m.finish();
  check(p.matrix().allFinite(), m, "", "a finite position and rpy_deg");
  return p;
}

void read_egm(YamlMap m, EgmConfig& e) {
  e.server.bind = endpoint(m, "bind", e.server.bind);
  e.server.allowed = peers(m, "allowed");
  const std::string layout = m.get_string("force_layout", "ignore");
  if (layout == "ignore")
    e.server.force = drivers::EgmForceLayout::kIgnore;
  else if (layout == "current")
    e.server.force = drivers::EgmForceLayout::kCurrent;
  else if (layout == "legacy")
    e.server.force = drivers::EgmForceLayout::kLegacy;
  else
    m.fail("force_layout", "expected ignore, current or legacy, got " + io::excerpt(layout));
  e.server.session.timeout_s = positive(m, "session_timeout_s", e.server.session.timeout_s);
  e.server.session.utilization_warning =
      positive(m, "utilization_warning", e.server.session.utilization_warning);
  e.reply_deadline_s = positive(m, "reply_deadline_s", e.reply_deadline_s);
  e.joint_tolerance_rad =
      non_negative(m, "joint_tolerance_deg", e.joint_tolerance_rad / kDeg) * kDeg;
  e.max_consecutive_invalid = m.get_int("max_consecutive_invalid", e.max_consecutive_invalid);
  check(e.max_consecutive_invalid >= 1, m, "max_consecutive_invalid", "an integer >= 1");
  m.finish();
}

// A register number of the RTDE input/output ranges (UR: 0-47; 0-23 are
// the fieldbus's when one is on, 24-47 the RTDE clients').
int register_number(YamlMap& m, const std::string& key, int fallback, int span) {
  const int r = m.get_int(key, fallback);
  check(r >= 0 && r + span <= 48, m, key,
        "a register number 0-" + std::to_string(48 - span) + " (24-" + std::to_string(48 - span) +
            " are the RTDE clients')");
  return r;
}

void read_rtde(YamlMap m, CellConfig& c) {
  RtdeConfig& r = c.rtde;
  const drivers::UdpEndpoint controller = endpoint(m, "controller");
  r.client.controller = controller;
  check(controller.port != 0, m, "controller", "ADDRESS:PORT with a port (RTDE: 30004)");
  const int script_port = m.get_int("script_port", r.client.script_port);
  check(script_port >= 1 && script_port <= 65535, m, "script_port",
        "a TCP port 1-65535 (the secondary interface: 30002)");
  r.client.script_port = static_cast<std::uint16_t>(script_port);
  r.client.keepalive_register = register_number(m, "keepalive_register", 24, 1);
  r.client.first_double_register = register_number(m, "first_double_register", 24, 6);
  r.client.connect_timeout_s =
      io::in_range(m, "connect_timeout_s", r.client.connect_timeout_s, 0.01, 10.0, "s");
  r.keepalive_timeout_s =
      io::in_range(m, "keepalive_timeout_s", r.keepalive_timeout_s, 0.004, 1.0, "s");
  r.stop_deceleration =
      io::in_range(m, "stop_deceleration", r.stop_deceleration, 0.5, 40.0, "rad/s^2");
  r.reconnect_s = io::in_range(m, "reconnect_s", r.reconnect_s, 0.05, 60.0, "s");
  r.script_resend_s = io::in_range(m, "script_resend_s", r.script_resend_s, 0.1, 60.0, "s");
  if (m.has("servoj")) {
    YamlMap sj = m.map("servoj");
    r.lookahead_s = io::in_range(sj, "lookahead_s", r.lookahead_s, 0.03, 0.2, "s");
    r.gain = io::in_range(sj, "gain", r.gain, 100.0, 2000.0, "(servoj's gain)");
    sj.finish();
  }
  r.reply_deadline_s = positive(m, "reply_deadline_s", r.reply_deadline_s);
  r.joint_tolerance_rad =
      non_negative(m, "joint_tolerance_deg", r.joint_tolerance_rad / kDeg) * kDeg;
  r.max_consecutive_invalid = m.get_int("max_consecutive_invalid", r.max_consecutive_invalid);
  check(r.max_consecutive_invalid >= 1, m, "max_consecutive_invalid", "an integer >= 1");
  // The servo program: its template, filled in with the values above.
  r.script_file = m.get_string("script", "urscript/dangerfield_servo.script");
  const std::string path =
      (std::filesystem::path(c.file).parent_path() / r.script_file).lexically_normal().string();
  std::string text;
  try {
    text = io::read_text_file(path, 1 << 16);
  } catch (const std::exception& e) {
    m.fail("script", std::string("cannot read the servo program: ") + e.what());
  }
  // UR: 6 joints, a period of whole controller cycles (2 ms) at most 500 Hz.
  check(c.model->dof() == drivers::rtde::kJoints, m, "",
        "a 6-joint arm for RTDE (" + c.robot + " has " + std::to_string(c.model->dof()) + ")");
  const double cycles = c.generator.period_s / drivers::rtde::kControllerPeriodS;
  if (!(cycles >= 1.0 - 1e-9 && std::abs(cycles - std::round(cycles)) < 1e-6))
    m.fail("", "period_s (" + std::to_string(c.generator.period_s) +
                   " s) must be a whole number of the controller's 2 ms cycles for RTDE");
  check(r.keepalive_timeout_s > c.generator.period_s, m, "keepalive_timeout_s",
        "longer than period_s (" + std::to_string(c.generator.period_s) + " s)");
  r.client.script = servo_program(text, r, c.generator.period_s, path);
  m.finish();
}

void read_netft(YamlMap m, ForceSensorConfig& f) {
  f.netft.sensor = endpoint(m, "sensor");
  f.netft.bind = endpoint(m, "bind", f.netft.bind);
  f.netft.calibration.counts_per_force =
      positive(m, "counts_per_force", f.netft.calibration.counts_per_force);
  f.netft.calibration.counts_per_torque =
      positive(m, "counts_per_torque", f.netft.calibration.counts_per_torque);
  f.netft.max_age_s = positive(m, "max_age_s", f.netft.max_age_s);
  f.netft.restart_s = positive(m, "restart_s", f.netft.restart_s);
  f.start_timeout_s = positive(m, "start_timeout_s", f.start_timeout_s);
  f.max_force_n = positive(m, "max_force_n");  // the sensor's rated range: no default
  f.max_torque_nm = positive(m, "max_torque_nm");
  f.bias_s = positive(m, "bias_s", f.bias_s);
  if (m.has("tool")) {
    YamlMap t = m.map("tool");
    f.tool.mass_kg = non_negative(t, "mass_kg", 0.0);
    f.tool.center_of_gravity = t.get_vec3("center_of_gravity", Vec3::Zero());
    check(f.tool.center_of_gravity.allFinite(), t, "center_of_gravity", "finite values (m)");
    t.finish();
  }
  f.tool.gravity = m.get_vec3("gravity", f.tool.gravity);
  check(f.tool.gravity.allFinite(), m, "gravity", "finite values (m/s^2)");
  if (m.has("sensor_in_tool")) f.sensor_in_tool = pose(m.map("sensor_in_tool"));
  m.finish();
}

void read_tracker(YamlMap m, TrackerConfig& t) {
  t.bind = endpoint(m, "bind", t.bind);
  t.allowed = peers(m, "allowed");
  const YAML::Node layout = m.optional("layout");
  const std::string name = layout ? io::as_string(m.file(), layout, m.child("layout")) : "nite15";
  t.layout = io::skeleton_layout(name, m.file(), layout ? io::line_of(layout) : m.line());
  t.joints = PrimitiveJoints::of(t.layout);
  t.latency_s = io::in_range(m, "latency_s", t.latency_s, 0.0, 2.0, "s");
  if (m.has("rate_hz")) t.rate_hz = io::in_range(m, "rate_hz", 1.0, 1000.0, "Hz");
  t.max_people = m.get_int("max_people", t.max_people);
  check(t.max_people >= 1 && t.max_people <= PeopleTracks::kMaxPeople, m, "max_people",
        "an integer in [1, " + std::to_string(PeopleTracks::kMaxPeople) + "]");
  io::read_body(m, t.radii, t.min_confidence, &t.parts);
  t.guide_distance_m = io::in_range(m, "guide_distance_m", t.guide_distance_m, 0.0, 2.0, "m");
  m.finish();
}

void read_realtime(YamlMap m, RealtimeConfig& r) {
  r.fifo_priority = m.get_int("fifo_priority", r.fifo_priority);
  check(r.fifo_priority >= 0 && r.fifo_priority <= 99, m, "fifo_priority",
        "0 (normal scheduling) or a SCHED_FIFO priority 1-99");
  r.lock_memory = m.get_bool("lock_memory", r.lock_memory);
  r.cpu = m.get_int("cpu", r.cpu);
  check(r.cpu >= -1, m, "cpu", "a CPU number, or -1 for no pinning");
  m.finish();
}

// The robot protocols: each its section in the cell file, its reader, its
// link and its message checks. Another protocol is one entry here.
struct RobotProtocolEntry {
  RobotProtocol protocol;
  const char* section;
  void (*read)(YamlMap m, CellConfig& c);
  std::unique_ptr<RobotLink> (*open_link)(const CellConfig& c);
  const RobotChecks& (*checks)(const CellConfig& c) noexcept;
};

constexpr RobotProtocolEntry kRobotProtocols[] = {
    {RobotProtocol::kEgm, "egm", [](YamlMap m, CellConfig& c) { read_egm(std::move(m), c.egm); },
     [](const CellConfig& c) -> std::unique_ptr<RobotLink> {
       return std::make_unique<EgmLink>(c.egm.server);
     },
     [](const CellConfig& c) noexcept -> const RobotChecks& { return c.egm; }},
    {RobotProtocol::kRtde, "rtde", [](YamlMap m, CellConfig& c) { read_rtde(std::move(m), c); },
     [](const CellConfig& c) -> std::unique_ptr<RobotLink> {
       return std::make_unique<RtdeLink>(c.rtde, c.generator.period_s);
     },
     [](const CellConfig& c) noexcept -> const RobotChecks& { return c.rtde; }},
};

const RobotProtocolEntry& protocol_entry(RobotProtocol p) noexcept {
  for (const RobotProtocolEntry& e : kRobotProtocols)
    if (e.protocol == p) return e;
  return kRobotProtocols[0];  // not reached: every RobotProtocol has its entry
}

// The one protocol section of a cell file.
void read_robot_protocol(YamlMap& root, CellConfig& c) {
  std::string sections;
  const RobotProtocolEntry* found = nullptr;
  for (const RobotProtocolEntry& e : kRobotProtocols) {
    sections += (sections.empty() ? "" : ", ") + std::string(e.section);
    if (!root.has(e.section)) continue;
    if (found != nullptr)
      root.fail(e.section, std::string("one robot protocol section, not both ") + found->section +
                               " and " + e.section);
    found = &e;
  }
  if (found == nullptr)
    root.fail(kRobotProtocols[0].section,
              "required: the robot's protocol section, one of " + sections);
  c.protocol = found->protocol;
  found->read(root.map(found->section), c);
}
}  // namespace

std::string servo_program(const std::string& text, const RtdeConfig& c, double period_s,
                          const std::string& file) {
  const auto number = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return std::string(buf);
  };
  const std::pair<const char*, std::string> values[] = {
      {"{{KEEPALIVE_REGISTER}}", std::to_string(c.client.keepalive_register)},
      {"{{FIRST_DOUBLE_REGISTER}}", std::to_string(c.client.first_double_register)},
      {"{{SERVO_T}}", number(period_s)},
      {"{{LOOKAHEAD_S}}", number(c.lookahead_s)},
      {"{{GAIN}}", number(c.gain)},
      {"{{KEEPALIVE_TIMEOUT_S}}", number(c.keepalive_timeout_s)},
      {"{{STOP_DECELERATION}}", number(c.stop_deceleration)}};
  std::string out = text;
  for (const auto& [key, value] : values)
    for (std::size_t at = out.find(key); at != std::string::npos; at = out.find(key, at))
      out.replace(at, std::strlen(key), value);
  if (const std::size_t left = out.find("{{"); left != std::string::npos) {
    const int line =
        static_cast<int>(std::count(out.begin(), out.begin() + static_cast<long>(left), '\n')) + 1;
    const std::size_t right = out.find("}}", left);
    std::string known;
    for (const auto& [key, value] : values)
      known += (known.empty() ? "" : ", ") + std::string(key + 2, std::strlen(key) - 4);
    throw io::ConfigError(file, line, "",
                          "an unknown placeholder " +
                              out.substr(left, right == std::string::npos ? 8 : right + 2 - left) +
                              " (known: " + known + ")");
  }
  return out;
}

int obstacle_capacity(const CellConfig& c) noexcept {
  if (!c.tracker) return c.generator.max_obstacles;
  const int per = c.tracker->parts == BodyParts::kFull ? PersonModel::kMaxPrimitives
                                                       : PersonModel::kPaperPrimitives;
  // Everyone, and the ghosts of identity jumps beside them (PeopleTracks).
  return std::max(c.generator.max_obstacles, 2 * c.tracker->max_people * per);
}

const char* to_string(RobotProtocol protocol) noexcept { return protocol_entry(protocol).section; }

std::unique_ptr<RobotLink> open_robot_link(const CellConfig& c) {
  return protocol_entry(c.protocol).open_link(c);
}

const RobotChecks& robot_checks(const CellConfig& c) noexcept {
  return protocol_entry(c.protocol).checks(c);
}

CellConfig load_cell_config(const std::string& path) {
  return parse_cell_config(io::read_text_file(path, io::kMaxYamlBytes), path);
}

CellConfig parse_cell_config(const std::string& text, const std::string& path) {
  CellConfig c;
  c.file = path;
  YamlMap root(path, io::load_yaml_text(text, path), "");
  c.robot = root.get_string("robot");
  c.model = std::make_shared<const RobotModel>(io::read_robot(root, "robot"));
  const RobotModel& model = *c.model;
  c.duration_s = io::in_range(root, "duration_s", 0.0, 0.0, 1e7, "s (0: no limit)");
  c.stop_when_done = root.get_bool("stop_when_done", c.stop_when_done);
  c.robot_silence_s = positive(root, "robot_silence_s", c.robot_silence_s);
  bool age_given = false;
  io::read_control(root, model, c.generator, c.supervisor, c.task, nullptr, &age_given);
  read_robot_protocol(root, c);
  if (root.has("netft")) read_netft(root.map("netft"), c.force.emplace());
  if (root.has("tracker")) read_tracker(root.map("tracker"), c.tracker.emplace());
  if (root.has("realtime")) read_realtime(root.map("realtime"), c.realtime);
  io::read_static_obstacles(root, c.statics, c.generator);
  root.finish();
  io::validated(root, [&] { c.generator.validate(); });
  // Room for everyone the tracker may report.
  c.generator.max_obstacles = obstacle_capacity(c);
  // The stale bound from the tracker's settings, when the file leaves it out.
  if (c.tracker && !age_given && c.tracker->rate_hz > 0.0)
    c.supervisor.max_obstacle_age_s =
        stale_bound_s(c.tracker->latency_s, c.tracker->rate_hz, c.generator.period_s);
  // A tracker slower than the supervisor's freshness bound would stop the arm for ever.
  if (c.tracker && c.tracker->latency_s >= c.supervisor.max_obstacle_age_s)
    root.fail("tracker", "tracker.latency_s (" + std::to_string(c.tracker->latency_s) +
                             " s) is not below supervisor.max_obstacle_age_s (" +
                             std::to_string(c.supervisor.max_obstacle_age_s) +
                             " s): its frames are never fresh; raise max_obstacle_age_s to the "
                             "tracker's latency plus two frame periods (docs/drivers.md)");
  return c;
}

}  // namespace dangerfield::cell
