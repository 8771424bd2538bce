// The trajectory generator and the supervisor from Python, their parameters
// read from dicts by the readers of the YAML files (the same keys, ranges
// and messages).
#include <pybind11/stl.h>

#include <mutex>

#include "common.hpp"
#include "dangerfield/generator.hpp"
#include "dangerfield/motion_controller.hpp"
#include "dangerfield/supervisor.hpp"
#include "io/control_yaml.hpp"

namespace dangerfield::python {

namespace {

// One call at a time on an object: its lock is waited for without the GIL
// (a thread holding the lock may need the GIL to finish).
std::unique_lock<std::mutex> lock_without_gil(std::mutex& mutex) {
  std::unique_lock<std::mutex> lock(mutex, std::defer_lock);
  py::gil_scoped_release release;
  lock.lock();
  return lock;
}

py::object namespace_of(const py::dict& d) {
  return py::module_::import("types").attr("SimpleNamespace")(**d);
}

// Every term of eq. 5 and the state of one step, copied out of the workspace.
py::object output_object(const GeneratorOutput& o, GeneratorStatus status) {
  py::dict d;
  d["status"] = to_string(status);
  for (const auto& [name, v] :
       {std::pair{"q", &o.q}, std::pair{"qd", &o.qd}, std::pair{"qdd", &o.qdd},
        std::pair{"qdd_requested", &o.qdd_requested}, std::pair{"attraction", &o.attraction},
        std::pair{"mu", &o.mu}, std::pair{"f_mu", &o.f_mu}, std::pair{"damping", &o.damping},
        std::pair{"brake", &o.brake}, std::pair{"external", &o.external},
        std::pair{"grad_sdf_total", &o.grad_sdf_total}})
    d[name] = to_array(*v);
  for (const auto& [name, v] :
       {std::pair{"alpha", o.alpha}, std::pair{"beta", o.beta}, std::pair{"potential", o.potential},
        std::pair{"position_error", o.position_error},
        std::pair{"orientation_error", o.orientation_error},
        std::pair{"joint_error", o.joint_error}, std::pair{"joint_error_max", o.joint_error_max},
        std::pair{"sdf", o.sdf}, std::pair{"ddf", o.ddf}, std::pair{"df", o.df},
        std::pair{"min_clearance", o.min_clearance},
        std::pair{"static_min_clearance", o.static_min_clearance},
        std::pair{"ssm_speed_scale", o.ssm.speed_scale},
        std::pair{"ssm_separation", o.ssm.min_separation},
        std::pair{"ssm_required", o.ssm.valid ? o.ssm.worst.required : NAN},
        std::pair{"compute_time_s", o.compute_time_s}})
    d[name] = v;
  d["evasive"] = to_array(VecX(o.alpha * o.f_mu));
  d["field_valid"] = o.field_valid;
  d["limited"] = o.limited;
  return namespace_of(d);
}

// The workspaces' capacities, as DangerField's: a named ValueError past them.
int capacity(const py::int_& n, const char* name) { return int_in(n, name, 0, 1000000, "1000000"); }
int cloud_capacity(const py::int_& n) {
  return int_in(n, "max_cloud_points", 0, 100000000, "10^8");
}

// GeneratorParams from a dict of the files' keys: period_s, generator,
// field, controller with ssm (zone is read and unused: no path here).
GeneratorParams generator_params(py::handle config, int max_obstacles, int max_static,
                                 int max_cloud) {
  GeneratorParams g;
  io::YamlMap root = yaml_map(config, "config");
  io::read_generator_sections(root, g);
  SupervisorParams s;
  io::read_controller(root, s, g);
  root.finish();
  const MotionController& controller = motion_controller(s.controller);
  if (controller.needs_joint_goals())
    root.fail("controller",
              "expected danger_field or danger_field+ssm for a generator (the path controllers "
              "run in a Supervisor)");
  g = controller.generator_params(g);
  g.max_obstacles = max_obstacles;
  g.max_static_obstacles = max_static;
  g.max_cloud_points = max_cloud;
  g.validate();
  return g;
}

// A generator or a supervisor with its input, output and obstacle lists
// (made once, reused every call) and its robot's model kept alive; one call
// at a time (its mutex, taken without the GIL).
template <class Engine, class Input, class Output>
struct Stepper {
  template <class... Args>
  explicit Stepper(std::shared_ptr<const RobotModel> m, Args&&... args)
      : model(std::move(m)),
        engine(*model, std::forward<Args>(args)...),
        input(engine.make_input()),
        output(engine.make_output()) {}
  std::shared_ptr<const RobotModel> model;
  Engine engine;
  Input input;
  Output output;
  std::vector<Obstacle> obstacles, statics;
  VecX planned_goal;  // the generator's last joint goal, planned once
  std::mutex mutex;

  // The measured state (none if q is None; qd None: zeros) into the input.
  void read_measured(py::handle q, py::handle qd) {
    const int n = model->dof();
    input.has_measured = !q.is_none();
    if (!input.has_measured) return;
    input.measured_q = as_vec(q, "measured_q", n);
    input.measured_qd = qd.is_none() ? VecX::Zero(n) : as_vec(qd, "measured_qd", n);
  }
  // The obstacle lists into the input; `keep` holds their meshes for the call.
  void read_lists(py::handle person, py::handle cell,
                  std::vector<std::shared_ptr<const TriangleMesh>>& keep) {
    read_obstacles(person, "obstacles", obstacles, &keep);
    read_obstacles(cell, "static_obstacles", statics, &keep);
    input.obstacles = obstacles;
    input.static_obstacles = statics;
  }
};
using PyGenerator = Stepper<TrajectoryGenerator, GeneratorInput, GeneratorOutput>;
using PySupervisor = Stepper<Supervisor, SupervisorInput, SupervisorOutput>;

py::dict transition_dict(const Transition& t) {
  py::dict d;
  d["t_s"] = t.t_s;
  d["from"] = to_string(t.from);
  d["to"] = to_string(t.to);
  d["reason"] = to_string(t.reason);
  d["detail"] = std::string(t.detail);
  d["df"] = t.df;
  d["cycle"] = t.cycle;
  d["waypoint"] = t.waypoint;
  return d;
}

Vec6 wrench(py::handle h) {
  if (h.is_none()) return Vec6::Zero();
  const Array a = as_array(h, "h_ext", {6});
  return Eigen::Map<const Vec6>(a.data());
}

void bind_generator(py::module_& m) {
  py::class_<PyGenerator>(
      m, "Generator",
      "The sensor-based trajectory generator (eqs. 5-7 and the limit stage), one step per "
      "update(). config: a dict of the scenario file's keys period_s, generator, field, "
      "controller (danger_field or danger_field+ssm) and ssm (docs/formats.md).")
      .def(py::init([](const std::shared_ptr<Robot>& robot, ConfigArg config,
                       const py::int_& max_obstacles, const py::int_& max_static_obstacles,
                       const py::int_& max_cloud_points) {
             return std::make_unique<PyGenerator>(
                 robot->model,
                 generator_params(config, capacity(max_obstacles, "max_obstacles"),
                                  capacity(max_static_obstacles, "max_static_obstacles"),
                                  cloud_capacity(max_cloud_points)));
           }),
           py::arg("robot"), py::arg("config") = py::none(), py::arg("max_obstacles") = 16,
           py::arg("max_static_obstacles") = 0, py::arg("max_cloud_points") = 0,
           "A generator for robot with config's keys (None: the defaults), and room for "
           "max_obstacles person primitives, max_static_obstacles fixed ones and "
           "max_cloud_points cloud points per update (its workspace, allocated here).")
      .def(
          "reset",
          [](PyGenerator& g, ArrayArg q, OptionalArrayArg qd) {
            const int n = g.model->dof();
            const VecX qv = as_vec(q, "q", n);
            const VecX qdv = qd.is_none() ? VecX::Zero(n) : as_vec(qd, "qd", n);
            py::gil_scoped_release release;
            std::lock_guard<std::mutex> lock(g.mutex);
            return std::string(to_string(g.engine.reset(qv, qdv)));
          },
          py::arg("q"), py::arg("qd") = py::none(),
          "Starts a session at the measured state (rad, rad/s): the next update() returns it "
          "exactly. Returns the status ('ok', 'invalid input', 'limit infeasible').")
      .def(
          "update",
          [](PyGenerator& g, OptionalArrayArg target, OptionalArrayArg joint_target, double gamma,
             OptionalArrayArg h_ext, ObstaclesArg obstacles, ObstaclesArg static_obstacles,
             OptionalArrayArg measured_q, OptionalArrayArg measured_qd, double obstacle_growth_m,
             double ssm_data_age_s, bool hand_guiding, OptionalFloatArg joint_speed,
             OptionalFloatArg joint_deceleration) {
            const int n = g.model->dof();
            const auto lock = lock_without_gil(g.mutex);
            GeneratorInput& in = g.input;
            in.target.reset();
            in.has_joint_target = false;
            if (!target.is_none()) in.target = as_pose(target, "target");
            if (!joint_target.is_none()) {
              // A new goal is planned from where the reference is, as the
              // supervisor plans each move once; the same goal keeps its plan.
              in.has_joint_target = true;
              VecX goal = as_vec(joint_target, "joint_target", n);
              if (g.planned_goal.size() != n || goal != g.planned_goal) {
                in.joint_target.q = goal;
                const VecX from = g.engine.initialised() ? g.engine.q() : goal;
                g.engine.plan_joint_move(from, goal, in.joint_target);
                g.planned_goal = std::move(goal);
              }
              if (!joint_speed.is_none()) in.joint_target.speed = joint_speed.cast<double>();
              if (!joint_deceleration.is_none())
                in.joint_target.deceleration = joint_deceleration.cast<double>();
            }
            g.read_measured(measured_q, measured_qd);
            in.gamma = gamma;
            in.h_ext = wrench(h_ext);
            std::vector<std::shared_ptr<const TriangleMesh>> keep;
            g.read_lists(obstacles, static_obstacles, keep);
            in.obstacle_growth_m = obstacle_growth_m;
            in.ssm_data_age_s = ssm_data_age_s;
            in.hand_guiding = hand_guiding;
            GeneratorStatus status;
            {
              py::gil_scoped_release release;
              status = g.engine.update(in, g.output);
            }
            if (status == GeneratorStatus::kNotInitialised)
              throw py::value_error(
                  "update: not initialised: call reset(q) first or pass measured_q");
            return NamespaceResult(output_object(g.output, status));
          },
          py::arg("target") = py::none(), py::arg("joint_target") = py::none(),
          py::arg("gamma") = 1.0, py::arg("h_ext") = py::none(), py::arg("obstacles") = py::list(),
          py::arg("static_obstacles") = py::list(), py::arg("measured_q") = py::none(),
          py::arg("measured_qd") = py::none(), py::arg("obstacle_growth_m") = 0.0,
          py::arg("ssm_data_age_s") = 0.0, py::arg("hand_guiding") = false,
          py::arg("joint_speed") = py::none(), py::arg("joint_deceleration") = py::none(),
          "One control period towards a tool pose `target` (4x4, base frame) or a joint goal "
          "`joint_target` (rad; a new goal's cruise speed (rad/s) and braking (rad/s^2) along "
          "the line are planned from the limits, or given by joint_speed and "
          "joint_deceleration), with the wrench h_ext at the tool ([N; N m], base frame) and the "
          "obstacles. Returns the next "
          "reference (q, qd, qdd) and every term of eq. 5 (attraction, evasive = alpha f_mu, "
          "damping, brake, external), the status ('ok' or what made it a braking step).")
      .def_property_readonly(
          "q", [](const PyGenerator& g) { return to_array(g.engine.q()); },
          "The reference's joints (rad or m), a (dof,) array.")
      .def_property_readonly(
          "qd", [](const PyGenerator& g) { return to_array(g.engine.qd()); },
          "The reference's joint velocities (rad/s or m/s), a (dof,) array.")
      .def_property_readonly(
          "initialised", [](const PyGenerator& g) { return g.engine.initialised(); },
          "reset() (or a first update with a measured state) has given it a state.");
}

void bind_supervisor(py::module_& m) {
  py::class_<PySupervisor>(
      m, "Supervisor",
      "The safety supervisor running a task through the generator: suspends above df_sup, "
      "resumes below df_inf, brakes to a protective stop on bad or stale input. config: a dict "
      "of a scenario file's keys period_s, generator, field, supervisor, controller, ssm, zone, "
      "task and start_q_deg (docs/formats.md).")
      .def(py::init([](const std::shared_ptr<Robot>& robot, SpecArg config,
                       const py::int_& max_obstacles_arg, const py::int_& max_static_obstacles_arg,
                       const py::int_& max_cloud_points_arg) {
             const int max_obstacles = capacity(max_obstacles_arg, "max_obstacles");
             const int max_static_obstacles =
                 capacity(max_static_obstacles_arg, "max_static_obstacles");
             const int max_cloud_points = cloud_capacity(max_cloud_points_arg);
             io::YamlMap root = yaml_map(config, "config");
             GeneratorParams g;
             SupervisorParams s;
             Task task;
             VecX start;
             const bool has_start = root.has("start_q_deg");
             if (has_start) start = io::read_joints_deg(root, *robot->model, "start_q_deg");
             {
               py::gil_scoped_release release;  // inverse kinematics of pose waypoints
               io::read_control(root, *robot->model, g, s, task, has_start ? &start : nullptr);
             }
             root.finish();
             g.max_obstacles = max_obstacles;
             g.max_static_obstacles = max_static_obstacles;
             g.max_cloud_points = max_cloud_points;
             py::gil_scoped_release release;
             return std::make_unique<PySupervisor>(robot->model, g, s, task);
           }),
           py::arg("robot"), py::arg("config"), py::arg("max_obstacles") = 16,
           py::arg("max_static_obstacles") = 0, py::arg("max_cloud_points") = 0,
           "A supervisor for robot with config's keys (its task required), and room for "
           "max_obstacles person primitives, max_static_obstacles fixed ones and "
           "max_cloud_points cloud points per update. Raises dangerfield.ConfigError naming the "
           "key of a bad value.")
      .def(
          "update",
          [](PySupervisor& p, double t_s, OptionalArrayArg measured_q, OptionalArrayArg measured_qd,
             ObstaclesArg obstacles, double obstacles_age_s, const py::int_& person_primitives,
             ObstaclesArg static_obstacles, OptionalArrayArg h_ext, bool h_ext_stale) {
            const auto lock = lock_without_gil(p.mutex);
            SupervisorInput& in = p.input;
            in.t_s = t_s;
            p.read_measured(measured_q, measured_qd);
            std::vector<std::shared_ptr<const TriangleMesh>> keep;
            p.read_lists(obstacles, static_obstacles, keep);
            in.obstacles_age_s = obstacles_age_s;
            in.person_primitives =
                int_in(person_primitives, "person_primitives", 0, 1000000, "1000000");
            in.h_ext = wrench(h_ext);
            in.h_ext_stale = h_ext_stale;
            SupervisorState state;
            {
              py::gil_scoped_release release;
              state = p.engine.update(in, p.output);
            }
            const SupervisorOutput& o = p.output;
            py::dict d;
            d["state"] = to_string(state);
            d["gamma"] = o.gamma;
            d["cycle"] = o.cycle;
            d["cycles_completed"] = o.cycles_completed;
            d["waypoint"] = o.waypoint;
            d["dwelling"] = o.dwelling;
            d["reference_valid"] = o.reference_valid;
            d["speed_scale"] = o.speed_scale;
            d["zone"] = to_string(o.zone);
            d["threshold_df"] = o.threshold_df;
            d["generator"] = output_object(o.generator, o.generator_status);
            py::list transitions;
            Transition t;
            while (p.engine.pop_transition(t)) transitions.append(transition_dict(t));
            d["transitions"] = transitions;
            return NamespaceResult(namespace_of(d));
          },
          py::arg("t_s"), py::arg("measured_q") = py::none(), py::arg("measured_qd") = py::none(),
          py::arg("obstacles") = py::list(),
          py::arg("obstacles_age_s") = std::numeric_limits<double>::infinity(),
          py::arg("person_primitives") = 0, py::arg("static_obstacles") = py::list(),
          py::arg("h_ext") = py::none(), py::arg("h_ext_stale") = false,
          "One control period at time t_s (s, monotonic): the state after it, gamma, the task's "
          "progress, the reference (generator.q, .qd, .qdd, valid when reference_valid) with "
          "every term, and the transitions logged in it (dicts: t_s, from, to, reason, detail, "
          "df, cycle, waypoint; 0-based). obstacles_age_s: the age of the obstacle data (s; "
          "inf: none yet).")
      .def(
          "acknowledge", [](PySupervisor& p) { p.engine.acknowledge(); },
          "The operator's acknowledgement: a protective stop that waits for one (a stall, "
          "auto_recover off) recovers at a later update once its conditions hold.")
      .def(
          "restart", [](PySupervisor& p) { p.engine.restart(); },
          "The robot began a new session: the next update with a measured state restarts the "
          "references from it, keeping the task's progress.")
      .def(
          "request_stop", [](PySupervisor& p) { p.engine.request_stop(); },
          "Ends the run: the next updates brake to standstill inside the limits "
          "(PROTECTIVE_STOP, never recovered from).")
      .def_property_readonly(
          "state", [](const PySupervisor& p) { return to_string(p.engine.state()); },
          "STARTING, RUNNING, SUSPENDED, PROTECTIVE_STOP or DONE.")
      .def_property_readonly(
          "faults",
          [](const PySupervisor& p) {
            const FaultCounters& f = p.engine.faults();
            py::dict d;
            for_each_fault(f, [&](const char* name, long count) { d[name] = count; });
            return d;
          },
          "Cycles with each fault so far, by name (invalid_input, stale_obstacles, ...).");
}

}  // namespace

void bind_control(py::module_& m) {
  bind_generator(m);
  bind_supervisor(m);
}

}  // namespace dangerfield::python
