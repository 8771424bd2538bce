#include "io/control_yaml.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "dangerfield/inverse_kinematics.hpp"
#include "dangerfield/io/mesh_loader.hpp"
#include "dangerfield/io/robot_loader.hpp"
#include "io/obstacle_reader.hpp"

namespace dangerfield::io {
namespace {
constexpr double kDeg = M_PI / 180.0;
}  // namespace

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

namespace {
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
void check_range(YamlMap& m, const std::string& key, double v, double lo, double hi,
                 const std::string& unit) {
  check(v >= lo && v <= hi, m, key,
        "a value in [" + number(lo) + ", " + number(hi) + "]" + (unit.empty() ? "" : " " + unit) +
            ", got " + number(v));
}
}  // namespace

double in_range(YamlMap& m, const std::string& key, double fallback, double lo, double hi,
                const std::string& unit) {
  const double v = m.get_double(key, fallback);
  check_range(m, key, v, lo, hi, unit);
  return v;
}

double in_range(YamlMap& m, const std::string& key, double lo, double hi, const std::string& unit) {
  const double v = m.get_double(key);
  check_range(m, key, v, lo, hi, unit);
  return v;
}

void validated(YamlMap& m, const std::function<void()>& validate) {
  try {
    validate();
  } catch (const Error& e) {
    // At the key's own line when this mapping has it, else at the mapping's.
    if (!e.key().empty() && m.node()[e.key()]) m.fail(e.key(), e.expected());
    m.fail("", e.what());
  }
}

void read_generator(YamlMap m, GeneratorParams& p) {
  GeneratorGains& g = p.gains;
  for (auto [key, value] : {std::pair{"k_p", &g.k_p},
                            std::pair{"k_o", &g.k_o},
                            std::pair{"k_d", &g.k_d},
                            std::pair{"position_saturation", &g.position_saturation},
                            std::pair{"orientation_saturation", &g.orientation_saturation},
                            std::pair{"alpha", &g.alpha},
                            std::pair{"alpha_gradient", &g.alpha_gradient},
                            std::pair{"static_band_m", &g.static_band_m},
                            std::pair{"beta", &g.beta},
                            std::pair{"beta_speed", &g.beta_speed},
                            std::pair{"max_brake", &g.max_brake},
                            std::pair{"guard_alpha", &g.guard_alpha},
                            std::pair{"guard_beta", &g.guard_beta},
                            std::pair{"null_space_damping", &g.null_space_damping},
                            std::pair{"null_space_gain", &g.null_space_gain},
                            std::pair{"joint_damping_ratio", &g.joint_damping_ratio},
                            std::pair{"joint_braking_scale", &g.joint_braking_scale},
                            std::pair{"velocity_scale", &p.limits.velocity_scale},
                            std::pair{"acceleration_scale", &p.limits.acceleration_scale},
                            std::pair{"position_margin", &p.limits.position_margin},
                            std::pair{"max_tracking_error", &p.max_tracking_error}})
    *value = m.get_double(key, *value);
  g.null_space_evasion = m.get_bool("null_space_evasion", g.null_space_evasion);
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

void read_supervisor(YamlMap m, SupervisorParams& s, bool* max_age_given) {
  if (max_age_given != nullptr) *max_age_given = m.has("max_obstacle_age_s");
  s.df_sup = m.get_double("df_sup");  // required: no default
  s.df_inf = m.get_double("df_inf");
  for (auto [key, value] :
       {std::pair{"min_suspension_s", &s.min_suspension_s},
        std::pair{"gamma_ramp_s", &s.gamma_ramp_s},
        std::pair{"max_obstacle_age_s", &s.max_obstacle_age_s},
        std::pair{"max_blind_s", &s.max_blind_s}, std::pair{"age_growth_mps", &s.age_growth_mps},
        std::pair{"recovery_hold_s", &s.recovery_hold_s},
        std::pair{"stall_time_s", &s.stall_time_s}, std::pair{"stall_speed", &s.stall_speed},
        std::pair{"stall_clearance_m", &s.stall_clearance_m},
        std::pair{"stall_force_n", &s.stall_force_n}})
    *value = m.get_double(key, *value);
  // Left out: automatic (SupervisorParams::growth_speed()); given: a speed.
  if (m.has("age_growth_mps"))
    check(s.age_growth_mps >= 0.0 && s.age_growth_mps <= 10.0, m, "age_growth_mps",
          "a speed in [0, 10] m/s (leave it out for the controller's own)");
  s.auto_recover = m.get_bool("auto_recover", s.auto_recover);
  s.ssm_resume = m.get_bool("ssm_resume", s.ssm_resume);
  if (m.has("ssm_suspend")) {
    const std::string v = m.get_string("ssm_suspend");
    if (!ssm_suspend_from_string(v, s.ssm_suspend))
      m.fail("ssm_suspend", "expected field or push, got " + excerpt(v));
  }
  m.finish();
  validated(m, [&] { s.validate(); });
}

void read_ssm(YamlMap m, SsmParams& p) {
  for (auto [key, value] :
       {std::pair{"human_speed", &p.human_speed},
        std::pair{"human_speed_near", &p.human_speed_near},
        std::pair{"near_distance_m", &p.near_distance_m}, std::pair{"reaction_s", &p.reaction_s},
        std::pair{"stop_delay_s", &p.stop_delay_s}, std::pair{"intrusion_m", &p.intrusion_m},
        std::pair{"sensor_error_m", &p.sensor_error_m},
        std::pair{"robot_error_m", &p.robot_error_m},
        std::pair{"guard_margin_m", &p.guard_margin_m}})
    *value = m.get_double(key, *value);
  m.finish();
  validated(m, [&] { p.validate(); });
}

void read_controller(YamlMap& root, SupervisorParams& s, GeneratorParams& g) {
  const std::string name = root.get_string("controller", to_string(s.controller));
  if (!controller_from_string(name, s.controller))
    root.fail("controller", "expected " + controller_name_list() + ", got " + excerpt(name));
  if (root.has("ssm")) read_ssm(root.map("ssm"), g.ssm);
  if (root.has("zone")) {
    YamlMap m = root.map("zone");
    ZoneParams& z = s.zone;
    for (auto [key, value] :
         {std::pair{"protective_radius_m", &z.protective_radius_m},
          std::pair{"warning_radius_m", &z.warning_radius_m},
          std::pair{"hysteresis_m", &z.hysteresis_m}, std::pair{"reduced_speed", &z.reduced_speed}})
      *value = m.get_double(key, *value);
    m.finish();
    validated(m, [&] { z.validate(); });
  }
}

void check_controller_task(YamlMap& root, const SupervisorParams& s, const Task& task) {
  if (const std::string problem = controller_task_problem(s.controller, task); !problem.empty())
    root.fail("controller", problem);
}

void read_generator_sections(YamlMap& root, GeneratorParams& g) {
  g.period_s = in_range(root, "period_s", g.period_s, 5e-4, 0.05, "s");
  if (root.has("generator")) read_generator(root.map("generator"), g);
  if (root.has("field")) read_field(root.map("field"), g.field);
}

void read_control(YamlMap& root, const RobotModel& model, GeneratorParams& g, SupervisorParams& s,
                  Task& task, const VecX* start_q, bool* max_age_given) {
  read_generator_sections(root, g);
  if (root.has("generator")) {  // the gains against the robot: at the generator's keys
    YamlMap m = root.map("generator");
    validated(m, [&] { g.gains.validate_for_dof(model.dof()); });
  } else {
    validated(root, [&] { g.gains.validate_for_dof(model.dof()); });
  }
  read_supervisor(root.map("supervisor"), s, max_age_given);
  read_controller(root, s, g);
  read_task(root.map("task"), model, task, start_q, g.limits.position_margin);
  check_controller_task(root, s, task);
}

namespace {

Eigen::Isometry3d tool_at(const RobotModel& model, const VecX& q) {
  RobotData data(model);
  forward_kinematics(model, data, q);
  return tool_pose(model, data);
}

// Where inverse kinematics starts: the configuration before, else mid-range.
VecX seed_for(const RobotModel& model, const VecX* before) {
  return before != nullptr ? *before : VecX(0.5 * (model.lower_limits() + model.upper_limits()));
}

// The `branch` mapping of a pose waypoint over the one it inherits: one key
// per indicator of the robot, valued with one of its two names.
Branch read_branch(YamlMap& w, const RobotModel& model, Branch branch) {
  branch.resize(model.branches().size(), 0);
  if (!w.has("branch")) return branch;
  YamlMap b = w.map("branch");
  for (std::size_t i = 0; i < model.branches().size(); ++i) {
    const BranchIndicator& bi = model.branches()[i];
    if (!b.has(bi.name)) continue;
    const std::string side = b.get_string(bi.name);
    if (side == bi.positive)
      branch[i] = 1;
    else if (side == bi.negative)
      branch[i] = -1;
    else
      b.fail(bi.name, "expected " + bi.positive + " or " + bi.negative + ", got '" + side + "'");
  }
  b.finish();
  return branch;
}

// A pose waypoint's joint goal: inverse kinematics in the branch of the
// waypoint before it (or the one named), whole turns closest to it.
VecX joint_goal_of_pose(YamlMap& w, const RobotModel& model, const Eigen::Isometry3d& pose,
                        const VecX* before) {
  const Branch inherited = before != nullptr ? branch_of(model, *before) : Branch{};
  const Branch branch = read_branch(w, model, inherited);
  if (before == nullptr && std::count(branch.begin(), branch.end(), 0) > 0)
    w.fail(
        w.has("branch") ? "branch" : "",
        "a pose with no joint configuration before it (no earlier waypoint, no start_q_deg): "
        "expected its branch named in full (branch: {" +
            [&] {
              std::string keys;
              for (const BranchIndicator& b : model.branches())
                keys += (keys.empty() ? "" : ", ") + b.name + ": " + b.positive + "|" + b.negative;
              return keys;
            }() +
            "}), or q_deg");
  const VecX seed = seed_for(model, before);
  std::vector<IkSolution> found;
  if (const auto q = inverse_kinematics(model, pose, seed, branch, {}, &found)) return *q;
  // Say where it is reachable instead, if anywhere.
  std::string elsewhere;
  for (const IkSolution& s : found)
    if (elsewhere.find(describe(model, s.branch)) == std::string::npos)
      elsewhere += (elsewhere.empty() ? "" : "; ") + describe(model, s.branch);
  w.fail("position", elsewhere.empty()
                         ? "expected a pose the robot reaches within its joint limits; no "
                           "configuration reaches this one"
                         : "expected a pose reachable in the branch " + describe(model, branch) +
                               " within the joint limits; it is reachable only in: " + elsewhere);
}

}  // namespace

// A waypoint's goal: q_deg as taught, or a pose turned into a joint goal
// (attraction: joint, the default) or kept as a Cartesian one.
void goal_from(const RobotModel& model, YamlMap& w, const VecX* before, Waypoint& wp) {
  const bool by_joints = w.has("q_deg");
  const bool by_pose = w.has("position");
  if (by_joints == by_pose)
    w.fail("", "expected either q_deg (joint angles) or position (+ rpy_deg)");
  if (by_joints) {
    wp.q = read_joints_deg(w, model, "q_deg");  // inside the limits, never wrapped
    wp.pose = tool_at(model, wp.q);
    return;
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = w.get_vec3("position");
  pose.linear() = rotation_rpy_deg(w, "rpy_deg");
  // Further from the base than the chain is long: no configuration reaches it.
  const double reach = model.reach_bound();
  const double distance = (pose.translation() - model.frames()[0].placement.translation()).norm();
  if (!(distance <= reach))
    w.fail("position", "out of the robot's reach: " + std::to_string(distance) +
                           " m from the base, the arm reaches at most " + std::to_string(reach) +
                           " m");
  wp.pose = pose;
  const std::string attraction = w.get_string("attraction", "joint");
  if (attraction == "cartesian") {
    if (w.has("branch")) w.fail("branch", "no branch for a Cartesian goal (attraction: cartesian)");
    // Reachable in some configuration within the limits, or it could only stall.
    if (!inverse_kinematics(model, pose, seed_for(model, before), Branch{}))
      w.fail("position",
             "expected a pose the robot reaches within its joint limits; no configuration "
             "reaches this one");
    return;
  }
  if (attraction != "joint") w.fail("attraction", "expected joint or cartesian");
  wp.q = joint_goal_of_pose(w, model, pose, before);
}

Eigen::Matrix3d rotation_rpy_deg(YamlMap& m, const std::string& key) {
  return rotation_rpy(m.get_vec3(key, Vec3::Zero()) * kDeg);
}

void read_task(YamlMap m, const RobotModel& model, Task& task, const VecX* start_q,
               double position_margin) {
  task.cycles = m.get_int("cycles", 1);
  if (task.cycles < 1) m.fail("cycles", "expected an integer >= 1");
  const auto nodes = m.seq("waypoints");
  if (nodes.empty()) m.fail("waypoints", "expected at least one waypoint");
  constexpr std::size_t kMaxWaypoints = 10000;
  if (nodes.size() > kMaxWaypoints)
    m.fail("waypoints", "at most " + std::to_string(kMaxWaypoints) + " waypoints, got " +
                            std::to_string(nodes.size()));
  // Each pose costs an inverse-kinematics search at load (up to ~1.5 ms).
  constexpr int kMaxPoseWaypoints = 1000;
  int poses = 0;
  task.waypoints.reserve(task.waypoints.size() + nodes.size());  // `before` points into it
  const VecX* before = start_q;  // the configuration before: the last joint goal, else the start
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    YamlMap w(m.file(), nodes[i], m.child("waypoints") + "[" + std::to_string(i) + "]");
    Waypoint wp;
    wp.name = w.get_string("name", "waypoint " + std::to_string(i));
    if (w.has("position") && ++poses > kMaxPoseWaypoints)
      w.fail("position", "at most " + std::to_string(kMaxPoseWaypoints) +
                             " waypoints given as a pose (each is solved at load); teach the "
                             "rest as q_deg");
    goal_from(model, w, before, wp);
    // A joint goal inside the band the references keep clear of the limits.
    for (int k = 0; wp.by_joints() && k < model.dof(); ++k) {
      const JointLimits& l = model.joints()[static_cast<std::size_t>(k)].limits;
      if (wp.q[k] < l.lower + position_margin || wp.q[k] > l.upper - position_margin)
        w.fail(w.has("q_deg") ? "q_deg" : "position",
               "expected joint " + std::to_string(k + 1) + " (" +
                   model.joints()[static_cast<std::size_t>(k)].name + ") at least " +
                   number(position_margin / kDeg) +
                   " deg (generator.position_margin) inside its limits, got " +
                   number(wp.q[k] / kDeg) + " deg");
    }
    wp.dwell_s = w.get_double("dwell_s", 0.0);
    wp.tolerance_m = w.get_double("tolerance_m", wp.tolerance_m);
    wp.tolerance_rad = w.get_double("tolerance_rad", wp.tolerance_rad);
    wp.tolerance_joint_rad = positive(w, "tolerance_deg", wp.tolerance_joint_rad / kDeg) * kDeg;
    w.finish();
    validated(w, [&] { Task{{wp}, 1}.validate(); });
    task.waypoints.push_back(wp);
    if (task.waypoints.back().by_joints()) before = &task.waypoints.back().q;
  }
  m.finish();
}

void read_body(YamlMap& m, BodyRadii& radii, double& min_confidence, BodyParts* parts) {
  if (m.has("radii")) {
    YamlMap r = m.map("radii");
    radii.upper_arm = in_range(r, "upper_arm", radii.upper_arm, 0.0, 0.5, "m");
    radii.forearm = in_range(r, "forearm", radii.forearm, 0.0, 0.5, "m");
    radii.head = in_range(r, "head", radii.head, 0.0, 0.5, "m");
    radii.thigh = in_range(r, "thigh", radii.thigh, 0.0, 0.5, "m");
    radii.shank = in_range(r, "shank", radii.shank, 0.0, 0.5, "m");
    radii.leg_reach = in_range(r, "leg_reach", radii.leg_reach, 0.3, 1.5, "m");
    r.finish();
  }
  min_confidence = probability(m, "min_confidence", min_confidence);
  if (parts != nullptr && m.has("parts")) {
    const std::string v = m.get_string("parts");
    if (v != "full" && v != "paper")
      m.fail("parts",
             "expected full (arms, torso, head, legs) or paper (the paper's person: no legs), "
             "got " +
                 excerpt(v));
    *parts = v == "full" ? BodyParts::kFull : BodyParts::kPaper;
  }
}

RobotModel read_robot(YamlMap& m, const std::string& key) {
  const std::string name = m.get_string(key);
  try {
    return load_robot(name);
  } catch (const std::exception& e) {
    m.fail(key, e.what());
  }
}

VecX read_joints_deg(YamlMap& m, const RobotModel& model, const std::string& key) {
  const auto deg = as_doubles(m.file(), m.required(key), m.child(key), model.dof());
  VecX q(model.dof());
  for (int k = 0; k < model.dof(); ++k) q[k] = deg[static_cast<std::size_t>(k)] * kDeg;
  const LimitCheck lc = check_limits(model, q, VecX::Zero(model.dof()), VecX());
  if (!lc.ok()) m.fail(key, "joint " + std::to_string(lc.joint + 1) + " is outside its limits");
  return q;
}

void read_static_obstacles(YamlMap& root, StaticObstacles& out, GeneratorParams& generator) {
  if (!root.has("static_obstacles")) return;
  read_static_obstacles(root, "static_obstacles", out);
  generator.max_static_obstacles =
      std::max(generator.max_static_obstacles, static_cast<int>(out.obstacles.size()));
}

namespace {

// One obstacle entry of a YAML list, for read_obstacle().
class YamlObstacle final : public ObstacleFields {
 public:
  explicit YamlObstacle(YamlMap& m) : m_(m) {}
  bool has(const char* key) override { return m_.has(key); }
  std::string text(const char* key) override { return m_.get_string(key); }
  double number(const char* key) override { return m_.get_double(key); }
  Vec3 vec3(const char* key) override { return m_.get_vec3(key); }
  void only(std::initializer_list<const char*> allowed) override {
    for (const char* key : allowed) m_.optional(key);
    m_.finish();
  }
  ConfigError error(const char* key, const std::string& what) const override {
    return m_.error(key, what);
  }

 private:
  YamlMap& m_;
};

// The most fixed obstacles a cell may declare (each is evaluated every cycle).
constexpr std::size_t kMaxStaticObstacles = 256;

void read_static_list(YamlMap& m, const std::string& key, StaticObstacles& out, bool included) {
  const std::filesystem::path dir = std::filesystem::path(m.file()).parent_path();
  // A file name: the cell is described once and shared by several files. It
  // holds the list itself: a file that names another (or itself) is refused,
  // so no chain of files can loop.
  const YAML::Node node = m.optional(key);
  if (node.IsScalar() && included)
    m.fail(key, "a static obstacles file must hold the list itself, not name another file");
  if (node.IsScalar()) {
    std::filesystem::path file = as_string(m.file(), node, m.child(key));
    if (file.is_relative()) file = dir / file;
    if (!std::filesystem::is_regular_file(file))
      m.fail(key, "expected a list of obstacles or a YAML file with one; no file " + file.string());
    YamlMap cell(file.string(), load_yaml_file(file.string()), "");
    read_static_list(cell, key, out, true);
    cell.finish();
    return;
  }
  const std::vector<YAML::Node> list = m.seq(key);
  if (list.size() + out.obstacles.size() > kMaxStaticObstacles)
    m.fail(key, "at most " + std::to_string(kMaxStaticObstacles) + " static obstacles, got " +
                    std::to_string(list.size()));
  for (const YAML::Node& n : list) {
    YamlMap e(m.file(), n, m.child(key) + "[" + std::to_string(out.obstacles.size()) + "]");
    const std::string name = e.get_string("name");
    for (const std::string& other : out.names)
      check(other != name, e, "name", "a name not used by another static obstacle");
    YamlObstacle entry(e);
    out.obstacles.push_back(read_obstacle(entry, e.get_string("type"), out.meshes.get(), dir));
    e.finish();
    out.names.push_back(name);
  }
}

}  // namespace

void read_static_obstacles(YamlMap& m, const std::string& key, StaticObstacles& out) {
  read_static_list(m, key, out, false);
}

}  // namespace dangerfield::io
