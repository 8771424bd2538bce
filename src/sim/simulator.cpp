#include "dangerfield/sim/simulator.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "dangerfield/io/robot_loader.hpp"

namespace dangerfield::sim {

SimulatedArm::SimulatedArm(const RobotModel& model, ArmParams params, double period_s,
                           const VecX& q0)
    : params_(params),
      period_(period_s),
      delay_line_(static_cast<std::size_t>(std::lround(params.delay_s / period_s)) + 1, q0),
      q_(q0),
      qd_(VecX::Zero(q0.size())),
      lower_(model.lower_limits()),
      upper_(model.upper_limits()),
      v_max_(model.velocity_limits()) {}

void SimulatedArm::step(const VecX& q_ref) {
  // Pure delay, then q'' = w^2 (q_ref - q) - 2 zeta w q', inside the arm's limits.
  delay_line_[head_] = q_ref;
  head_ = (head_ + 1) % delay_line_.size();
  const VecX& delayed = delay_line_[head_];
  const double w = 2.0 * M_PI * params_.natural_frequency_hz;
  const int substeps = 4;  // the lag is stiff against the 4 ms period
  const double h = period_ / substeps;
  for (int i = 0; i < substeps; ++i) {
    const VecX acc = w * w * (delayed - q_) - 2.0 * params_.damping_ratio * w * qd_;
    qd_ = (qd_ + h * acc).cwiseMax(-v_max_).cwiseMin(v_max_);
    q_ = (q_ + h * qd_).cwiseMax(lower_).cwiseMin(upper_);
  }
}

namespace {

double min_clearance(const RobotModel& model, const RobotData& data,
                     std::span<const Obstacle> obstacles) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t l = 0; l < data.link_segments.size(); ++l)
    for (const Obstacle& o : obstacles)
      best = std::min(best,
                      closest_points(data.link_segments[l], o).distance - model.links()[l].radius);
  return best;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * static_cast<double>(v.size())))];
}

}  // namespace

SimResult run_scenario(const Scenario& sc, const std::function<void(double)>& progress,
                       const std::function<void(const Skeleton&)>& on_frame,
                       const std::function<void(const CycleView&)>& on_cycle) {
  const RobotModel model = io::load_robot(sc.robot);
  const int n = model.dof();
  const double period = sc.generator.period_s;
  GeneratorParams gp = sc.generator;
  gp.max_obstacles = std::max(gp.max_obstacles, PersonModel::kPrimitives);
  // The person as a sampled surface: room for far more points than a person
  // of these radii gives at this spacing (a frame with more is refused).
  PointCloud cloud;
  if (sc.surface_cloud_m > 0.0) {
    const double s = sc.surface_cloud_m;
    gp.max_cloud_points =
        std::max(gp.max_cloud_points, static_cast<int>(std::min(2e6, 60.0 / (s * s))));
    cloud.reserve(static_cast<std::size_t>(gp.max_cloud_points));
  }
  Supervisor supervisor(model, gp, sc.supervisor, sc.task);
  SupervisorInput in = supervisor.make_input();
  in.static_obstacles = sc.statics.obstacles;  // the cell does not move
  SupervisorOutput out = supervisor.make_output();
  SimulatedArm arm(model, sc.arm, period, sc.start_q);
  RobotData data(model);

  std::optional<SyntheticPerson> person;
  if (sc.person) person.emplace(*sc.person);
  Tracker tracker(sc.tracker, sc.seed);
  const bool replaying = !sc.replay.empty();
  const SkeletonLayout& layout = replaying ? sc.replay_layout : SyntheticPerson::layout();
  const PersonModel person_model(layout,
                                 layout.name == "azure_kinect32" ? PrimitiveJoints::azure_kinect32()
                                                                 : PrimitiveJoints::nite15(),
                                 sc.radii, sc.min_confidence);
  std::size_t next_frame = 0;
  bool seen_person = false;  // a replayed person is known once a valid frame arrived
  std::array<Obstacle, PersonModel::kPrimitives> truth{}, tracked{}, candidate{};
  double last_capture = -std::numeric_limits<double>::infinity();

  const auto tool_state = [&](const VecX& q, const VecX& qd, Vec3* v) {
    forward_kinematics(model, data, q);
    compute_tool_jacobian(model, data);
    *v = data.tool_jacobian.topRows<3>() * qd;
    return tool_pose(model, data).translation();
  };
  // The tracker runs for a second before the robot starts: the cell is
  // watched before anything moves.
  Vec3 tool_v;
  Vec3 tool = tool_state(arm.q(), arm.qd(), &tool_v);
  // A frame from the tracker: the newest valid one is what the supervisor sees.
  double last_recorded = -std::numeric_limits<double>::infinity();
  const auto deliver = [&](const Skeleton* f) {
    if (f == nullptr) return;
    if (f->t_s > last_capture && person_model.to_primitives(*f, candidate)) {
      tracked = candidate;
      last_capture = f->t_s;
    }
    if (on_frame && f->t_s > last_recorded) {
      on_frame(*f);
      last_recorded = f->t_s;
    }
  };
  if (person)
    for (long k = -static_cast<long>(std::lround(1.0 / period)); k < 0; ++k) {
      const double t = static_cast<double>(k) * period;
      deliver(tracker.update(t, person->update(t, tool)));
    }

  SimResult result;
  SimSummary& sum = result.summary;
  const long steps = static_cast<long>(std::ceil(sc.duration_s / period));
  result.records.reserve(static_cast<std::size_t>(steps));
  std::vector<double> compute;
  compute.reserve(static_cast<std::size_t>(steps));
  double cycle_start = 0.0;
  int completed = 0;
  sum.min_clearance_m = std::numeric_limits<double>::infinity();
  sum.min_static_clearance_m = std::numeric_limits<double>::infinity();
  for (long k = 0; k < steps; ++k) {
    const double t = static_cast<double>(k) * period;
    tool = tool_state(arm.q(), arm.qd(), &tool_v);

    // The person, what the camera delivers, and the hand on the tool.
    Vec3 force = Vec3::Zero();
    std::span<const Obstacle> obstacles;
    double age = 0.0;
    if (person) {
      const Skeleton& s = person->update(t, tool);
      if (!person_model.to_primitives(s, truth))
        throw std::logic_error("synthetic person produced an invalid skeleton");
      deliver(tracker.update(t, s));
      age = t - last_capture;
      // Before the tracker's first frame the person is unknown: no obstacles
      // (never placeholders), and an infinite age.
      if (std::isfinite(last_capture)) obstacles = tracked;
      if (const auto& anchor = person->guide_anchor()) {
        force = sc.hand.stiffness * (*anchor - tool) - sc.hand.damping * tool_v;
        if (force.norm() > sc.hand.max_force) force *= sc.hand.max_force / force.norm();
      }
    } else if (replaying) {
      // Recorded frames arrive at their capture time plus the latency; the
      // recording is also the best truth there is.
      while (next_frame < sc.replay.size() &&
             sc.replay[next_frame].t_s + sc.replay_latency_s <= t + 1e-12) {
        const Skeleton& f = sc.replay[next_frame++];
        if (f.person < 0) {
          // "Nobody in view" (docs/skeleton_stream.md): a fresh, empty cell.
          last_capture = f.t_s;
          seen_person = false;
        } else if (person_model.to_primitives(f, candidate)) {
          tracked = truth = candidate;
          last_capture = f.t_s;
          seen_person = true;
        }
        if (on_frame) on_frame(f);
      }
      age = t - last_capture;
      if (seen_person) obstacles = tracked;
    }

    in.t_s = t;
    in.has_measured = true;
    in.measured_q = arm.q();
    in.measured_qd = arm.qd();
    in.obstacles = obstacles;
    in.cloud = nullptr;
    if (sc.surface_cloud_m > 0.0 && !obstacles.empty()) {
      cloud.clear();
      sample_surfaces(obstacles, sc.surface_cloud_m, cloud);
      in.obstacles = {};
      in.cloud = &cloud;
    }
    in.obstacles_age_s = age;
    in.h_ext.head<3>() = force;
    in.h_ext.tail<3>().setZero();
    const auto t0 = std::chrono::steady_clock::now();
    const SupervisorState state = supervisor.update(in, out);
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    compute.push_back(us);

    const GeneratorOutput& g = out.generator;
    if (out.reference_valid) {
      if (!check_limits(model, g.q, g.qd, g.qdd, 1e-9).ok()) ++sum.limit_violations;
      arm.step(g.q);
    } else {
      arm.step(arm.q());
    }

    // The truth: the arm where it is against the person where they are.
    forward_kinematics(model, data, arm.q());
    const double clearance = person || seen_person ? min_clearance(model, data, truth)
                                                   : std::numeric_limits<double>::infinity();
    // Touching the tool on purpose (guiding it) is not a collision.
    if (person && person->touching_tool()) {
      ++sum.hand_on_tool_cycles;
      if (clearance <= 0.0) ++sum.guided_contact_cycles;
    } else {
      sum.min_clearance_m = std::min(sum.min_clearance_m, clearance);
      if (clearance <= 0.0) ++sum.contacts;
    }
    if (g.field_valid) sum.max_df = std::max(sum.max_df, g.df);
    const double static_clearance = min_clearance(model, data, sc.statics.obstacles);
    sum.min_static_clearance_m = std::min(sum.min_static_clearance_m, static_clearance);
    if (static_clearance <= 0.0) ++sum.static_contacts;

    CycleRecord r{t,
                  state,
                  out.gamma,
                  out.cycle,
                  out.waypoint,
                  arm.q(),
                  arm.qd(),
                  g.q,
                  tool,
                  tool_v.norm(),
                  g.sdf,
                  g.ddf,
                  g.df,
                  clearance,
                  g.min_clearance,
                  age,
                  static_clearance,
                  force,
                  us};
    result.records.push_back(std::move(r));
    if (on_cycle) {
      const bool someone = person || seen_person;
      on_cycle(CycleView{result.records.back(), obstacles,
                         someone ? std::span<const Obstacle>(truth) : std::span<const Obstacle>(),
                         out, sc.task.waypoints[static_cast<std::size_t>(out.waypoint)].pose});
    }

    if (out.cycles_completed > completed) {
      completed = out.cycles_completed;
      sum.cycle_times_s.push_back(t - cycle_start);
      cycle_start = t;
    }
    Transition tr;
    while (supervisor.pop_transition(tr)) {
      sum.transitions.push_back(tr);
      if (tr.to == SupervisorState::kSuspended) sum.suspensions.push_back({tr.t_s, -1.0});
      if (tr.from == SupervisorState::kSuspended && !sum.suspensions.empty())
        sum.suspensions.back().second = tr.t_s;
      if (tr.to == SupervisorState::kProtectiveStop) ++sum.protective_stops;
    }
    if (progress && k % 2500 == 0) progress(static_cast<double>(k) / static_cast<double>(steps));
  }
  if (progress) progress(1.0);
  sum.cycles_completed = completed;
  sum.done = supervisor.state() == SupervisorState::kDone;
  sum.duration_s = static_cast<double>(steps) * period;
  sum.compute_median_us = percentile(compute, 0.5);
  sum.compute_p99_us = percentile(compute, 0.99);
  sum.compute_max_us = percentile(compute, 1.0);
  (void)n;
  return result;
}

void write_log_csv(const std::string& path, const RobotModel& model, const SimResult& result) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) throw std::runtime_error(path + ": cannot write");
  const int n = model.dof();
  std::fprintf(f, "t,state,gamma,cycle,waypoint");
  for (const char* what : {"q", "qd", "q_ref"})
    for (int k = 1; k <= n; ++k) std::fprintf(f, ",%s%d", what, k);
  std::fprintf(f,
               ",tool_x,tool_y,tool_z,tool_speed,sdf,ddf,df,clearance,tracked_clearance,"
               "person_age,force_x,force_y,force_z,static_clearance\n");
  for (const CycleRecord& r : result.records) {
    std::fprintf(f, "%.3f,%s,%.6g,%d,%d", r.t, to_string(r.state), r.gamma, r.cycle + 1,
                 r.waypoint + 1);
    for (const VecX* v : {&r.q, &r.qd, &r.q_ref})
      for (int k = 0; k < n; ++k) std::fprintf(f, ",%.9g", (*v)[k]);
    std::fprintf(f, ",%.6f,%.6f,%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n",
                 r.tool.x(), r.tool.y(), r.tool.z(), r.tool_speed, r.sdf, r.ddf, r.df, r.clearance,
                 r.tracked_clearance, r.person_age_s, r.force.x(), r.force.y(), r.force.z(),
                 r.static_clearance);
  }
  if (std::fclose(f) != 0) throw std::runtime_error(path + ": write failed");
}

void write_summary_json(const std::string& path, const RobotModel& model, const Scenario& sc,
                        const SimResult& result) {
  const SimSummary& s = result.summary;
  using nlohmann::json;
  json limits = json::array();
  for (const Joint& j : model.joints())
    limits.push_back({{"name", j.name},
                      {"lower", j.limits.lower},
                      {"upper", j.limits.upper},
                      {"velocity", j.limits.velocity}});
  const auto finite_or_null = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json suspensions = json::array();
  for (const auto& [a, b] : s.suspensions)
    suspensions.push_back({a, b >= 0.0 ? json(b) : json(nullptr)});
  json transitions = json::array();
  for (const Transition& t : s.transitions)
    transitions.push_back({{"t_s", t.t_s},
                           {"from", to_string(t.from)},
                           {"to", to_string(t.to)},
                           {"reason", to_string(t.reason)},
                           {"df", t.df},
                           {"cycle", t.cycle + 1},
                           {"waypoint", t.waypoint + 1}});
  const json doc = {
      {"scenario", sc.name},
      {"file", sc.file},
      {"duration_s", s.duration_s},
      {"task_done", s.done},
      {"cycles_completed", s.cycles_completed},
      {"cycle_times_s", s.cycle_times_s},
      {"suspensions", suspensions},
      {"max_df", s.max_df},
      {"df_sup", sc.supervisor.df_sup},
      {"df_inf", sc.supervisor.df_inf},
      {"min_clearance_m", finite_or_null(s.min_clearance_m)},
      {"contacts", s.contacts},
      {"static_obstacles", sc.statics.names},
      {"min_static_clearance_m", finite_or_null(s.min_static_clearance_m)},
      {"static_contacts", s.static_contacts},
      {"guided_contact_cycles", s.guided_contact_cycles},
      {"hand_on_tool_cycles", s.hand_on_tool_cycles},
      {"limit_violations", s.limit_violations},
      {"protective_stops", s.protective_stops},
      {"compute_us",
       {{"median", s.compute_median_us}, {"p99", s.compute_p99_us}, {"max", s.compute_max_us}}},
      {"transitions", transitions},
      {"joint_limits", limits}};
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write");
  out << doc.dump(2) << "\n";
}

}  // namespace dangerfield::sim
